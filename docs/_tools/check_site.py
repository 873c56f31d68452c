"""Check the built site in headless Chromium: math rendered, images loaded, no console error, no
internal link that returns 404.  Screenshots of the checked pages go into the build folder.

    python docs/_tools/check_site.py [--site docs/_build/html] [--readme-shot PATH]

The site is served by ``python -m http.server`` bound to 127.0.0.1 on a free port; the browser
is Debian's ``chromium`` driven through its ``chromedriver`` (selenium, from the docs extra), with
a fresh profile.  Each page of :data:`PAGES` is loaded, MathJax is awaited, and the page fails on

* math that MathJax left as source: ``$...$``, ``\\(`` or ``\\[`` in the visible text outside
  code, or a MathJax error box;
* an image whose ``naturalWidth`` is 0 (missing or broken), after every image has had time to
  load;
* a console message at level SEVERE (a script error, a failed request);
* a link to the same site whose target answers 404 (each such link of the checked pages is
  fetched once).

Exit code 0 when every page passes, 1 with one line per problem otherwise, 2 on a usage error.
``--readme-shot PATH`` also writes a small copy of the Fig. 4 screenshot (for the README).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
#: Flags that work for a headless Chromium run as root in a container, without network chatter.
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-dev-shm-usage", "--window-size=1280,1000", "--hide-scrollbars",
)
#: (name, path in the site, CSS selector of what the screenshot should show first or None)
PAGES = (
    ("index", "index.html", None),
    ("notebook_02_homeokinesis", "notebooks/02_homeokinesis.html", None),
    ("equation_map", "equation_map.html", None),
    ("results_fig4", "results.html", "img[src$='/fig4_side_by_side.png']"),
)
LOAD_TIMEOUT = 120  # s per page, images (the GIFs are a few MB each) and MathJax included

#: Text that MathJax should have replaced: $...$ / $$...$$ on one line, \( or \[.
RAW_MATH = re.compile(r"\$\$?[^$\s][^$\n]*\$\$?|\\\(|\\\[")

_VISIBLE_TEXT_JS = """
const root = document.querySelector('main') || document.body;
const clone = root.cloneNode(true);
clone.querySelectorAll('pre, code, script, style, mjx-container, .highlight, '
                       + 'mjx-assistive-mml, .headerlink, textarea').forEach(e => e.remove());
return clone.innerText;
"""
_IMAGES_JS = """
return Array.from(document.images).map(img => ({
  src: img.currentSrc || img.src, complete: img.complete, width: img.naturalWidth}));
"""
_MATHJAX_JS = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) { done('no MathJax'); return; }
MathJax.startup.promise.then(() => done('ok')).catch(e => done('error: ' + e));
"""


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def serve(site: Path):
    """``python -m http.server`` on 127.0.0.1, a free port; yields the base URL."""
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1",
         "--directory", str(site)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                urllib.request.urlopen(base + "index.html", timeout=2).close()
                break
            except (urllib.error.URLError, ConnectionError, OSError):
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"http.server did not start on port {port}") from None
                time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


@contextlib.contextmanager
def browser(profile: Path):
    """Debian's headless Chromium through its chromedriver (no driver or browser download)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for path in (CHROMIUM, CHROMEDRIVER):
        if not Path(path).exists():
            raise RuntimeError(f"{path} is missing: apt-get install -y chromium chromium-driver")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    os.environ.setdefault("SE_OFFLINE", "true")  # selenium: never look for drivers online
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
    try:
        driver.set_page_load_timeout(LOAD_TIMEOUT)
        driver.set_script_timeout(LOAD_TIMEOUT)
        yield driver
    finally:
        driver.quit()


def _wait_images(driver, timeout: float) -> list[dict]:
    driver.execute_script(
        "document.querySelectorAll('img[loading=lazy]').forEach(i => i.loading = 'eager');")
    deadline = time.monotonic() + timeout
    while True:
        images = driver.execute_script(_IMAGES_JS)
        if all(img["complete"] for img in images) or time.monotonic() > deadline:
            return images
        time.sleep(0.25)


def check_page(driver, base: str, path: str, shot: Path, focus: str | None) -> tuple[list[str], set[str]]:
    """Load one page; return its problems and the same-site links it holds."""
    problems = []
    url = urllib.parse.urljoin(base, path)
    driver.get(url)
    mj = driver.execute_async_script(_MATHJAX_JS)
    if mj not in ("ok", "no MathJax"):  # a page without math does not load MathJax
        problems.append(f"{path}: MathJax did not finish: {mj}")
    images = _wait_images(driver, LOAD_TIMEOUT)
    for img in images:
        if not img["complete"] or img["width"] == 0:
            problems.append(f"{path}: image not loaded (naturalWidth 0): {img['src']}")
    text = driver.execute_script(_VISIBLE_TEXT_JS)
    for m in RAW_MATH.finditer(text):
        start = max(0, m.start() - 40)
        problems.append(f"{path}: math left as source: ...{text[start:m.end() + 40]!r}...")
    errors = driver.find_elements("css selector", "mjx-merror, .MathJax_Error")
    if errors:
        problems.append(f"{path}: {len(errors)} MathJax error(s), first: {errors[0].text!r}")
    for entry in driver.get_log("browser"):
        if entry.get("level") == "SEVERE":
            problems.append(f"{path}: console error: {entry.get('message')}")
    if focus:
        found = driver.find_elements("css selector", focus)
        if not found:
            problems.append(f"{path}: nothing matches {focus!r} to show in the screenshot")
        else:
            driver.execute_script("arguments[0].scrollIntoView({block: 'start'});"
                                  "window.scrollBy(0, -80);", found[0])
            time.sleep(0.3)
    shot.parent.mkdir(parents=True, exist_ok=True)
    driver.save_screenshot(str(shot))
    hrefs = driver.execute_script(
        "return Array.from(document.querySelectorAll('a[href]')).map(a => a.href);")
    origin = urllib.parse.urlsplit(base).netloc
    links = set()
    for href in hrefs:
        parts = urllib.parse.urlsplit(href)
        if parts.scheme in ("http", "https") and parts.netloc == origin:
            links.add(urllib.parse.urlunsplit(parts._replace(fragment="")))
    return problems, links


def check_links(links: set[str]) -> list[str]:
    problems = []
    for link in sorted(links):
        try:
            urllib.request.urlopen(link, timeout=10).close()
        except urllib.error.HTTPError as exc:
            if exc.code == 404:
                problems.append(f"internal link returns 404: {link}")
        except urllib.error.URLError as exc:
            problems.append(f"internal link unreachable: {link} ({exc.reason})")
    return problems


def readme_shot(src: Path, dest: Path, width: int = 960) -> None:
    """A small copy of a screenshot: scaled to ``width`` pixels and reduced to 128 colours."""
    from PIL import Image

    img = Image.open(src).convert("RGB")
    img = img.resize((width, round(img.height * width / img.width)), Image.LANCZOS)
    img.quantize(colors=128, method=Image.MEDIANCUT).save(dest, optimize=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=DOCS / "_build" / "html",
                    help="the built site (default docs/_build/html)")
    ap.add_argument("--readme-shot", type=Path, default=None,
                    help="also write a small copy of the Fig. 4 page's screenshot here")
    args = ap.parse_args(argv)
    site = args.site.resolve()
    if not (site / "index.html").is_file():
        print(f"--site must be a built site with index.html, got {site}; build it with: "
              f"python -m sphinx -W docs docs/_build/html", file=sys.stderr)
        return 2
    shots = site / "_screenshots"
    t0 = time.monotonic()
    problems: list[str] = []
    failed_pages = 0
    links: set[str] = set()
    profile = Path(tempfile.mkdtemp(prefix="hkrl_site_chromium_"))
    try:
        with serve(site) as base, browser(profile) as driver:
            for name, path, focus in PAGES:
                page_problems, page_links = check_page(driver, base, path,
                                                       shots / f"{name}.png", focus)
                status = "ok" if not page_problems else f"{len(page_problems)} problem(s)"
                print(f"{path}: {status}; screenshot {shots / f'{name}.png'}")
                problems += page_problems
                failed_pages += bool(page_problems)
                links |= page_links
            link_problems = check_links(links)
            problems += link_problems
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    print(f"{len(PAGES)} pages, {len(links)} internal links checked in "
          f"{time.monotonic() - t0:.1f} s")
    if args.readme_shot is not None:
        readme_shot(shots / "results_fig4.png", args.readme_shot)
        print(f"wrote {args.readme_shot} ({args.readme_shot.stat().st_size // 1024} KiB)")
    for p in problems:
        print(f"FAIL {p}")
    (site / "_screenshots" / "problems.json").write_text(json.dumps(problems, indent=1))
    failed = failed_pages + bool(link_problems)  # each page is one check, the links one more
    print(f"site: {len(PAGES) + 1 - failed} passed, {failed} failed")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
