"""Print the single-HTML build of the book to one A4 PDF with headless Chromium, offline.

    python tools/build_pdf.py [_build/singlehtml] [--out _build/pdf/companion.pdf] [--copy-to _build/html]

Jupyter Book 1's own ``--builder pdfhtml`` cannot run here (it asks Playwright to download a browser). Instead
``make pdf`` builds the whole book as one HTML page (``--builder custom --custom-builder singlehtml``, from the
stored notebook outputs) and this script prints it with Debian's Chromium through Playwright
(tests/browser/headless.py, the launcher the browser check uses; every non-local request is aborted):

1. load the page, wait for the bundled MathJax to finish typesetting (a TeX error fails the build);
2. switch to print media: _static/print.css (A4, no navigation, code wrapped instead of scrolled);
   (the page is first copied to the build's root, where its relative URLs point: see root_level_copy);
3. shrink any display equation or table wider than the page to fit it (CSS zoom), then check that no code
   block, equation or table is still wider than its box (nothing clipped) and that no request left the machine;
4. print to A4 with page numbers, and write next to the PDF ``companion.code-lines.json``: every code and
   output line visible in print, which tests/test_pdf.py finds in the PDF's text layer.
"""

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "browser"))
import headless  # noqa: E402

A4_MARGIN_MM = {"top": 14, "bottom": 16, "left": 14, "right": 14}
MM_TO_PX = 96 / 25.4
# Lay the page out at the printed width, so what is measured below is what is printed.
CONTENT_WIDTH_PX = round((210 - A4_MARGIN_MM["left"] - A4_MARGIN_MM["right"]) * MM_TO_PX)
FOOTER = ('<div style="font-size:8px;width:100%;text-align:center;color:#555;font-family:sans-serif">'
          '<span class="pageNumber"></span> / <span class="totalPages"></span></div>')

FIT_AND_MEASURE = r"""
async () => {
  const imgs = Array.from(document.images);
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  const visible = e => e.offsetParent !== null && !e.closest('details:not([open])');
  const main = document.querySelector('main') || document.body;
  const fitted = [];
  // Display math and tables wider than their box: scale them down to fit (CSS zoom re-lays them out).
  for (const e of main.querySelectorAll('mjx-container[display="true"], table')) {
    if (!visible(e)) continue;
    const box = e.tagName === 'TABLE' ? e.parentElement.clientWidth : e.clientWidth;
    if (e.scrollWidth > box + 1) { e.style.zoom = (box / e.scrollWidth).toFixed(4); fitted.push(e.tagName); }
  }
  const clipped = [];
  for (const e of main.querySelectorAll('pre, mjx-container[display="true"], table')) {
    if (!visible(e)) continue;
    const box = e.tagName === 'TABLE' ? e.parentElement.clientWidth : e.clientWidth;
    if (e.scrollWidth > box + 1) clipped.push(e.tagName + ': ' + (e.innerText || '').slice(0, 80));
  }
  const code_lines = [];
  for (const pre of main.querySelectorAll('pre')) {
    if (!visible(pre)) continue;
    for (const line of pre.innerText.split('\n')) if (line.trim()) code_lines.push(line);
  }
  return {fitted, clipped, code_lines, images: imgs.length,
          broken_images: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)};
}
"""


def root_level_copy(singlehtml):
    """The single page, moved to the build's root, where its relative URLs point.

    Sphinx's singlehtml builder writes the book to ``book/intro.html`` (the root document's path) but computes
    every relative URL (``_static/``, ``_images/``) as if the page sat at the build root. A copy at the root,
    with its self-links made in-page (``#anchor``), loads its styles, scripts and images.
    """
    source = singlehtml / "book" / "intro.html"
    html = source.read_text(encoding="utf8").replace('href="book/intro.html#', 'href="#')
    page = singlehtml / "companion.html"
    page.write_text(html, encoding="utf8")
    return page


def print_book(html_file, pdf, chromium):
    """Print ``html_file`` to ``pdf``; return a report dict. Raises RuntimeError listing every problem."""
    with headless.offline_page(chromium, width=CONTENT_WIDTH_PX, height=1100) as (page, requests):
        page.goto(Path(html_file).resolve().as_uri(), wait_until="load")
        math = page.evaluate(headless.MATHJAX_DONE)
        page.emulate_media(media="print")
        report = page.evaluate(FIT_AND_MEASURE)
        problems = [f"TeX error: {t!r}" for t in math["tex_errors"]]
        problems += [f"MathJax error: {math['error']}"] if math["error"] else []
        problems += [] if math["loaded"] else ["MathJax did not load"]
        problems += [f"clipped in print: {c}" for c in report["clipped"]]
        problems += [f"image did not load: {src}" for src in report["broken_images"]]
        problems += [f"network request {u}" for u in sorted({u for u in requests if not headless.is_local(u)})]
        if problems:
            raise RuntimeError("\n".join(problems))
        pdf.parent.mkdir(parents=True, exist_ok=True)
        page.pdf(path=str(pdf), format="A4", print_background=True, display_header_footer=True,
                 header_template="<span></span>", footer_template=FOOTER,
                 margin={side: f"{mm}mm" for side, mm in A4_MARGIN_MM.items()})
    report["mjx"] = math["mjx"]
    report["requests"] = len(requests)
    return report


def page_count(pdf):
    """Pages of ``pdf``, from poppler's ``pdfinfo`` (Debian's poppler-utils, as tests/test_pdf.py uses)."""
    import re
    import subprocess

    if shutil.which("pdfinfo") is None:
        return "?"     # poppler-utils missing: the PDF is written all the same (tests/test_pdf.py needs it)
    info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True, check=True).stdout
    return int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("singlehtml", nargs="?", type=Path, default=ROOT / "_build" / "singlehtml")
    parser.add_argument("--out", type=Path, default=ROOT / "_build" / "pdf" / "companion.pdf")
    parser.add_argument("--copy-to", type=Path, default=None,
                        help="also copy the PDF into this directory (the HTML book links to ../companion.pdf)")
    parser.add_argument("--chromium", default=None)
    args = parser.parse_args(argv)
    chromium = headless.find_chromium(args.chromium)
    if not chromium:
        print("chromium not found: sudo apt-get install -y chromium, or set CHROMIUM=/path", file=sys.stderr)
        return 2
    if not (args.singlehtml / "book" / "intro.html").is_file():
        print(f"no single-HTML build under {args.singlehtml}: run make pdf", file=sys.stderr)
        return 2
    page = root_level_copy(args.singlehtml)
    start = time.monotonic()
    try:
        report = print_book(page, args.out, chromium)
    except RuntimeError as problems:
        print(f"PDF not written:\n{problems}", file=sys.stderr)
        return 1
    lines = args.out.with_suffix(".code-lines.json")
    lines.write_text(json.dumps(report["code_lines"], ensure_ascii=False, indent=0), encoding="utf8")
    if args.copy_to is not None and args.copy_to.is_dir():
        shutil.copy2(args.out, args.copy_to / args.out.name)
    print(f"PDF: {args.out} ({page_count(args.out)} pages, {args.out.stat().st_size / 1e6:.1f} MB) in "
          f"{time.monotonic() - start:.0f} s; {report['mjx']} formulas, {report['images']} images, "
          f"{len(report['code_lines'])} code lines, {len(report['fitted'])} wide items shrunk to fit, "
          f"{report['requests']} requests, all local")
    return 0


if __name__ == "__main__":
    sys.exit(main())
