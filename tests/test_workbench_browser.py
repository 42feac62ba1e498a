"""grainscope workbench in a real headless Chromium (Debian's chromium and chromium-driver, driven
by python3-selenium): load the page, press Play and see the time advance, pause, drag a zoom
rectangle, click a disk and read the inspector. The mouse goes through the page into ImGui as a
user's would; the page exposes the state (status line, log, inspector, widget rectangles) as
text. Exits 77 (ctest: skipped) with a message only where Chromium, its driver or Selenium is
missing. --screenshot FILE also saves the page (docs/workbench.png)."""
import argparse
import json
import math
import os
import re
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import headless_chromium  # noqa: E402
from workbench_process import Workbench  # noqa: E402

SKIP = headless_chromium.SKIP


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainscope", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--target", help="scene or run file (default scenes/biaxial_tiny.toml)")
    ap.add_argument("--screenshot", help="save a screenshot of the page here at the end (the zoom undone first)")
    ap.add_argument("--before", action="append", default=[],
                    help="a console command to give before the browser starts (repeatable), e.g. 'view sliding'")
    ap.add_argument("--set", action="append", default=[], help="section.key=value for the workbench (repeatable)")
    ap.add_argument("--screenshot-at", help="with --screenshot: a command given before it (e.g. 'goto t=55'), then "
                                            "a click on the disk at the centre of the frame")
    ap.add_argument("--replay-to", type=float,
                    help="with --screenshot-at: then Play clicked, and Pause once t >= this (a replay on a finished "
                         "run), before the click on the disk")
    ap.add_argument("--timeout", type=float, default=180, help="seconds each wait may take")
    a = ap.parse_args()
    why = headless_chromium.missing("the workbench browser test")
    if why:
        print(why)
        return SKIP
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.actions.action_builder import ActionBuilder
    from selenium.webdriver.common.actions.mouse_button import MouseButton
    from selenium.webdriver.common.keys import Keys

    out = tempfile.mkdtemp(prefix="gs-workbench-browser-")
    target = a.target or os.path.join(a.source, "scenes", "biaxial_tiny.toml")
    wb = Workbench(a.grainscope, target, out, extra=[x for kv in a.set for x in ("--set", kv)])
    for line in a.before:
        wb.command(line)
    if a.before:
        wb.wait_state(lambda s: any(e["line"] == a.before[-1] for e in s["log"]) and not s["busy"], "the --before commands",
                      a.timeout)
    d = headless_chromium.start(os.path.join(out, "profile"))
    d.set_page_load_timeout(a.timeout)
    ok = False
    try:
        def wait(predicate, what):
            deadline = time.monotonic() + a.timeout
            while True:
                v = predicate()
                if v:
                    return v
                if time.monotonic() > deadline:
                    raise AssertionError("timed out (%g s) waiting for %s; status: %s; log:\n%s" % (
                        a.timeout, what, text("status"), text("log")[-3000:]))
                if wb.proc.poll() is not None:
                    raise AssertionError("the workbench exited waiting for %s: %s" % (what, wb.read_stderr()))
                time.sleep(0.1)  # polling the page, not an assertion

        def text(id_):
            return d.execute_script("return document.getElementById(arguments[0]).textContent", id_)

        def page_state():
            m = text("mapping")
            return json.loads(m) if m else None

        def widgets():
            w = text("widgets")
            return json.loads(w) if w else {}

        def frame_seq():
            return int(d.execute_script("return +(document.getElementById('view').dataset.seq || 0)"))

        def to_viewport(px, py):
            # Frame pixel -> CSS pixel of the viewport (the image is scaled to the page's width).
            st = page_state()
            r = d.execute_script("const r = document.getElementById('view').getBoundingClientRect();"
                                 "return [r.left, r.top, r.width / arguments[0], r.height / arguments[1]];",
                                 st["width"], st["height"])
            return r[0] + px * r[2], r[1] + py * r[3], r[2]

        def pointer(steps):
            ab = ActionBuilder(d)
            for s in steps:
                if s[0] == "move":
                    x, y, _ = to_viewport(s[1], s[2])
                    ab.pointer_action.move_to_location(int(round(x)), int(round(y)))
                elif s[0] == "down":
                    ab.pointer_action.pointer_down(s[1])
                elif s[0] == "up":
                    ab.pointer_action.pointer_up(s[1])
                elif s[0] == "pause":
                    ab.pointer_action.pause(s[1])
            ab.perform()

        def click_widget(name):
            w = wait(lambda: widgets().get(name), "the widget " + name)
            cx, cy = (w[0] + w[2]) / 2, (w[1] + w[3]) / 2
            pointer([("move", cx, cy), ("pause", 0.05), ("down", MouseButton.LEFT), ("pause", 0.05),
                     ("up", MouseButton.LEFT)])

        def status_t():
            m = re.search(r"t = ([0-9.eE+-]+)", text("status"))
            return float(m.group(1)) if m else None

        d.get(wb.url)
        wait(lambda: frame_seq() >= 1 and widgets().get("play") and (page_state() or {}).get("width"),
             "the first frame and the panels")

        # Play: the time in the status line (and the HUD) advances.
        click_widget("play")
        wait(lambda: (page_state() or {}).get("playing"), "playing after the Play click")
        t1 = wait(lambda: (status_t() or 0) > 0 and status_t(), "t > 0 while playing")
        wait(lambda: status_t() > t1, "t to advance past %g" % t1)
        assert "play:" in text("log"), text("log")

        # Pause: the button under the pointer is now Pause; afterwards t stays while frames still come.
        # "paused" is shown once the frame of play under way when Pause came is published (before,
        # it came one advance early: CI, 2026-12-25, t 3.678584 at "paused", 3.681221 a frame later).
        click_widget("play_pause")
        wait(lambda: page_state() and not page_state()["playing"] and "paused" in text("status"), "the pause")
        t_paused = status_t()
        seq = frame_seq()
        pointer([("move", 700, 300), ("move", 720, 310)])  # a few frames of hover
        wait(lambda: frame_seq() > seq, "a frame after the pause")
        assert status_t() == t_paused, (status_t(), t_paused)

        # Drag a zoom rectangle with the right button: the session's zoom is that rectangle of the packing.
        # (The mapping the page shows is that of a frame drawn after the pause: the hover's frames.)
        seq = frame_seq()
        pointer([("move", 710, 300), ("move", 700, 300)])
        wait(lambda: frame_seq() > seq, "a frame after the hover")
        st = page_state()
        m = st["mapping"]
        x0, y0, x1, y1 = 640, 300, 900, 520
        pointer([("move", x0, y0), ("down", MouseButton.RIGHT), ("move", (x0 + x1) / 2, (y0 + y1) / 2),
                 ("move", x1, y1), ("pause", 0.05), ("up", MouseButton.RIGHT)])
        z = wait(lambda: page_state()["zoom"], "the zoom after the drag")

        def world(px, py):
            return m["wx0"] + (px - m["ox"]) / m["scale"], m["wy1"] - (py - m["oy"]) / m["scale"]

        wx0, wy1 = world(x0, y0)
        wx1, wy0 = world(x1, y1)
        _, _, css = to_viewport(0, 0)
        tol = 3 / css / m["scale"]  # three CSS pixels (rounding of the pointer and of the page), in the packing's units
        for got, want in zip(z, [wx0, wy0, wx1, wy1]):
            assert abs(got - want) <= tol, (z, [wx0, wy0, wx1, wy1], tol)
        assert "zoom" in text("log")

        # Click a disk: the inspector names it, and it lies under the clicked point.
        # The zoom rectangle fills the packing's columns (between the panels), not the whole frame.
        W, H = m["area_x1"] - m["area_x0"], st["height"]
        want_scale = min(W / (z[2] - z[0]), H / (z[3] - z[1]))
        m = wait(lambda: page_state()["mapping"] if abs(page_state()["mapping"]["scale"] / want_scale - 1) < 1e-9
                 else None, "the zoomed frame's mapping")
        px, py = 770, 410
        pointer([("move", px, py), ("pause", 0.05), ("down", MouseButton.LEFT), ("pause", 0.05),
                 ("up", MouseButton.LEFT)])
        ins = wait(lambda: text("inspector").startswith("pick (") and text("inspector"), "the inspector's text")
        wx, wy = world(px, py)
        disk = re.search(r"disk (\d+): x = \(([-0-9.e+]+), ([-0-9.e+]+)\).* r = ([0-9.e+-]+)", ins)
        assert disk, ins
        cx, cy, r = float(disk.group(2)), float(disk.group(3)), float(disk.group(4))
        pick = re.match(r"pick \(([-0-9.]+), ([-0-9.]+)\)", ins)
        assert abs(float(pick.group(1)) - wx) <= 3 / css / m["scale"], (ins, wx, wy, m, css, to_viewport(px, py),
                                                                          d.execute_script("return [window.scrollX, window.scrollY]"))
        if "inside disk" in ins:
            assert math.hypot(cx - float(pick.group(1)), cy - float(pick.group(2))) <= r * (1 + 1e-6), ins
        else:
            assert "nearest disk" in ins, ins
        if a.screenshot:
            click_widget("zoom_off")
            wait(lambda: page_state()["zoom"] is None, "the zoom undone")
            if a.screenshot_at:
                wb.command(a.screenshot_at)
                wait(lambda: any(e["line"] == a.screenshot_at for e in wb.state()["log"]), a.screenshot_at)
                if a.replay_to is not None:
                    click_widget("play")
                    wait(lambda: (status_t() or 0) >= a.replay_to, "t >= %g while playing" % a.replay_to)
                    note = text("note")
                    assert note.startswith("replaying the recorded snapshots"), note
                    click_widget("play_pause")
                    wait(lambda: not page_state()["playing"] and "paused" in text("status"), "the pause")
                    assert "error: " not in text("log"), text("log")
                m = wait(lambda: page_state()["mapping"], "the mapping")
                pointer([("move", 800, 450), ("pause", 0.05), ("down", MouseButton.LEFT), ("pause", 0.05),
                         ("up", MouseButton.LEFT)])
                wait(lambda: "pick (" in text("log").split("> " + a.screenshot_at)[-1], "the pick after " + a.screenshot_at)
            for x, y in [(1590, 890), (1594, 893)]:  # two frames drawn after the last state, the pointer off the packing
                seq = frame_seq()
                pointer([("move", x, y)])
                wait(lambda: frame_seq() > seq, "a frame after the pointer's move")
            d.save_screenshot(a.screenshot)
        print("workbench browser test: play to t = %g, paused at t = %g, zoom %s, %s" % (
            t1, t_paused, ["%.4g" % v for v in z], ins.splitlines()[0] + " | " + ins.splitlines()[1][:60]))
        ok = True
    finally:
        d.quit()
        code = wb.close()
        if ok:
            shutil.rmtree(out, ignore_errors=True)
        else:
            print("workbench stderr:\n" + wb.read_stderr())
    print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
    return 0 if ok and code == 130 else 1


if __name__ == "__main__":
    sys.exit(main())
