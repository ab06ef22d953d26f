"""The nbval sanitizer (tests/nbval_sanitize.cfg) masks what varies and keeps 6 significant digits."""

import re
from pathlib import Path

import pytest
from nbval.plugin import get_sanitize_patterns

PATTERNS = get_sanitize_patterns((Path(__file__).parent / "nbval_sanitize.cfg").read_text(encoding="utf8"))


def sanitize(text):
    for regex, replace in PATTERNS:  # nbval applies them in file order, the same way
        text = re.sub(regex, replace, text)
    return text


@pytest.mark.parametrize(
    "a, b",
    [
        ("ratio 0.001300190001", "ratio 0.001300190099"),  # differ past the 6th significant digit
        ("1.41421356237", "1.41421399999"),
        ("123.4567891", "123.4567999"),
        ("[ 0.707107 -0.      ]", "[ 0.707107  0.      ]"),  # signed zero
        ("residual 2.2e-16", "residual -4.4e-17"),  # round-off below 1e-10
        ("<Foo at 0x7f3a5c2b1e80>", "<Foo at 0x55d0c0ffee00>"),
        ("Wall time: 1.23 s", "Wall time: 4.5 s"),
        ("/work/main/book/../figures/fig1.png", "/tmp/x/c/book/../figures/fig1.png"),
    ],
)
def test_machine_noise_is_masked(a, b):
    assert sanitize(a) == sanitize(b)


@pytest.mark.parametrize(
    "a, b",
    [
        ("ratio 0.00130", "ratio 0.00131"),  # a real difference in the 3rd digit
        ("1.41421", "1.41422"),  # the 6th significant digit still counts
        ("gamma 0.002", "gamma 0.003"),
        ("2.5e-05", "2.6e-05"),  # small but not round-off
        ("-0.5", "0.5"),  # a sign that is not a zero's
    ],
)
def test_real_differences_are_kept(a, b):
    assert sanitize(a) != sanitize(b)
