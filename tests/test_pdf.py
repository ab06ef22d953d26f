"""The whole-book PDF (make pdf: single-HTML build printed by headless Chromium, tools/build_pdf.py).

Checked from the PDF itself with poppler's pdfinfo/pdftotext (Debian's poppler-utils):

* a sane page count (the book is ~130 A4 pages; far fewer means pages were lost, far more a layout blow-up);
* the text layer holds the numbered boxes' titles and a sample of the paper's equations as typeset by MathJax
  (so the math was typeset before printing, and is searchable);
* no code line is clipped: every code and output line visible in print (listed by the build in
  companion.code-lines.json) is found whole in the text layer. Lines are compared without whitespace, since
  a wrapped line comes out as two; a line cut at the page edge would lose its end and not be found.

Under ``make test`` this runs in the ``test-pdf`` step, after ``make pdf``, with ``BOOK_BUILT_REQUIRED=1``
(a missing PDF fails); in a plain ``pytest tests`` without a PDF it is skipped.
"""

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PDF = Path(os.environ.get("BOOK_PDF", ROOT / "_build" / "pdf" / "companion.pdf"))
FOOTER = re.compile(r"^\s*\d+ / \d+\s*$", re.M)     # the page-number footer of tools/build_pdf.py

BOX_TITLES = [
    "Definition 1 (H∞ performance with bound γ)",
    "Theorem 1 (LMI-based H∞ controller)",
    "Theorem 2 (ARE-based H∞ controller)",
    "Corollary 1 (Closed-form solution)",
    "Remark 1",
]
# Equations of the paper as MathJax typesets them, compared without whitespace (subscripts come out as
# separate glyph runs): (4), (5), (8)'s B_w, the C8 of Sec. II, (11), (13), (16).
EQUATIONS = [
    "x e = x ∗m x d",                        # (4)
    "e = 1 − x e",                           # (5)
    "B w = H(x d )C 8 B",                    # (8)
    "diag(1, −1, −1, −1, 1, −1, −1, −1)",    # C8
    "PMP + C ARE = 0",                       # (11)
    "−PMP + I < 0",                          # (13)
    "e p = p d − p m",                       # (16)
]


def squeeze(text):
    return re.sub(r"\s+", "", text)


@pytest.fixture(scope="module")
def pdf():
    if not PDF.is_file():
        if os.environ.get("BOOK_BUILT_REQUIRED"):
            pytest.fail(f"no PDF at {PDF} (make pdf)")
        pytest.skip(f"no PDF at {PDF} (make pdf)")
    if not (shutil.which("pdftotext") and shutil.which("pdfinfo")):
        pytest.fail("pdftotext/pdfinfo not found: sudo apt-get install -y poppler-utils")
    return PDF


def pdftotext(pdf, *mode):
    out = subprocess.run(["pdftotext", *mode, "-enc", "UTF-8", str(pdf), "-"], capture_output=True, text=True,
                         check=True).stdout
    return FOOTER.sub("", out)


@pytest.fixture(scope="module")
def text(pdf):
    # Two readings of the same text layer: content-stream order (-raw) and physical layout (-layout). A code
    # line whose trailing comment is set apart, or which wraps across a page break, reads whole in one of them.
    return {mode: squeeze(pdftotext(pdf, mode)) for mode in ("-raw", "-layout")}


def test_page_count_is_sane(pdf):
    info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True, check=True).stdout
    pages = int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))
    assert 80 <= pages <= 300, pages
    assert re.search(r"^Page size:.*\(A4\)", info, re.M), info


def test_text_layer_has_the_box_titles_and_equations(text):
    for wanted in BOX_TITLES + EQUATIONS:
        assert squeeze(wanted) in text["-raw"] or squeeze(wanted) in text["-layout"], wanted
    for number in range(1, 17):          # every paper equation number is printed
        assert f"({number})" in text["-raw"]


def test_no_code_line_is_clipped(pdf, text):
    lines = json.loads(pdf.with_suffix(".code-lines.json").read_text(encoding="utf8"))
    assert len(lines) > 500
    missing = [line for line in lines if squeeze(line) not in text["-raw"] and squeeze(line) not in text["-layout"]]
    assert not missing, f"{len(missing)} code lines not found whole in the PDF, e.g. {missing[:5]}"
