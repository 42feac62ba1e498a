#!/usr/bin/env python3
"""Input-to-frame latency of grainscope workbench: from sending an input event (as the page does,
POST /input) to receiving the first frame that shows its effect (GET /frame, the page's long
poll, until X-Effect-Seq reaches the event's input_seq). Four kinds of input:
  hover    the pointer onto a panel button and off it: ImGui alone (the kept scene, no command)
  view     a click on a view's radio button: `view V`, the session builds a frame of the new view
  step     a click on Step with 1 in its field: `step 1` and the new frame
  wheel    a notch of the wheel over the packing: `zoom ...`, the frame drawn at the new zoom
Prints medians (and min, max) of --tries tries each, and the draw and JPEG times of the frames.
Usage: bench/workbench_latency.py --grainscope build/app/grainscope --target RUN.h5 [--tries 15] [--before CMD]
(bench/workbench_latency.sh makes an N = 16384 run file and runs this, and on a finished run file
given as its third argument, e.g. biaxial_small's, at its end and after `goto t=60`)."""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
from workbench_process import Workbench  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainscope", required=True)
    ap.add_argument("--target", required=True)
    ap.add_argument("--tries", type=int, default=15)
    ap.add_argument("--size", default="1600x900")
    ap.add_argument("--before", action="append", default=[],
                    help="a console command given before measuring (repeatable), e.g. 'goto t=60' on a finished run, "
                         "where Step would otherwise meet the run's end")
    a = ap.parse_args()
    out = tempfile.mkdtemp(prefix="gs-workbench-bench-")
    wb = Workbench(a.grainscope, a.target, out, extra=["--size", a.size], timeout=600)
    last_seq = [0]
    frames = []

    def frame_after():
        status, h, body = wb.request("/frame?after=%d" % last_seq[0])
        assert status == 200, status
        last_seq[0] = int(h["X-Frame-Seq"])
        frames.append((float(h["X-Draw-Ms"]), float(h["X-Encode-Ms"]), len(body), float(h["X-Scene-Ms"]),
                       float(h["X-Overlay-Ms"]), float(h["X-Readback-Ms"])))
        return h

    def send(events):
        status, _, body = wb.request("/input", data=json.dumps(events).encode())
        assert status == 200, status
        return json.loads(body)["input_seq"]

    def until_effect(seq):
        while True:
            h = frame_after()
            if int(h["X-Effect-Seq"]) >= seq:
                return

    def center(w):
        return (w[0] + w[2]) / 2, (w[1] + w[3]) / 2

    def click(x, y):
        return [{"type": "move", "x": x, "y": y}, {"type": "down", "button": 0}, {"type": "move", "x": x, "y": y},
                {"type": "up", "button": 0}]

    frame_after()
    for line in a.before:
        wb.command(line)
    if a.before:
        wb.wait_state(lambda s: any(e["line"] == a.before[-1] for e in s["log"]) and not s["busy"], "the --before commands",
                      timeout=600)
    s = wb.wait_state(lambda s: "view_sliding" in s["widgets"] and "step" in s["widgets"], "the panels", timeout=600)
    wid = s["widgets"]
    # Step 1 at a time: type 1 into the steps field.
    sx, sy = center(wid["steps_input"])
    seq = send(click(sx, sy) + [{"type": "key", "key": 12, "down": True}, {"type": "key", "key": 12, "down": False}] * 6
               + [{"type": "char", "ch": ord("1")}, {"type": "key", "key": 14, "down": True},
                  {"type": "key", "key": 14, "down": False}, {"type": "move", "x": 800, "y": 20}])
    until_effect(seq)
    kinds = {}

    def measure(name, events_for):
        times = []
        for k in range(a.tries):
            until_effect(send([{"type": "move", "x": 800, "y": 5}]))  # settle: nothing pending
            events = events_for(k)
            t0 = time.perf_counter()
            seq = send(events)
            until_effect(seq)
            times.append(1000 * (time.perf_counter() - t0))
        kinds[name] = times

    bx, by = center(wid["play_pause"])
    measure("hover", lambda k: [{"type": "move", "x": bx, "y": by}] if k % 2 == 0 else [{"type": "move", "x": bx + 200, "y": by + 200}])
    vs, vk = center(wid["view_sliding"]), center(wid["view_ke"])
    measure("view", lambda k: click(*(vs if k % 2 == 0 else vk)))
    st = center(wid["step"])
    measure("step", lambda k: click(*st))
    W, H = map(int, a.size.split("x"))
    measure("wheel", lambda k: [{"type": "move", "x": W / 2, "y": H / 2},
                                {"type": "wheel", "wheel": 1 if k % 2 == 0 else -1}])
    final = wb.state()
    wb.close()
    n = final["where"]
    print("grainscope workbench input-to-frame latency, %s%s (%s), frames %s, %d tries each" % (
        a.target, "".join(" after `%s`" % b for b in a.before), n, a.size, a.tries))
    print("%-7s %9s %9s %9s" % ("input", "median", "min", "max"))
    for name, t in kinds.items():
        print("%-7s %6.0f ms %6.0f ms %6.0f ms" % (name, statistics.median(t), min(t), max(t)))
    d = [f[0] for f in frames]
    e = [f[1] for f in frames]
    b = [f[2] for f in frames]
    med = lambda k: statistics.median(f[k] for f in frames)  # noqa: E731
    print("per frame (median of %d): draw %.1f ms = scene %.1f (drawn, or copied back when only the panels changed) "
          "+ ImGui %.1f + readback %.1f; JPEG %.1f ms, %.0f kB" % (
              len(frames), statistics.median(d), med(3), med(4), med(5), statistics.median(e), statistics.median(b) / 1000))
    print("ratio view / hover: %.2f" % (statistics.median(kinds["view"]) / statistics.median(kinds["hover"])))


if __name__ == "__main__":
    main()
