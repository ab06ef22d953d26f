"""Debian's Chromium, headless and offline, through Playwright: shared by the browser check and the PDF build.

Playwright (PyPI) drives the system browser given by ``executable_path``; it never downloads one. Every
request a page makes is recorded, and anything that is not a local file (``file:``, ``data:``, ``blob:``) is
aborted inside the browser, so nothing leaves the machine and the caller can report what was attempted.
"""

import contextlib
import os
import re
import shutil
from pathlib import Path
from urllib.parse import urlparse

LOCAL_SCHEMES = ("file", "data", "blob", "about", "chrome-error")
NETWORK_URL = re.compile(r"^(?!(file|data|blob|about|chrome-error):)")   # anything that is not local
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
                 "--allow-file-access-from-files"]
PAGE_TIMEOUT_MS = 120_000

# Resolves once the bundled MathJax (if the page loads it) has finished its first typesetting pass; reports
# what was typeset and every TeX error (MathJax's <mjx-merror>, or an undefined macro drawn in red).
MATHJAX_DONE = r"""
async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const hasScript = Array.from(document.scripts).some(s => /mathjax/i.test(s.src));
  for (let i = 0; hasScript && i < 400 && !(window.MathJax && MathJax.startup && MathJax.startup.promise); i++)
    await sleep(50);
  const out = {loaded: !!(window.MathJax && MathJax.startup), error: null};
  if (out.loaded && MathJax.startup.promise) {
    try { await MathJax.startup.promise; } catch (e) { out.error = String(e); }
  }
  out.mjx = document.querySelectorAll('mjx-container').length;
  out.tex_errors = Array.from(document.querySelectorAll('mjx-container')).filter(c =>
      c.querySelector('mjx-merror, [style*="color: red"], [mathcolor="red"], [data-mjx-error]'))
    .map(c => (c.parentElement.getAttribute('data-tex') || c.textContent || '').slice(0, 60));
  return out;
}
"""


def is_local(url):
    return urlparse(url).scheme in LOCAL_SCHEMES


def find_chromium(explicit=None):
    """The Chromium executable: ``explicit``, else ``$CHROMIUM``, else Debian's ``/usr/bin/chromium``."""
    name = explicit or os.environ.get("CHROMIUM") or "/usr/bin/chromium"
    return shutil.which(name) or (name if Path(name).is_file() else None)


@contextlib.contextmanager
def offline_page(chromium, width=1280, height=1600):
    """Yield ``(page, requests)``: a Playwright page and the list of every URL it requests from now on."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(viewport={"width": width, "height": height}, service_workers="block")
            requests = []
            context.on("request", lambda request: requests.append(request.url))
            # A pattern (matched inside the driver), not a Python predicate: local requests never wait for Python.
            context.route(NETWORK_URL, lambda route: route.abort("blockedbyclient"))
            page = context.new_page()
            page.set_default_timeout(PAGE_TIMEOUT_MS)
            yield page, requests
        finally:
            browser.close()
