"""nbval's comparison: the regex masks of tests/nbval_sanitize.cfg, then printed numbers compared to their
printed precision (tools/printed_numbers.py, installed into nbval by conftest.py).

The proof that stored outputs cannot flip on round-off is in printed_numbers' docstring; the tests here check
it on the patterns that broke the old 6-digit truncation, on real NumPy printing, and on every float stored in
book/: each is perturbed by a few ulps, by 1e-12 relative and across the rounding boundary of its own format,
re-printed in that format, and the comparison must still pass.
"""

import json
import math
import os
import re
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from nbval.plugin import IPyNbCell, get_sanitize_patterns

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import check_outputs  # noqa: E402
import printed_numbers  # noqa: E402
from printed_numbers import NUMBER, quantum  # noqa: E402

CFG = (ROOT / "tests" / "nbval_sanitize.cfg").read_text(encoding="utf8")
PATTERNS = get_sanitize_patterns(CFG)
NOTEBOOKS = sorted((ROOT / "book").glob("*.ipynb"))


def masked(text):
    for regex, replace in dict(PATTERNS).items():  # nbval keys them by regex and applies them in file order
        text = re.sub(regex, replace, text)
    return text


def match(a, b):
    """What nbval decides for a stored output ``a`` and a fresh one ``b``."""
    return printed_numbers.Printed(masked(a)) == printed_numbers.Printed(masked(b))


def test_no_two_patterns_share_a_regex():
    regexes = [r for r, _ in PATTERNS]
    assert len(regexes) == len(set(regexes)), "nbval would keep only the last of two equal regexes"
    assert len(PATTERNS) == CFG.count("\nregex: ")


@pytest.mark.parametrize(
    "a, b",
    [
        # what varies by nature: masked by the regexes
        ("<Foo at 0x7f3a5c2b1e80>", "<Foo at 0x55d0c0ffee00>"),
        ("Wall time: 1.23 s", "Wall time: 4.5 s"),
        ("solved in 12.5 ms", "solved in 3 ms"),
        ("/work/main/book/../figures/fig1.png", "/tmp/x/c/book/../figures/fig1.png"),
        # round-off in long printings
        ("ratio 0.001300190001", "ratio 0.001300190099"),
        ("1.41421356237", "1.41421399999"),
        ("123.4567891", "123.4567999"),
        ("2.0", "2.0000000000000004"),
        ("1.2999999", "1.3000001"),                                # the old truncation flipped these
        ("1234567.891", "1234567.892"),                            # long integer part
        ("12345678901.25", "12345678901.2500004"),
        # signed and tiny zeros, in every notation
        ("[ 0.707107 -0.      ]", "[ 0.707107  0.      ]"),
        ("[-0.  0.  1.  1.  1.  1.  0.  0.]", "[0. 0. 1. 1. 1. 1. 0. 0.]"),   # NumPy widens every column
        ("[0. 1.]", "[ 0.  1.]"),                                  # a zero after "["
        ("e = -0.000000", "e = +0.000000"),
        ("-0.0e+00", "0.0e+00"),
        ("residual 2.2e-16", "residual -4.4e-17"),
        ("[0. 1.]", "[1.e-17 1.e+00]"),                            # NumPy switching to e-notation for a tiny entry
        ("x = 0.000", "x = -0.000"),
        ("| -0.0000 |", "|  0.0000 |"),                            # a padded table column
        # a value on the rounding boundary of its format: one unit in the last digit
        ("ratio 0.00130", "ratio 0.00131"),
        ("2.5e-05", "2.6e-05"),
        ("[0.12345678 1.        ]", "[0.12345679 1.00000001]"),
        ("the ratio is 0.00130.", "the ratio is 0.00131."),    # at the end of a sentence
    ],
)
def test_machine_noise_is_masked(a, b):
    assert match(a, b), printed_numbers.first_difference(masked(a), masked(b))


@pytest.mark.parametrize(
    "a, b",
    [
        ("ratio 0.00130", "ratio 0.00132"),      # two units in the last digit: a real difference
        ("1.41421", "1.41425"),
        ("gamma 0.002", "gamma 0.004"),
        ("2.5e-05", "2.8e-05"),
        ("-0.5", "0.5"),                         # a sign that is not a zero's
        ("29 entries", "30 entries"),            # integers are exact
        ("[0. 1.]", "[0. 2.]"),
        ("[0. 1.]", "[0. 1. 2.]"),               # one number more
        ("alpha 2.37", "beta 2.37"),
        ("a\nb", "a b"),                         # newlines outside brackets count
        ("1e-3", "1e-1"),
        ("nan", "0.0"),
        ("python 3.11.2", "python 3.11.3"),      # not a number: compared as text
        ("the ratio is 0.00130.", "the ratio is 0.00132."),
    ],
)
def test_real_differences_are_kept(a, b):
    assert not match(a, b)


def test_quantum_is_one_unit_in_the_last_printed_digit():
    assert quantum("0.250") == pytest.approx(1e-3)
    assert quantum("-2.50e-05") == pytest.approx(1e-7)
    assert quantum("1e3") == pytest.approx(1e3)
    assert quantum("17") == 0.0
    assert quantum("1.") is quantum("-0.") is quantum("1.e-17") is None
    with pytest.raises(ValueError):
        quantum("x1")


@pytest.mark.parametrize("printer", [repr, str, lambda a: np.array2string(a, max_line_width=40),
                                     lambda a: np.array2string(a, precision=3, suppress_small=True)])
@pytest.mark.parametrize("shape", [(8,), (13,), (4, 4)])
def test_numpy_printing_of_round_off_noise(printer, shape):
    # Exact zeros and ones, as the eigenvalues of N N+ are, against the same values with round-off of either
    # sign: NumPy widens columns, re-wraps lines, switches notation -- the comparison must not care.
    rng = np.random.default_rng(7)
    exact = rng.integers(0, 2, size=shape).astype(float)
    exact.flat[0] = 0.0
    for trial in range(20):
        noisy = exact + rng.choice([-1, 1], size=shape) * 10.0 ** rng.uniform(-18, -12, size=shape)
        assert match(printer(exact), printer(noisy)), (printer(exact), printer(noisy))
        assert match(printer(exact), printer(np.where(exact == 0, -0.0, exact)))
    changed = exact.copy()
    changed.flat[-1] += 0.5
    assert not match(printer(exact), printer(changed))


def test_nbval_compare_outputs_uses_the_printed_comparison(monkeypatch):
    # nbval's own compare_outputs, with the sanitize method conftest.py installs for --nbval runs: a widened
    # -0. column passes, a changed number fails (and nbval reports it).
    import conftest

    monkeypatch.setenv("DQLIB_OUTPUT_DIR", os.environ["DQLIB_OUTPUT_DIR"])   # restored afterwards

    config = SimpleNamespace(option=SimpleNamespace(nbval=True, nbval_lax=False))
    regex_only = IPyNbCell.sanitize
    try:
        conftest.pytest_configure(config)
        assert IPyNbCell.sanitize is not regex_only
        cell = SimpleNamespace(parent=SimpleNamespace(skip_compare=("metadata", "execution_count"),
                                                      sanitize_patterns=dict(PATTERNS)),
                               colors=SimpleNamespace(OKBLUE="", FAIL="", ENDC=""), comparison_traceback=[])
        cell.sanitize = lambda s: IPyNbCell.sanitize(cell, s)
        cell.format_output_compare = lambda key, left, right: cell.comparison_traceback.append((key, left, right))

        def stream(text):
            return [SimpleNamespace(output_type="stream", name="stdout", text=text)]

        assert IPyNbCell.compare_outputs(cell, stream("[0. 0. 1.] at 0x7f3a5c2b1e80\n"),
                                         stream("[-0.  0.  1.] at 0x55d0c0ffee00\n"))
        assert not cell.comparison_traceback
        assert not IPyNbCell.compare_outputs(cell, stream("[0. 0. 1.]\n"), stream("[0. 0. 2.]\n"))
        assert cell.comparison_traceback
    finally:
        IPyNbCell.sanitize = regex_only
        conftest.pytest_unconfigure(config)


# --- every float stored in book/, perturbed --------------------------------------------------------------------

def compared_texts(path):
    """Every string nbval compares for one notebook: streams merged per name, text MIME types."""
    nb = json.loads(path.read_text(encoding="utf8"))
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        streams = {}
        for output in cell.get("outputs", []):
            if output["output_type"] == "stream":
                streams[output["name"]] = streams.get(output["name"], "") + "".join(output["text"])
            for mime, value in output.get("data", {}).items():
                if mime.startswith("text/") or mime == "image/svg+xml":
                    yield "".join(value)
        yield from streams.values()


def reprint(token, value):
    """``value`` printed in the format ``token`` was printed in (decimals, notation, sign, exponent width)."""
    sign, mantissa, exponent = NUMBER.fullmatch(token).groups()
    decimals = len(mantissa.partition(".")[2])
    plus = "+" if sign == "+" else ""
    if exponent:
        text = f"{value:{plus}.{decimals}e}"
        body, _, exp = text.partition("e")
        width = len(exponent.lstrip("eE+-"))
        exp_sign = "-" if int(exp) < 0 else ("+" if "+" in exponent or "-" in exponent else "")
        text = f"{body}{exponent[0]}{exp_sign}{abs(int(exp)):0{width}d}"
    else:
        text = f"{value:{plus}.{decimals}f}"
    if "." in mantissa and decimals == 0:          # NumPy's "1." style keeps its trailing point
        body, e, exp = text.partition("e" if "e" in text else "E")
        text = body + "." + (e + exp if e else "")
    if mantissa.startswith("."):
        text = text.replace("0.", ".", 1)
    return text


def perturbations(token):
    """Re-printings of ``token`` a different CPU could produce."""
    value = float(token)
    ulp = math.ulp(value) if value else 5e-324
    for k in (-3, 3):
        yield reprint(token, value + k * ulp)
    for rel in (-1e-12, 1e-12):
        yield reprint(token, value * (1 + rel) if value else rel * 1e-4)   # a zero gains round-off of either sign
    q = quantum(token)
    if q:      # the value sits on the rounding boundary of its format: each side of it, by 1e-12 relative
        edge = value + q / 2
        yield reprint(token, edge * (1 - 1e-12) - 1e-300)
        yield reprint(token, edge * (1 + 1e-12) + 1e-300)
    elif "." in token:   # NumPy's "1.": integral at precision 8, so round-off can print 8 more digits
        yield token.replace(".", ".00000001", 1) if "e" not in token.lower() else token


def is_float(token):
    return "." in token or "e" in token.lower()


def float_tokens(text):
    return [m for m in NUMBER.finditer(text) if is_float(m.group(0))]


def test_every_stored_float_survives_round_off():
    counts = {"notebooks": 0, "texts": 0, "floats": 0, "variants": 0}
    failures = []
    for path in NOTEBOOKS:
        counts["notebooks"] += 1
        for text in compared_texts(path):
            tokens = float_tokens(text)
            counts["texts"] += 1
            counts["floats"] += len(tokens)
            for m in tokens:
                for variant in perturbations(m.group(0)):
                    counts["variants"] += 1
                    perturbed = text[:m.start()] + variant + text[m.end():]
                    if not match(text, perturbed):
                        failures.append(f"{path.name}: {m.group(0)!r} -> {variant!r}")
            # and all at once, each by its own boundary flip
            flipped = NUMBER.sub(lambda m: list(perturbations(m.group(0)))[-1] if is_float(m.group(0))
                                 else m.group(0), text)
            counts["variants"] += 1
            if not match(text, flipped):
                failures.append(f"{path.name}: all floats at once: {printed_numbers.first_difference(text, flipped)}")
    print("perturbation test:", counts)
    assert counts["floats"] > 500, counts      # the book prints hundreds of floats; a parsing slip would hide them
    assert not failures, f"{len(failures)} of {counts['variants']} perturbations change the comparison:\n" + \
        "\n".join(failures[:20])


def test_stored_outputs_print_no_negative_zero_nan_or_stderr():
    found = {p.name: check_outputs.problems(p) for p in NOTEBOOKS}
    found = {k: v for k, v in found.items() if v}
    assert not found, "stored outputs a reader must not see (tools/check_outputs.py):\n" + "\n".join(
        f"{k}: {f}" for k, v in found.items() for f in v)


@pytest.mark.parametrize("text, bad", [
    ("[ 0.  1. -0.]", True), ("x = -0.000", True), ("-0.0e+00", True),
    ("-0.5", False), ("-0.05", False), ("ratio nan", True), ("NaN", True), ("-nan", True),
    ("nano", False), ("financial", False), ("[0. 1.]", False),
    ("residual 3.7e-16", True), ("| 6e-17 |", True), ("-2.5e-15", True), ("1.7e-300", True),
    ("< 1e-14", False), ("tolerance 1.0e-15", False), ("(2.2e-13)", False), ("1.2e-09", False), ("x2e-16", False),
])
def test_the_output_check_patterns(text, bad):
    hit = bool(check_outputs.NEGATIVE_ZERO.search(text) or check_outputs.NAN.search(text)
               or check_outputs.ROUND_OFF.search(text))
    assert hit == bad
