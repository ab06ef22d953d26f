"""Equation and theorem numbers in the built book are the paper's.

The book labels exactly the paper's numbered equations, ``(eqN)`` for the paper's (N), and the HTML numbers
labelled equations in reading order across the whole book (multitoc numbering). So the numbers agree only as
long as no other display is labelled and the pages keep the paper's order: this test fails the moment a new
labelled equation shifts the rest. It checks every equation anchor, every {eq} reference, and the sphinx-proof
boxes (``definition-1``, ``theorem-1``, ``theorem-2``, ``corollary-1``, ``remark-1``) and their {prf:ref}s.

It reads the built HTML (``$BOOK_HTML``, default ``_build/html``). Under ``make test`` it runs in the
``test-built`` step after the strict build, with ``BOOK_BUILT_REQUIRED=1`` so a missing build fails; in a plain
``pytest tests`` before any build it is skipped.
"""

import os
import re
from pathlib import Path

import pytest
from bs4 import BeautifulSoup

ROOT = Path(__file__).resolve().parent.parent
HTML = Path(os.environ.get("BOOK_HTML", ROOT / "_build" / "html"))
PAPER_EQUATIONS = set(range(1, 17))       # the paper numbers (1)-(16)
BOXES = {"definition-1": "Definition 1", "theorem-1": "Theorem 1", "theorem-2": "Theorem 2",
         "corollary-1": "Corollary 1", "remark-1": "Remark 1"}


@pytest.fixture(scope="module")
def pages():
    if not (HTML / "index.html").is_file():
        if os.environ.get("BOOK_BUILT_REQUIRED"):
            pytest.fail(f"no built book at {HTML}")
        pytest.skip(f"no built book at {HTML} (run the strict build first)")
    return {p.relative_to(HTML).as_posix(): BeautifulSoup(p.read_text(encoding="utf8"), "html.parser")
            for p in sorted((HTML / "book").glob("*.html"))}


def test_every_labelled_equation_has_the_papers_number(pages):
    seen = {}
    for name, soup in pages.items():
        for eqno in soup.select("span.eqno"):
            link = eqno.find("a", class_="headerlink")
            label = link["href"].removeprefix("#equation-")
            number = eqno.get_text().replace(link.get_text(), "").strip()
            match = re.fullmatch(r"eq(\d+)", label)
            assert match, f"{name}: labelled equation {label!r} is not one of the paper's (label only eqN)"
            assert number == f"({match.group(1)})", f"{name}: {label} is numbered {number}"
            assert label not in seen, f"{label} labelled twice ({seen[label]}, {name})"
            seen[label] = name
    assert {int(label[2:]) for label in seen} == PAPER_EQUATIONS


def test_every_equation_reference_shows_the_papers_number(pages):
    count = 0
    for name, soup in pages.items():
        for a in soup.select('a.reference[href*="#equation-"]'):
            label = a["href"].split("#equation-")[1]
            assert a.get_text().strip() == f"({label.removeprefix('eq')})", f"{name}: {a}"
            count += 1
    assert count > 20


def test_theorem_boxes_are_numbered_as_in_the_paper(pages):
    found = {}
    for name, soup in pages.items():
        for box in soup.select("div.proof[id]"):
            if box["id"] in BOXES:
                found[box["id"]] = box.select_one("span.caption-number").get_text().strip()
    assert found == BOXES
    refs = [(name, a) for name, soup in pages.items() for a in soup.select("a.reference[href]")
            if a["href"].split("#")[-1] in BOXES]
    assert refs
    for name, a in refs:
        assert a.get_text().strip() == BOXES[a["href"].split("#")[-1]], f"{name}: {a}"
