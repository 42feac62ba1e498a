"""Starts `grainscope workbench` for the workbench tests and the latency bench, and talks to it
over HTTP (stdlib only). The process listens on 127.0.0.1 at a free port (--port 0)."""
import json
import os
import re
import signal
import subprocess
import time
import urllib.error
import urllib.request


class Workbench:
    def __init__(self, grainscope, target, out_dir, extra=(), timeout=120):
        self.out_dir = out_dir
        self.stderr_path = os.path.join(out_dir, "workbench.stderr")
        self.stderr = open(self.stderr_path, "w")
        self.proc = subprocess.Popen([grainscope, "workbench", target, "--port", "0", "--out", out_dir, *extra],
                                     stdout=subprocess.PIPE, stderr=self.stderr, text=True)
        self.url = None
        deadline = time.monotonic() + timeout
        self.banner = []
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.banner.append(line)
            m = re.search(r"open (http://[^:/]+:(\d+)/\?token=([0-9a-f]+))", line)
            if m:
                self.url, self.port, self.token = m.group(1), int(m.group(2)), m.group(3)
                break
        if not self.url:
            self.close()
            raise RuntimeError("the workbench printed no URL: " + "".join(self.banner) + self.read_stderr())
        self.base = "http://127.0.0.1:%d" % self.port

    def read_stderr(self):
        if not self.stderr.closed:
            self.stderr.flush()
        with open(self.stderr_path) as f:
            return f.read()

    def request(self, path, token=True, data=None, timeout=30):
        """(status, headers, body bytes) of GET (or POST with data) path; token=True adds the right one."""
        sep = "&" if "?" in path else "?"
        if token is True:
            path += sep + "token=" + self.token
        elif token:
            path += sep + "token=" + token
        req = urllib.request.Request(self.base + path, data=data, method="POST" if data is not None else "GET")
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return r.status, dict(r.headers), r.read()
        except urllib.error.HTTPError as e:
            return e.code, dict(e.headers), e.read()

    def state(self, after=0):
        status, _, body = self.request("/state?after=%d" % after)
        assert status == 200, status
        return json.loads(body)

    def command(self, line):
        status, _, body = self.request("/command", data=line.encode())
        assert status == 200, (status, body)

    def wait_state(self, predicate, what, timeout=120):
        """The first published state for which predicate holds (long polls; no fixed sleeps)."""
        deadline = time.monotonic() + timeout
        s = self.state()
        while not predicate(s):
            if time.monotonic() > deadline:
                raise AssertionError("timed out waiting for %s; the last state: %s" % (what, json.dumps(s)[:2000]))
            if self.proc.poll() is not None:
                raise AssertionError("the workbench exited (%d) waiting for %s: %s" % (self.proc.returncode, what,
                                                                                       self.read_stderr()))
            s = self.state(s["version"])
        return s

    def close(self, sig=signal.SIGTERM, timeout=60):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if not self.stderr.closed:
            self.stderr.close()
        self.proc.stdout.close()
        return self.proc.returncode
