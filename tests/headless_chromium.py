"""Headless Chromium for the browser tests (Debian's chromium and chromium-driver, driven by
python3-selenium): finds them, or says what is missing so that the test can exit 77 (ctest:
skipped), and starts a driver with the flags a sandbox-less, display-less machine needs."""
import os
import shutil

SKIP = 77


def find(*names):
    for n in names:
        p = shutil.which(n) or (n if os.path.exists(n) else None)
        if p:
            return p
    return None


def missing(what):
    """None when Chromium, its driver and Selenium are all here; else the line to print before
    exiting SKIP (`what`: which test needs them)."""
    try:
        import selenium  # noqa: F401
    except ImportError as e:
        return "SKIPPED: %s needs python3-selenium (Debian): %s" % (what, e)
    chromium = find("chromium", "/usr/bin/chromium", "chromium-browser")
    driver = find("chromedriver", "/usr/bin/chromedriver")
    if not chromium or not driver:
        return ("SKIPPED: %s needs Debian's chromium and chromium-driver (tools/install-deps); found chromium=%s "
                "chromedriver=%s" % (what, chromium, driver))
    return None


def start(profile_dir, window="1700,1250", extra=(), browser_log=False):
    """A headless Chrome driver (call missing() first); its profile in profile_dir."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    for arg in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=" + window,
                "--no-first-run", "--disable-extensions", "--disable-background-networking", "--disable-sync",
                "--disable-component-update", "--disable-default-apps", "--user-data-dir=" + profile_dir, *extra]:
        opts.add_argument(arg)
    opts.binary_location = find("chromium", "/usr/bin/chromium", "chromium-browser")
    if browser_log:
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(find("chromedriver", "/usr/bin/chromedriver")), options=opts)
