"""Open every page of the built book in headless Chromium and check what a reader sees.

For every HTML page of ``_build/html`` (run by ``make test`` after the strict build):

* math is typeset by the bundled MathJax: MathJax's output elements (``mjx-container``) are present on every
  page whose source has math, and no raw TeX delimiters (``\\[``, ``\\(``, ``$$``) are left in the text;
* every ``<img>`` loaded (``complete`` and ``naturalWidth > 0``);
* every internal link resolves: the file exists and, when the link has ``#anchor``, the target page has an
  element with that id (checked from the DOM of the target page as the browser built it);
* nothing went to the network: every request the page made was ``file://`` (or ``data:``/``blob:``);
  external ``http(s)`` requests are blocked and reported.

It also saves screenshots of ``book/05_experiment.html`` and ``book/10_report.html`` to
``--screenshots``.

The driver is Chromium's DevTools protocol spoken directly over ``--remote-debugging-pipe`` (file
descriptors 3 and 4, NUL-separated JSON), so nothing beyond the Python standard library and Debian's
``chromium`` is needed, and no browser is downloaded.

Usage::

    python tests/browser/check_book.py _build/html [--screenshots DIR] [--chromium /usr/bin/chromium]
"""

import argparse
import base64
import fcntl
import json
import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urldefrag, urlparse

SCREENSHOT_PAGES = ("book/05_experiment.html", "book/10_report.html")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-default-apps",
    "--mute-audio",
    "--hide-scrollbars",
    "--allow-file-access-from-files",
    "--remote-debugging-pipe",
)
PAGE_TIMEOUT = 60.0  # seconds for one page to load and typeset


class CDPError(RuntimeError):
    pass


class Chromium:
    """A headless Chromium driven through the DevTools protocol over a pipe."""

    def __init__(self, executable):
        self.profile = tempfile.mkdtemp(prefix="book-check-chromium-")
        # Chromium reads commands from fd 3 and writes replies to fd 4. Our pipes are first moved to fds >= 10
        # (so they cannot collide with 3 and 4), then bash redirects them onto 3 and 4 and execs Chromium.
        to_browser_r, self.to_browser_w = os.pipe()
        self.from_browser_r, from_browser_w = os.pipe()
        child_in = fcntl.fcntl(to_browser_r, fcntl.F_DUPFD, 10)
        child_out = fcntl.fcntl(from_browser_w, fcntl.F_DUPFD, 10)
        for fd in (to_browser_r, from_browser_w):
            os.close(fd)
        self.proc = subprocess.Popen(
            ["/bin/bash", "-c", f'exec "$@" 3<&{child_in} 4>&{child_out} {child_in}<&- {child_out}>&-', "sh",
             executable, *CHROMIUM_FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            pass_fds=(child_in, child_out),
        )
        os.close(child_in)
        os.close(child_out)
        self.buffer = b""
        self.next_id = 0
        self.events = []
        self.requests = {}  # sessionId -> every URL that session requested

    def _post(self, method, params, session=None):
        """Send a command without waiting for its reply (the reply is dropped when it arrives)."""
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        data = json.dumps(message).encode() + b"\0"
        while data:
            written = os.write(self.to_browser_w, data)
            data = data[written:]
        return self.next_id

    def _intercept(self, event):
        """Let local requests through, fail network ones; remember every URL. True if handled."""
        if event.get("method") != "Fetch.requestPaused":
            return False
        session = event.get("sessionId")
        url = event["params"]["request"]["url"]
        self.requests.setdefault(session, []).append(url)
        request_id = event["params"]["requestId"]
        if _is_local(url):
            self._post("Fetch.continueRequest", {"requestId": request_id}, session)
        else:
            self._post("Fetch.failRequest", {"requestId": request_id, "errorReason": "BlockedByClient"}, session)
        return True

    # --- protocol --------------------------------------------------------------------------------------------
    def _read_message(self, deadline):
        while b"\0" not in self.buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise CDPError("timed out waiting for Chromium")
            ready, _, _ = select.select([self.from_browser_r], [], [], remaining)
            if not ready:
                continue
            chunk = os.read(self.from_browser_r, 1 << 20)
            if not chunk:
                raise CDPError("Chromium closed the DevTools pipe (did it crash?)")
            self.buffer += chunk
        raw, self.buffer = self.buffer.split(b"\0", 1)
        message = json.loads(raw)
        if self._intercept(message):
            return {}
        if message.get("method") == "Network.requestWillBeSent":
            session = message.get("sessionId")
            self.requests.setdefault(session, []).append(message["params"]["request"]["url"])
            return {}
        return message

    def send(self, method, params=None, session=None, timeout=PAGE_TIMEOUT):
        wanted = self._post(method, params or {}, session)
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == wanted:
                if "error" in reply:
                    raise CDPError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def wait_event(self, method, session, timeout=PAGE_TIMEOUT):
        deadline = time.monotonic() + timeout
        for i, event in enumerate(self.events):
            if event["method"] == method and event.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            event = self._read_message(deadline)
            if event.get("method") == method and event.get("sessionId") == session:
                return event
            if "method" in event:
                self.events.append(event)

    def close(self):
        try:
            self.send("Browser.close", timeout=10)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self.to_browser_w, self.from_browser_r):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self.profile, ignore_errors=True)


class Page:
    """One tab: every request is recorded; anything that is not a local file is blocked."""

    def __init__(self, browser, width=1280, height=1600):
        self.browser = browser
        target = browser.send("Target.createTarget", {"url": "about:blank"})
        self.target_id = target["targetId"]
        self.session = browser.send("Target.attachToTarget", {"targetId": self.target_id, "flatten": True})[
            "sessionId"
        ]
        for method in ("Page.enable", "Runtime.enable", "Network.enable"):
            self.call(method)
        self.call("Fetch.enable", {"patterns": [{"urlPattern": "*"}]})
        self.viewport(width, height)

    @property
    def requests(self):
        return self.browser.requests.setdefault(self.session, [])

    def call(self, method, params=None, timeout=PAGE_TIMEOUT):
        return self.browser.send(method, params, session=self.session, timeout=timeout)

    def viewport(self, width, height):
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
        )

    def goto(self, url):
        # Unload the previous page first: once about:blank has loaded, every request event of the previous
        # page has been read off the pipe (events arrive in order), so none is counted against this page.
        for target in ("about:blank", url):
            self.browser.requests[self.session] = []
            self.browser.events = [e for e in self.browser.events if e.get("sessionId") != self.session]
            self.call("Page.navigate", {"url": target})
            self.browser.wait_event("Page.loadEventFired", self.session)

    def evaluate(self, expression, await_promise=False):
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": await_promise},
        )
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text")
            raise CDPError(f"script failed: {text}")
        return result["result"].get("value")

    def screenshot(self, path):
        height = self.evaluate("Math.ceil(document.documentElement.scrollHeight)")
        height = max(800, min(int(height or 1600), 8000))
        self.viewport(1280, height)
        data = self.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True})["data"]
        Path(path).write_bytes(base64.b64decode(data))
        self.viewport(1280, 1600)


def _is_local(url):
    return urlparse(url).scheme in ("file", "data", "blob", "about", "chrome-error")


# --- what a page must satisfy --------------------------------------------------------------------------------
PAGE_PROBE = r"""
(async () => {
  const out = {};
  // Wait for MathJax (bundled copy) to finish its first typesetting pass, if the page loads it.
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const hasMathScript = Array.from(document.scripts).some(s => /mathjax/i.test(s.src));
  for (let i = 0; hasMathScript && i < 200 && !(window.MathJax && window.MathJax.startup && window.MathJax.startup.promise); i++) {
    await sleep(50);
  }
  out.mathjax_loaded = !!(window.MathJax && window.MathJax.startup);
  if (out.mathjax_loaded && window.MathJax.startup.promise) {
    try { await window.MathJax.startup.promise; } catch (e) { out.mathjax_error = String(e); }
  }
  const maths = Array.from(document.querySelectorAll('.math'));
  out.math_sources = maths.length;
  out.untypeset = maths.filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.slice(0, 60));
  out.mjx = document.querySelectorAll('mjx-container').length;
  // TeX errors: MathJax renders them as <mjx-merror>, and an undefined macro (noundefined extension) in red.
  out.tex_errors = Array.from(document.querySelectorAll('mjx-container')).filter(c =>
      c.querySelector('mjx-merror, [style*="color: red"], [mathcolor="red"], [data-mjx-error]'))
    .map(c => (c.parentElement.getAttribute('data-tex') || c.textContent || '').slice(0, 60));
  // Visible prose only: code, MathJax output and scripts are removed before looking for raw TeX.
  const root = (document.querySelector('main') || document.body || document.documentElement).cloneNode(true);
  root.querySelectorAll('pre, code, script, style, mjx-container, .highlight, textarea').forEach(e => e.remove());
  const text = root.textContent;
  const raw = [];
  for (const pat of ['\\[', '\\]', '\\(', '\\)', '$$', '\\begin{']) {
    const i = text.indexOf(pat);
    if (i >= 0) raw.push(pat + ' near: ' + JSON.stringify(text.slice(Math.max(0, i - 40), i + 40)));
  }
  out.raw_tex = raw;
  const imgs = Array.from(document.images);
  await Promise.all(imgs.map(img => img.complete ? null : new Promise(r => { img.onload = img.onerror = r; })));
  out.images = imgs.length;
  out.broken_images = imgs.filter(img => !(img.complete && img.naturalWidth > 0)).map(img => img.src);
  out.ids = Array.from(document.querySelectorAll('[id]')).map(e => e.id)
      .concat(Array.from(document.querySelectorAll('a[name]')).map(e => e.name));
  out.links = Array.from(document.querySelectorAll('a[href]')).map(a => a.href);
  out.download_links = Array.from(document.querySelectorAll('a.btn-download-source-button'))
      .map(a => ({href: a.getAttribute('href'), download: a.getAttribute('download')}));
  out.mathjax_scripts = Array.from(document.scripts).map(s => s.src).filter(s => /mathjax/i.test(s));
  return out;
})()
"""


REFRESH = re.compile(r'<meta[^>]+http-equiv="refresh"[^>]+url=([^"\';>]+)', re.IGNORECASE)


class _ScriptSrc(HTMLParser):
    def __init__(self):
        super().__init__()
        self.scripts = []

    def handle_starttag(self, tag, attrs):
        if tag in ("script", "link", "img", "iframe"):
            for key, value in attrs:
                if key in ("src", "href") and value:
                    self.scripts.append((tag, value))


def check_book(html_dir, screenshots, chromium):
    html_dir = Path(html_dir).resolve()
    pages = sorted(p for p in html_dir.rglob("*.html") if "_static" not in p.parts and "_sources" not in p.parts)
    if not pages:
        raise SystemExit(f"no HTML pages under {html_dir}: build the book first (make book)")
    problems = []
    page_ids = {}
    page_links = {}
    stats = {"pages": 0, "images": 0, "mjx": 0, "links": 0, "requests": 0}

    # Static check first: no external script/stylesheet/image source in the HTML itself.
    for page in pages:
        parser = _ScriptSrc()
        parser.feed(page.read_text(encoding="utf8"))
        for tag, src in parser.scripts:
            if tag == "link":
                continue  # <link href> includes canonical/prefetch-free theme links; requests are checked live
            if urlparse(src).scheme in ("http", "https") or src.startswith("//"):
                problems.append(f"{page.relative_to(html_dir)}: <{tag}> loads external {src}")

    browser = Chromium(chromium)
    try:
        tab = Page(browser)
        for page in pages:
            rel = page.relative_to(html_dir).as_posix()
            redirect = REFRESH.search(page.read_text(encoding="utf8"))
            if redirect:  # e.g. index.html -> book/intro.html: check the target exists, do not render
                target = (page.parent / redirect.group(1)).resolve()
                if not target.exists():
                    problems.append(f"{rel}: redirect to missing {redirect.group(1)}")
                continue
            tab.goto(page.as_uri())
            info = tab.evaluate(PAGE_PROBE, await_promise=True)
            stats["pages"] += 1
            stats["images"] += info["images"]
            stats["mjx"] += info["mjx"]
            external = sorted({u for u in tab.requests if not _is_local(u)})
            stats["requests"] += len(tab.requests)
            for url in external:
                problems.append(f"{rel}: network request {url}")
            for src in info["mathjax_scripts"]:
                if not src.startswith("file://"):
                    problems.append(f"{rel}: MathJax script not bundled: {src}")
            if info["math_sources"] and not info["mathjax_loaded"]:
                problems.append(f"{rel}: {info['math_sources']} math elements but MathJax did not load")
            for source in info["tex_errors"][:5]:
                problems.append(f"{rel}: MathJax could not typeset (TeX error or undefined macro): {source!r}")
            for source in info["untypeset"][:5]:
                problems.append(f"{rel}: math not typeset by MathJax: {source!r}")
            if info.get("mathjax_error"):
                problems.append(f"{rel}: MathJax error {info['mathjax_error']}")
            for raw in info["raw_tex"]:
                problems.append(f"{rel}: raw TeX left in the text: {raw}")
            for src in info["broken_images"]:
                problems.append(f"{rel}: image did not load: {src}")
            for link in info["download_links"]:
                if link["href"].endswith(".ipynb") and not link["download"]:
                    problems.append(f"{rel}: notebook download link without download attribute: {link['href']}")
            page_ids[page] = set(info["ids"])
            page_links[page] = info["links"]
            if rel in SCREENSHOT_PAGES and screenshots:
                out = Path(screenshots) / (Path(rel).stem + ".png")
                out.parent.mkdir(parents=True, exist_ok=True)
                tab.screenshot(out)
                print(f"screenshot: {out}")
    finally:
        browser.close()

    # Internal links: file exists, anchor exists on the target page (ids as rendered in the browser).
    for page, links in page_links.items():
        rel = page.relative_to(html_dir).as_posix()
        for href in links:
            parsed = urlparse(href)
            if parsed.scheme != "file":
                continue
            stats["links"] += 1
            target_url, fragment = urldefrag(href)
            target = Path(unquote(urlparse(target_url).path))
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                problems.append(f"{rel}: broken link to {href}")
                continue
            if fragment and target.suffix == ".html":
                ids = page_ids.get(target)
                if ids is None:
                    continue  # a page outside the checked set (e.g. _static): existence is enough
                if unquote(fragment) not in ids:
                    problems.append(f"{rel}: link to missing anchor #{fragment} in {target.relative_to(html_dir)}")
    return problems, stats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("html_dir", nargs="?", default="_build/html")
    parser.add_argument("--screenshots", default="_build/screenshots")
    parser.add_argument("--chromium", default=os.environ.get("CHROMIUM", "/usr/bin/chromium"))
    args = parser.parse_args(argv)
    chromium = shutil.which(args.chromium) or (args.chromium if Path(args.chromium).exists() else None)
    if not chromium:
        print(
            f"chromium not found at {args.chromium}. Install Debian's chromium "
            "(sudo apt-get update && sudo apt-get install -y chromium) or pass --chromium PATH.",
            file=sys.stderr,
        )
        return 2
    start = time.monotonic()
    problems, stats = check_book(args.html_dir, args.screenshots, chromium)
    elapsed = time.monotonic() - start
    for problem in problems:
        print("FAIL", problem)
    print(
        f"browser check: {stats['pages']} pages, {stats['mjx']} typeset formulas, {stats['images']} images, "
        f"{stats['links']} internal links, {stats['requests']} requests, all local; "
        f"{len(problems)} problems ({elapsed:.0f} s)"
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
