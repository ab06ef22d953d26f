"""The browser check (tests/browser/check_book.py) reports what it promises to catch.

A two-page fake site with one defect of each kind; external requests are intercepted and failed inside the
browser, so nothing leaves the machine. Skipped where Debian's chromium is not installed. The browser is driven by
Playwright (tests/browser/headless.py), as in the real check.
"""

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "browser"))
import check_book  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("/usr/bin/chromium")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")

# A 1x1 PNG.
PIXEL = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360f8cfc0000003010100c9fe92ef0000000049454e44ae426082"
)


def test_each_kind_of_defect_is_reported(tmp_path):
    (tmp_path / "pixel.png").write_bytes(PIXEL)
    (tmp_path / "good.html").write_text(
        '<html><body><main><h1 id="top">Good</h1><img src="pixel.png"><a href="bad.html#here">x</a>'
        "</main></body></html>"
    )
    (tmp_path / "bad.html").write_text(
        '<html><body><main><h1 id="here">Bad</h1>'
        '<img src="missing.png">'
        '<img src="https://example.invalid/remote.png">'
        '<a href="nowhere.html">dead link</a>'
        '<a href="good.html#no-such-anchor">dead anchor</a>'
        "<p>Raw TeX left: $$x^2$$</p>"
        "<p>A title whose math became its source: The H_\\infty designs</p>"
        "</main></body></html>"
    )
    problems, stats = check_book.check_book(tmp_path, None, CHROMIUM)
    text = "\n".join(problems)
    assert stats["pages"] == 2
    assert "bad.html: image did not load" in text and "missing.png" in text
    assert "network request https://example.invalid/remote.png" in text
    assert "<img> loads external https://example.invalid/remote.png" in text
    assert "broken link" in text and "nowhere.html" in text
    assert "missing anchor #no-such-anchor" in text
    assert "raw TeX left in the text: $$" in text
    assert "raw TeX left in the text: /\\\\[A-Za-z]{2,}/" in text and "H_" in text
    assert not [p for p in problems if p.startswith("good.html")], text
