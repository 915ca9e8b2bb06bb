"""report.html read in a real headless Chromium (Debian's chromium, driven by Playwright), as a teacher would.

Opened over a loopback HTTP server and as a file: no console errors, no request outside the report's folder,
every internal link resolves, every image loads, every video plays with the duration of the run it shows, no
horizontal overflow at 800 px or on a phone, the print stylesheet; a 1280 px screenshot in the test's folder.

Without a ``chromium`` on PATH the test is skipped with that reason (a fresh machine runs the README's test command
green); with ``INVPEND_REQUIRE_BROWSER=1`` (``.ci/run``, after installing Chromium) it fails instead.
"""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import threading
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from invpend_mj.io import mcapread

REQUIRE = "INVPEND_REQUIRE_BROWSER"

VIDEO_STATE = """() => Promise.all(Array.from(document.querySelectorAll('video')).map(v => new Promise(done => {
  const report = () => done({src: v.getAttribute('src'), duration: v.duration, ready: v.readyState,
                             poster: v.poster.startsWith('data:image/png')});
  if (v.readyState >= 3) return report();
  v.addEventListener('canplay', report, {once: true});
  v.addEventListener('error', () => done({src: v.getAttribute('src'), error: v.error && v.error.code}), {once: true});
  v.preload = 'auto'; v.load();
})))"""


def _chromium() -> str:
    """Return the path of the ``chromium`` on PATH; without one, skip the test, or fail it if REQUIRE is 1."""
    found = shutil.which("chromium")
    if found is not None:
        return found
    reason = "no chromium on PATH: install Debian's chromium package (apt-get install chromium), as .ci/run does"
    if os.environ.get(REQUIRE) == "1":
        pytest.fail(f"{reason} ({REQUIRE}=1)")
    pytest.skip(reason)


class _Server:
    """A loopback HTTP server of one folder (127.0.0.1, a free port) that keeps every path it was asked for."""

    def __init__(self, folder: Path):
        self.asked: list[str] = []
        server = self

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_message(self, *args):  # quiet; the test keeps the paths itself
                server.asked.append(self.path)

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=folder))
        self.url = f"http://127.0.0.1:{self.httpd.server_port}/"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def _check_page(page, report: Path, base: str) -> list[str]:
    """Open report.html at ``base`` in ``page``; assert what the module docstring lists; return every URL asked."""
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("request", lambda r: requests.append(r.url))
    page.goto(base + "report.html", wait_until="load")
    assert page.evaluate("document.documentElement.scrollWidth") <= 800, "horizontal overflow at 800 px"

    hrefs = page.eval_on_selector_all("a[href]", "els => els.map(a => a.getAttribute('href'))")
    assert len(hrefs) > 60
    for href in hrefs:
        if href.startswith("#"):
            assert page.locator(f"[id='{href[1:]}']").count() == 1, f"no single anchor {href}"
        else:
            assert "//" not in href and (report / unquote(href)).is_file(), f"broken link {href}"

    images = page.evaluate("Array.from(document.images).map(i => [i.alt, i.complete && i.naturalWidth > 0])")
    assert len(images) >= 15 and all(ok for _, ok in images), [alt for alt, ok in images if not ok]

    videos = page.evaluate(VIDEO_STATE)
    assert len(videos) == len(list((report / "videos").glob("*.mp4"))) == 3
    for v in videos:
        assert "error" not in v and v["ready"] >= 3 and v["poster"], v
        # the run it shows: its log's last sample (the video has a frame per 1/30 s of it, the last held one frame)
        t_end = mcapread.read_log(report / "logs" / (Path(v["src"]).stem + ".mcap")).topics["/state"]["t_s"][-1]
        assert abs(v["duration"] - t_end) <= 1 / 30 + 1e-3, (v, t_end)
    assert not errors, errors
    return requests


def test_the_report_reads_in_a_real_chromium_over_http_and_as_a_file(request, tmp_path):
    chromium = _chromium()
    from playwright.sync_api import sync_playwright

    report = request.getfixturevalue("report")  # after the check: no reproduce for a test that is skipped
    server = _Server(report)
    try:
        with sync_playwright() as p:
            # root in CI: no sandbox; a container's small /dev/shm: Chromium's shared memory in /tmp
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-dev-shm-usage"])
            try:
                page = browser.new_page(viewport={"width": 800, "height": 1000})
                asked = _check_page(page, report, server.url)
                assert all(u.startswith(server.url) or u.startswith("data:") for u in asked), asked
                assert server.asked and all(not p.startswith("//") for p in server.asked)

                page.set_viewport_size({"width": 1280, "height": 900})
                shot = tmp_path / "report-1280.png"
                page.screenshot(path=str(shot))
                assert shot.stat().st_size > 10_000

                page.set_viewport_size({"width": 390, "height": 844})  # a phone
                assert page.evaluate("document.documentElement.scrollWidth") <= 390
                page.emulate_media(media="print")
                style = page.evaluate("""() => [
                    getComputedStyle(document.querySelector('section.document')).breakBefore,
                    getComputedStyle(document.querySelector('.scroll')).overflowX]""")
                assert style == ["page", "visible"]  # a document per page, no scroll boxes on paper

                page = browser.new_page(viewport={"width": 800, "height": 1000})
                folder = report.resolve().as_uri() + "/"
                asked = _check_page(page, report, folder)
                for url in asked:  # a file: nothing but the report's own folder
                    assert url.startswith("data:") or (url.startswith(folder) and
                                                       Path(unquote(urlparse(url).path)).is_file()), url
            finally:
                browser.close()
    finally:
        server.close()
