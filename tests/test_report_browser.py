"""grainscope report in a real headless Chromium (Debian's chromium and chromium-driver, driven by
python3-selenium): a biaxial_tiny run made into its report (or --report DIR, a report made
already, e.g. docs/reproduction), then its index.html opened from the disk: it loads with no
console error, every image has decoded (naturalWidth > 0), every video has a duration > 0, and
every link, image and video resolves to a file inside the folder. Exits 77 (ctest: skipped) with
a message only where Chromium, its driver or Selenium is missing. --screenshot FILE saves the
page's top."""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import headless_chromium  # noqa: E402

SKIP = headless_chromium.SKIP


def fail(msg):
    print("FAILED: " + msg)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grainscope", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--report", help="a report folder to check (default: make one of a biaxial_tiny run)")
    ap.add_argument("--screenshot", help="save a screenshot of the page's top here")
    ap.add_argument("--timeout", type=float, default=120)
    a = ap.parse_args()
    why = headless_chromium.missing("the report browser test")
    if why:
        print(why)
        return SKIP

    out = tempfile.mkdtemp(prefix="gs-report-browser-")
    folder = a.report
    if not folder:
        run = os.path.join(out, "tiny.h5")
        subprocess.run([a.grainscope, "run", os.path.join(a.source, "scenes", "biaxial_tiny.toml"), "-o", run, "-q"],
                       check=True)
        folder = os.path.join(out, "report")
        t0 = time.time()
        subprocess.run([a.grainscope, "report", run, "-o", folder, "-q"], check=True)
        print("report of biaxial_tiny made in %.1f s" % (time.time() - t0))
    folder = os.path.realpath(folder)
    index = os.path.join(folder, "index.html")
    if not os.path.isfile(index):
        fail("%s has no index.html" % folder)

    d = headless_chromium.start(os.path.join(out, "profile"), window="1200,1400",
                                extra=["--autoplay-policy=no-user-gesture-required"], browser_log=True)
    d.set_page_load_timeout(a.timeout)
    try:
        d.get("file://" + index)
        # Wait for every image to be complete and every video to have its metadata.
        deadline = time.time() + a.timeout
        while True:
            state = d.execute_script(
                "const im = [...document.images].map(i => [i.getAttribute('src'), i.complete, i.naturalWidth]);"
                "const v = [...document.querySelectorAll('video')].map(x => [x.getAttribute('src'), x.readyState, "
                "x.duration, x.error ? x.error.code : 0]);"
                "return {images: im, videos: v};")
            done = all(c for _, c, _ in state["images"]) and all(r >= 1 or e for _, r, _, e in state["videos"])
            if done or time.time() > deadline:
                break
            time.sleep(0.2)
        bad = [s for s, c, w in state["images"] if not (c and w > 0)]
        if bad:
            fail("images that did not decode: %s" % bad)
        badv = [(s, r, du, e) for s, r, du, e in state["videos"] if not (du and du > 0) or e]
        if badv:
            fail("videos without a duration (src, readyState, duration, error): %s" % badv)
        # Every link, image and video: a file inside the folder.
        urls = d.execute_script(
            "return [...document.querySelectorAll('a[href]')].map(x => x.href)"
            ".concat([...document.images].map(x => x.src))"
            ".concat([...document.querySelectorAll('video')].map(x => x.src));")
        for u in urls:
            p = urllib.parse.urlparse(u)
            if p.scheme != "file":
                fail("a link that leaves the folder: %s" % u)
            path = urllib.parse.unquote(p.path)
            if path == index and p.fragment:
                if not d.execute_script("return document.getElementById(arguments[0]) !== null;", p.fragment):
                    fail("an anchor with no target: #%s" % p.fragment)
                continue
            real = os.path.realpath(path)
            if not real.startswith(folder + os.sep) or not os.path.isfile(real):
                fail("a link that does not resolve inside %s: %s" % (folder, u))
        errors = [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
        if errors:
            fail("console errors: %s" % errors)
        print("report page: %d images decoded, %d videos with a duration (%s s), %d links inside the folder, "
              "no console error" % (len(state["images"]), len(state["videos"]),
                                    ", ".join("%.2f" % du for _, _, du, _ in state["videos"]), len(urls)))
        if a.screenshot:
            d.set_window_size(1200, 1400)
            d.execute_script("window.scrollTo(0, 0);")
            d.save_screenshot(a.screenshot)
            print("screenshot: %s" % a.screenshot)
    finally:
        d.quit()
        if not a.report:
            shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
