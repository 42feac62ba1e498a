"""grainscope workbench over HTTP, without a browser: the token on every request, the frames,
a session saved as a console script that `grainscope step --script` replays to the same state,
and SIGTERM closing it cleanly (a movie in progress finished). Run by ctest (WorkbenchHttp)."""
import argparse
import atexit
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from workbench_process import Workbench  # noqa: E402

ARGS = None


def scene():
    return os.path.join(ARGS.source, "scenes", "biaxial_tiny.toml")


_FINISHED = []


def finished_run():
    """biaxial_tiny run to its end (1.5 s), made once for the tests that open a finished run."""
    if not _FINISHED:
        d = tempfile.mkdtemp(prefix="gs-workbench-finished-")
        atexit.register(shutil.rmtree, d, True)
        path = os.path.join(d, "tiny.h5")
        subprocess.run([ARGS.grainscope, "run", scene(), "-o", path, "--quiet", "--set", "render.views=[]"], check=True,
                       timeout=600)
        _FINISHED.append(path)
    return _FINISHED[0]


def file_snapshots(path):
    """(step, t) of every snapshot of a run file, as the console lists them."""
    r = subprocess.run([ARGS.grainscope, "step", path, "--json"], input="snapshots\n", capture_output=True, text=True,
                       timeout=120, check=True)
    return [(e["step"], e["t"]) for e in json.loads(r.stdout.splitlines()[0])["snapshots"]]


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class WorkbenchHttp(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="gs-workbench-http-")
        self.wb = None

    def tearDown(self):
        if self.wb:
            self.wb.close()
        shutil.rmtree(self.dir, ignore_errors=True)

    def test_every_request_needs_the_token(self):
        self.wb = wb = Workbench(ARGS.grainscope, scene(), self.dir)
        self.assertGreaterEqual(len(wb.token), 16)
        status, headers, body = wb.request("/")
        self.assertEqual(status, 200)
        self.assertIn(b"<title>grainscope workbench</title>", body)
        status, headers, body = wb.request("/frame")
        self.assertEqual(status, 200)
        self.assertEqual(headers["Content-Type"], "image/jpeg")
        self.assertEqual(body[:3], b"\xff\xd8\xff")  # a JPEG
        self.assertGreaterEqual(int(headers["X-Frame-Seq"]), 1)
        wrong = wb.token[:-1] + ("0" if wb.token[-1] != "0" else "1")
        for path, data in [("/", None), ("/frame", None), ("/state", None), ("/input", b"[]"),
                           ("/command", b"step 1"), ("/no/such/page", None)]:
            for token in (None, wrong, wb.token[:16], wb.token + "0"):
                status, _, body = wb.request(path, token=token, data=data)
                self.assertEqual(status, 403, (path, token))
                self.assertIn(b"needs its token", body)
        # Nothing reached the session: no command ran.
        self.assertEqual(wb.state()["step"], 0)
        status, _, _ = wb.request("/input", data=b'[{"type": "fly"}]')
        self.assertEqual(status, 400)

    def test_a_saved_session_replays_to_the_same_state(self):
        self.wb = wb = Workbench(ARGS.grainscope, scene(), self.dir)
        wb.command(":play")
        s = wb.wait_state(lambda s: s["t"] > 0 and s["playing"], "play to advance t")
        t_play = s["t"]
        wb.wait_state(lambda s: s["t"] > t_play, "t to advance again while playing")
        wb.command(":pause")
        s = wb.wait_state(lambda s: not s["playing"] and not s["busy"], "the pause")
        for line in ["step 37", "view sliding", "zoom 0.1 0.1 0.5 0.5", "set load.alpha 0.3", "run 0.05",
                     "pick 0.3 0.3", "show"]:
            wb.command(line)
        script = os.path.join(self.dir, "session.txt")
        wb.command(":save-script " + script)
        s = wb.wait_state(lambda s: s["script"] == script, "the script to be saved")
        log = {e["line"]: e for e in s["log"]}
        for line in ["step 37", "view sliding", "set load.alpha 0.3", "run 0.05", "pick 0.3 0.3", "show"]:
            self.assertTrue(log[line]["ok"], log[line])
        with open(script) as f:
            text = f.read()
        self.assertNotIn(":play", text)
        self.assertRegex(text, r"\nstep \d+  # play")  # the play, as the steps it took
        self.assertIn("\nset load.alpha 0.3\n", text)
        replay = subprocess.run([ARGS.grainscope, "step", scene(), "--script", script], capture_output=True,
                                text=True, timeout=600)
        self.assertEqual(replay.returncode, 0, replay.stderr)
        # The same state: the replay prints show's and pick's text exactly as the workbench's session did.
        self.assertIn(log["show"]["text"], replay.stdout)
        self.assertIn(log["pick 0.3 0.3"]["text"], replay.stdout)
        self.assertIn("t = ", log["show"]["text"])

    def test_a_finished_run_replays_its_snapshots(self):
        # Opened at its end, a finished run says so; Play replays the recorded snapshots from the
        # loading's start to the end (no simulation, no error, the file untouched), and stops there.
        path = finished_run()
        before = digest(path)
        snaps = file_snapshots(path)
        self.wb = wb = Workbench(ARGS.grainscope, path, self.dir)
        s = wb.wait_state(lambda s: s["version"] >= 1, "the first state")
        t_end = s["t"]
        self.assertTrue(s["finished"], s)
        self.assertIn("finished run", s["note"])
        self.assertIn("the run is finished", s["log"][0]["text"])
        self.assertEqual(s["snapshots"], len(snaps))
        wb.command(":play")
        s = wb.wait_state(lambda s: s["replaying"] and s["t"] < t_end, "the replay to begin before the end")
        t_first = s["t"]
        self.assertLess(t_first, t_end - 1)  # from the loading's start (t = 5), not the end (t = 11.8)
        seen = set()
        s = wb.wait_state(lambda s: seen.add(s["step"]) or (not s["playing"] and s["t"] == t_end), "the replay's end")
        self.assertGreater(len(seen), 5)  # the time moved through the recorded snapshots
        self.assertLessEqual(seen, {step for step, _ in snaps})  # every state shown was a recorded snapshot
        errors = [e for e in s["log"] if not e["ok"]]
        self.assertEqual(errors, [])
        self.assertIn("the end of the recorded run", s["log"][-1]["text"])
        self.assertEqual(s["snapshots"], len(snaps))
        self.assertFalse([e for e in s["log"] if e["line"].startswith("play:")])  # no step was simulated
        # Play again: the replay begins again at the loading's start.
        wb.command(":play")
        wb.wait_state(lambda s: s["replaying"] and s["t"] < t_end, "the second replay")
        wb.command(":pause")
        wb.wait_state(lambda s: not s["playing"], "the pause")
        wb.close()
        self.assertEqual(digest(path), before)

    def test_a_finished_run_with_a_later_stop_plays_on(self):
        # The same file opened with its stop condition moved on (--set load.stop_strain=0.3): not
        # finished any more, Play simulates past the old end.
        self.wb = wb = Workbench(ARGS.grainscope, finished_run(), self.dir, extra=["--set", "load.stop_strain=0.3"])
        s = wb.wait_state(lambda s: s["version"] >= 1, "the first state")
        t_end = s["t"]
        self.assertFalse(s["finished"], s)
        self.assertNotIn("finished", s["note"])
        wb.command(":play")
        s = wb.wait_state(lambda s: s["t"] > t_end + 0.01, "play past the old end")
        self.assertTrue(any(e["line"].startswith("play:") for e in s["log"]), s["log"])
        wb.command(":pause")
        s = wb.wait_state(lambda s: not s["playing"], "the pause")
        self.assertEqual([e for e in s["log"] if not e["ok"]], [])

    def test_goto_and_play_keep_the_files_snapshots(self):
        # The timeline after `goto t=8` and Play: the file's snapshots all (a replay), and after a
        # Step from there (a branch) the file's up to the branch point and the branch's own.
        path = finished_run()
        snaps = file_snapshots(path)
        self.wb = wb = Workbench(ARGS.grainscope, path, self.dir)
        wb.command("goto t=8")
        s = wb.wait_state(lambda s: any(e["line"] == "goto t=8" for e in s["log"]) and not s["busy"], "the goto")
        self.assertEqual(s["snapshots"], len(snaps))
        at = s["step"]
        wb.command(":play")
        s = wb.wait_state(lambda s: s["step"] > at and s["replaying"], "the replay from t = 8")
        wb.command(":pause")
        s = wb.wait_state(lambda s: not s["playing"], "the pause")
        self.assertEqual(s["snapshots"], len(snaps))
        at = s["step"]
        upto = sum(1 for step, _ in snaps if step <= at)
        wb.command("step 20000")  # a branch from the snapshot: past one snapshot interval of its own
        s = wb.wait_state(lambda s: s["step"] == at + 20000 and not s["busy"], "the branch's steps")
        self.assertGreater(s["snapshots"], upto)  # the file's up to the branch point, then the branch's
        wb.command(":play")  # at the branch's end: Play simulates on
        s = wb.wait_state(lambda s: any(e["line"].startswith("play:") for e in s["log"]) and s["step"] > at + 20000,
                          "play on the branch")
        wb.command(":pause")
        s = wb.wait_state(lambda s: not s["playing"], "the pause")
        self.assertGreater(s["snapshots"], upto)
        self.assertEqual([e for e in s["log"] if not e["ok"]], [])

    def test_the_inspector_follows_the_state(self):
        # A disk picked at the end of a finished run, then `goto t=6`: the inspector shows that disk
        # in the state at t = 6 (it showed the disk of the end), and again after a replayed frame.
        self.wb = wb = Workbench(ARGS.grainscope, finished_run(), self.dir)
        wb.command("pick 0.3 0.3")
        s = wb.wait_state(lambda s: s["inspector"].startswith("pick ("), "the pick")
        disk = re.compile(r"disk (\d+): x = \(([-0-9.e+]+), ([-0-9.e+]+)\)")
        picked = disk.search(s["inspector"]).groups()
        wb.command("goto t=6")
        s = wb.wait_state(lambda s: "followed" in s["inspector"], "the inspector after the goto")
        self.assertRegex(s["inspector"], r"^disk %s at t = %.6f \(picked at t = " % (picked[0], s["t"]))
        now = disk.search(s["inspector"]).groups()
        self.assertEqual(now[0], picked[0])  # the same disk
        self.assertNotEqual(now[1:], picked[1:])  # where it was at t = 6, not at the end
        want = subprocess.run([ARGS.grainscope, "step", finished_run()], input="goto t=6\ngrain %s\n" % picked[0],
                              capture_output=True, text=True, timeout=120, check=True).stdout
        self.assertIn(s["inspector"].split("\n", 1)[1], want)  # grain's text of the console at t = 6
        wb.command("next")
        t6 = s["t"]
        s2 = wb.wait_state(lambda s: s["t"] > t6 and "at t = %.6f" % s["t"] in s["inspector"], "the inspector after next")
        self.assertNotEqual(disk.search(s2["inspector"]).groups()[1:], now[1:])

    def test_no_panel_covers_the_box_and_the_inspector_fits_its_text(self):
        # The packing is laid out between the panels' columns: no panel over the box (its walls and
        # 2 px for their lines), at the end of the run (the box strained wide) and at the loading's
        # start; the inspector's text (a disk with its contacts) lies within its panel.
        self.wb = wb = Workbench(ARGS.grainscope, finished_run(), self.dir)

        def settled():
            # The widgets of frames drawn after the last state (and after the panels' relayout):
            # a pointer move off the panels, twice, and the frames that show them.
            for x in (700, 710):
                _, _, body = wb.request("/input", data=json.dumps([{"type": "move", "x": x, "y": 5}]).encode())
                seq, after = json.loads(body)["input_seq"], 0
                while True:
                    _, h, _ = wb.request("/frame?after=%d" % after)
                    if int(h["X-Effect-Seq"]) >= seq:
                        break
                    after = int(h["X-Frame-Seq"])
            return wb.state()

        def check(s, what):
            W, H = s["width"], s["height"]
            bx0, by0, bx1, by1 = s["box"]
            self.assertTrue(0 <= bx0 < bx1 <= W and 0 <= by0 < by1 <= H, (what, s["box"]))
            panels = {k: v for k, v in s["widgets"].items() if k.startswith("panel_")}
            self.assertGreaterEqual(len(panels), 5, panels.keys())
            for name, (x0, y0, x1, y1) in panels.items():
                self.assertTrue(x1 <= bx0 - 2 or x0 >= bx1 + 2 or y1 <= by0 - 2 or y0 >= by1 + 2,
                                "%s: %s covers the box %s" % (what, name, s["box"]))
                self.assertTrue(0 <= x0 and x1 <= W and 0 <= y0 and y1 <= H, (what, name, x0, y0, x1, y1))
            tx0, ty0, tx1, ty1 = s["widgets"]["inspector_text"]
            px0, py0, px1, py1 = s["widgets"]["panel_Inspector"]
            self.assertTrue(px0 <= tx0 and tx1 <= px1 and py0 <= ty0 and ty1 <= py1,
                            "%s: the inspector's text %s outside its panel %s" % (what, [tx0, ty0, tx1, ty1],
                                                                                  [px0, py0, px1, py1]))

        wb.command("pick 0.3 0.3")
        s = wb.wait_state(lambda s: s["inspector"].startswith("pick ("), "the pick")
        self.assertIn("  with ", s["inspector"])  # a disk with contacts: the longest text
        check(settled(), "at the end")
        wb.command("goto t=5")
        wb.wait_state(lambda s: "followed" in s["inspector"], "the goto")
        check(settled(), "at the loading's start")

    def test_sigterm_closes_and_finishes_the_movie(self):
        self.wb = wb = Workbench(ARGS.grainscope, scene(), self.dir)
        recording = re.search(r"recording into (\S+)\)", "".join(wb.banner)).group(1)
        self.assertTrue(os.path.exists(recording))
        movie = os.path.join(self.dir, "m.mp4")
        wb.command("record %s every 20" % movie)
        wb.command(":play")
        wb.wait_state(lambda s: s["step"] >= 400, "400 steps of play")
        code = wb.close()
        self.assertEqual(code, 130)
        self.assertIn("workbench closed", wb.read_stderr())
        self.assertFalse(os.path.exists(os.path.dirname(recording)))  # the scratch recording is gone
        probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                                "stream=nb_read_frames", "-of", "json", movie], capture_output=True, text=True)
        self.assertEqual(probe.returncode, 0, probe.stderr)
        self.assertGreaterEqual(int(json.loads(probe.stdout)["streams"][0]["nb_read_frames"]), 20)

    def test_a_port_in_use_is_refused(self):
        self.wb = wb = Workbench(ARGS.grainscope, scene(), self.dir)
        r = subprocess.run([ARGS.grainscope, "workbench", scene(), "--port", str(wb.port)], capture_output=True,
                           text=True, timeout=120)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("workbench: cannot listen on 127.0.0.1:%d" % wb.port, r.stderr)
        self.assertNotIn("token=", r.stdout)

    def test_bind_beyond_loopback_warns(self):
        self.wb = wb = Workbench(ARGS.grainscope, scene(), self.dir, extra=["--bind", "0.0.0.0"])
        self.assertIn("warning: workbench listening on 0.0.0.0, reachable from other machines", wb.read_stderr())

    def test_bad_options_exit_2_with_a_message(self):
        for extra, message in [(["--size", "10x10"], "--size 10x10: expected WIDTHxHEIGHT between 640x480"),
                               (["--out", os.path.join(self.dir, "nope")], "no such directory"),
                               (["--quality", "0"], "--quality 0: expected 1 .. 100")]:
            r = subprocess.run([ARGS.grainscope, "workbench", scene(), "--port", "0", *extra], capture_output=True,
                               text=True, timeout=60)
            self.assertEqual(r.returncode, 2, extra)
            self.assertIn(message, r.stderr)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--grainscope", required=True)
    p.add_argument("--source", required=True)
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0], *rest], verbosity=2)
