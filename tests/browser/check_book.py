"""Open every page of the built book in headless Chromium and check what a reader sees.

For every HTML page of ``_build/html`` (run by ``make test`` after the strict build):

* math is typeset by the bundled MathJax: every math element holds MathJax output (``mjx-container``), there
  is no TeX error, and no raw TeX (``\\[``, ``\\(``, ``$$``, ``\\begin{``, or a ``\\command``) is left in the
  visible prose;
* every ``<img>`` loaded (``complete`` and ``naturalWidth > 0``);
* every internal link resolves: the file exists and, when the link has ``#anchor``, the target page has an
  element with that id (checked from the DOM of the target page as the browser built it);
* nothing went to the network: every request was ``file://`` (or ``data:``/``blob:``); others are aborted in
  the browser and reported, and no ``<script>``/``<img>``/``<iframe>`` in the HTML points off the machine.

It also saves screenshots of ``book/05_experiment.html`` and ``book/10_report.html`` to ``--screenshots``.
The browser is Debian's ``chromium`` driven by Playwright (tests/browser/headless.py, shared with the PDF
build); no browser is downloaded.

Usage::

    python tests/browser/check_book.py _build/html [--screenshots DIR] [--chromium /usr/bin/chromium]
"""

import argparse
import re
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urldefrag, urlparse

sys.path.insert(0, str(Path(__file__).resolve().parent))
import headless  # noqa: E402

SCREENSHOT_PAGES = ("book/05_experiment.html", "book/10_report.html")
REFRESH = re.compile(r'<meta[^>]+http-equiv="refresh"[^>]+url=([^"\';>]+)', re.IGNORECASE)

PAGE_PROBE = r"""
async () => {
  const out = {};
  const maths = Array.from(document.querySelectorAll('.math'));
  out.math_sources = maths.length;
  out.untypeset = maths.filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.slice(0, 60));
  // Visible prose only: code, API signatures, MathJax output, scripts and print-only copies are removed first.
  const root = (document.querySelector('main') || document.body || document.documentElement).cloneNode(true);
  root.querySelectorAll('pre, code, script, style, mjx-container, .highlight, textarea, .onlyprint, .sig')
    .forEach(e => e.remove());
  const text = root.textContent;
  out.raw_tex = [];
  for (const pat of ['\\[', '\\]', '\\(', '\\)', '$$', '\\begin{', /\\[A-Za-z]{2,}/]) {
    const i = typeof pat === 'string' ? text.indexOf(pat) : text.search(pat);
    if (i >= 0) out.raw_tex.push(String(pat) + ' near: ' + JSON.stringify(text.slice(Math.max(0, i - 40), i + 40)));
  }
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
}
"""


class _Sources(HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag in ("script", "img", "iframe"):
            self.sources += [(tag, v) for k, v in attrs if k in ("src", "href") and v]


def static_problems(page, rel):
    parser = _Sources()
    parser.feed(page.read_text(encoding="utf8"))
    return [f"{rel}: <{tag}> loads external {src}" for tag, src in parser.sources
            if urlparse(src).scheme in ("http", "https") or src.startswith("//")]


def page_problems(rel, math, info, external):
    problems = [f"{rel}: network request {url}" for url in external]
    problems += [f"{rel}: MathJax script not bundled: {s}" for s in info["mathjax_scripts"]
                 if not s.startswith("file://")]
    if info["math_sources"] and not math["loaded"]:
        problems.append(f"{rel}: {info['math_sources']} math elements but MathJax did not load")
    if math["error"]:
        problems.append(f"{rel}: MathJax error {math['error']}")
    problems += [f"{rel}: MathJax could not typeset (TeX error or undefined macro): {s!r}"
                 for s in math["tex_errors"][:5]]
    problems += [f"{rel}: math not typeset by MathJax: {s!r}" for s in info["untypeset"][:5]]
    problems += [f"{rel}: raw TeX left in the text: {raw}" for raw in info["raw_tex"]]
    problems += [f"{rel}: image did not load: {src}" for src in info["broken_images"]]
    problems += [f"{rel}: notebook download link without download attribute: {link['href']}"
                 for link in info["download_links"] if link["href"].endswith(".ipynb") and not link["download"]]
    return problems


def link_problems(html_dir, page_ids, page_links):
    """Internal links: the file exists, and the anchor exists on the target page (ids as rendered)."""
    problems, count = [], 0
    for page, links in page_links.items():
        rel = page.relative_to(html_dir).as_posix()
        for href in links:
            if urlparse(href).scheme != "file":
                continue
            count += 1
            target_url, fragment = urldefrag(href)
            target = Path(unquote(urlparse(target_url).path))
            target = target / "index.html" if target.is_dir() else target
            if not target.exists():
                problems.append(f"{rel}: broken link to {href}")
            elif fragment and target in page_ids and unquote(fragment) not in page_ids[target]:
                problems.append(f"{rel}: link to missing anchor #{fragment} in {target.relative_to(html_dir)}")
    return problems, count


def check_book(html_dir, screenshots, chromium):
    html_dir = Path(html_dir).resolve()
    pages = sorted(p for p in html_dir.rglob("*.html") if "_static" not in p.parts and "_sources" not in p.parts)
    if not pages:
        raise SystemExit(f"no HTML pages under {html_dir}: build the book first (make book)")
    problems, page_ids, page_links = [], {}, {}
    stats = {"pages": 0, "images": 0, "mjx": 0, "links": 0, "requests": 0}
    with headless.offline_page(chromium) as (tab, requests):
        for page in pages:
            rel = page.relative_to(html_dir).as_posix()
            problems += static_problems(page, rel)
            redirect = REFRESH.search(page.read_text(encoding="utf8"))
            if redirect:  # e.g. index.html -> book/intro.html: check the target exists, do not render
                if not (page.parent / redirect.group(1)).resolve().exists():
                    problems.append(f"{rel}: redirect to missing {redirect.group(1)}")
                continue
            # Through about:blank first: once it has loaded, every request event of the previous page has been
            # delivered (events arrive in order), so none is counted against this page.
            tab.goto("about:blank")
            requests.clear()
            tab.goto(page.as_uri(), wait_until="load")
            math = tab.evaluate(headless.MATHJAX_DONE)
            info = tab.evaluate(PAGE_PROBE)
            external = sorted({u for u in requests if not headless.is_local(u)})
            problems += page_problems(rel, math, info, external)
            stats["pages"] += 1
            stats["images"] += info["images"]
            stats["mjx"] += math["mjx"]
            stats["requests"] += len(requests)
            page_ids[page], page_links[page] = set(info["ids"]), info["links"]
            if rel in SCREENSHOT_PAGES and screenshots:
                out = Path(screenshots) / (Path(rel).stem + ".png")
                out.parent.mkdir(parents=True, exist_ok=True)
                tab.screenshot(path=str(out), full_page=True)
                print(f"screenshot: {out}")
    more, stats["links"] = link_problems(html_dir, page_ids, page_links)
    return problems + more, stats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("html_dir", nargs="?", default="_build/html")
    parser.add_argument("--screenshots", default="_build/screenshots")
    parser.add_argument("--chromium", default=None, help="default: $CHROMIUM, else /usr/bin/chromium")
    args = parser.parse_args(argv)
    chromium = headless.find_chromium(args.chromium)
    if not chromium:
        print("chromium not found. Install Debian's chromium (sudo apt-get update && sudo apt-get install -y "
              "chromium) or pass --chromium PATH.", file=sys.stderr)
        return 2
    start = time.monotonic()
    problems, stats = check_book(args.html_dir, args.screenshots, chromium)
    for problem in problems:
        print("FAIL", problem)
    print(f"browser check: {stats['pages']} pages, {stats['mjx']} typeset formulas, {stats['images']} images, "
          f"{stats['links']} internal links, {stats['requests']} requests, all local; "
          f"{len(problems)} problems ({time.monotonic() - start:.0f} s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
