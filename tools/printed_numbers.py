"""Compare printed outputs the way a reader does: same words, same numbers to their printed precision.

nbval compares a notebook's stored outputs with a fresh run string by string, after the regex sanitizer
(tests/nbval_sanitize.cfg) has masked what varies by nature (addresses, timings, paths). Regexes alone cannot
compare numbers robustly: any rounding or truncation to a fixed number of digits has boundaries, and a value
that sits on one flips with the last bit of round-off (1.2999999 vs 1.3000001 truncate to 1.29999 and 1.30000).
So conftest.py hands nbval's comparison to :func:`same_output`, which splits a text into

* its *skeleton*: the text with every number replaced by ``#`` and whitespace normalised (inside brackets any
  run of spaces and newlines is one space and none is kept next to a bracket, so NumPy's column widths and line
  wrapping -- which change when one entry gains a minus sign -- do not count; outside brackets runs of spaces
  are one space, newlines are kept), and
* its *numbers*, compared pairwise by :func:`same_number`.

Two printed numbers ``a`` and ``b`` are the same when ``|a - b| <= (qa + qb) / 2 + RELATIVE * max(|a|, |b|) +
ABSOLUTE``, where ``q`` is one unit in a number's last printed digit (0.001 for ``0.250``, 1e-7 for ``2.50e-05``,
0 for an integer such as ``17``, which therefore compares exactly). NumPy's ``1.`` and ``1.e-17`` had their
trailing zeros stripped, so their unit is unknown: they take the other number's.

Why this is provably stable. Let ``v1``, ``v2`` be the values two machines computed, ``|v1 - v2| <= eps`` with
``eps`` their round-off. Python's and NumPy's formatting round, so a printing ``p_i`` is within ``q_i / 2`` of
``v_i`` and ``|p1 - p2| <= eps + (q1 + q2) / 2``: whatever side of a rounding boundary each value falls on, the
printings differ by at most one unit in the last digit plus the round-off -- which the rule accepts whenever
``eps <= RELATIVE * |v| + ABSOLUTE``. Across x86-64 CPUs (other BLAS kernels) results differ at about 1e-12
relative, six orders below ``RELATIVE``; values below ``ABSOLUTE`` are round-off of zero, so ``-0.``,
``+0.000000``, ``-0.0e+00`` and ``2.2e-16`` all equal ``0``. Shortest-repr floats (``2.0`` vs
``2.0000000000000004``) are covered by ``RELATIVE``. For NumPy's stripped ``1.`` the array was rounded at the
other entry's unit or finer (NumPy prints up to its precision, then strips zeros), and two stripped printings
(``1.`` vs ``2.``) cannot come from values within round-off of each other.

What it gives up: a change of one unit in the last printed digit is indistinguishable from a boundary flip and
is accepted; print with one digit more than the claim needs. Integers are exact, so never print a float with
``.0f`` (a boundary could flip it); print counts as integers. ``nan`` and ``inf`` are words (equal only to
themselves; the output check refuses printed NaNs anyway).
"""

import re

RELATIVE = 1e-6     # far above cross-machine round-off (~1e-12 relative), far below what any claim needs
ABSOLUTE = 1e-10    # |x| below this is round-off of an exact zero at the book's scales (poses ~1, gains ~1e3)

# A number not glued to a word or to a decimal point: sign, mantissa, optional exponent.
# A full stop may follow (the end of a sentence), another decimal part may not (a version, "3.11.2").
NUMBER = re.compile(r"(?<![\w.])([-+]?)(\d+\.\d*|\.\d+|\d+)([eE][-+]?\d+)?(?!\w|\.\d)")
_OPEN, _CLOSE = ("[", "("), ("]", ")")


def quantum(token):
    """One unit in the last printed digit of ``token``: 0 for an integer, None for NumPy's ``1.`` (unknown)."""
    match = NUMBER.fullmatch(token)
    if match is None:
        raise ValueError(f"not a printed number: {token!r}")
    _, mantissa, exponent = match.groups()
    if mantissa.endswith("."):
        return None     # NumPy stripped the trailing zeros: the value is integral at the array's precision
    decimals = len(mantissa.partition(".")[2])
    if not exponent and decimals == 0:
        return 0.0
    return 10.0 ** ((int(exponent[1:]) if exponent else 0) - decimals)


def same_number(a, b):
    """Whether printed numbers ``a`` and ``b`` (strings) agree to their printed precision (see module doc)."""
    x, y = float(a), float(b)
    qa, qb = quantum(a), quantum(b)
    qa, qb = (qb if qa is None else qa), (qa if qb is None else qb)
    half_units = ((qa or 0.0) + (qb or 0.0)) / 2 * (1 + 1e-9)
    return abs(x - y) <= half_units + RELATIVE * max(abs(x), abs(y)) + ABSOLUTE


def split(text):
    """``(skeleton, numbers)`` of a printed text: see the module docstring."""
    numbers = [m.group(0) for m in NUMBER.finditer(text)]
    parts = re.split(r"(\s+)", NUMBER.sub("#", text))      # text, whitespace, text, ..., text
    depth = 0
    for k in range(0, len(parts), 2):
        for ch in parts[k]:
            depth = depth + 1 if ch in _OPEN else max(depth - 1, 0) if ch in _CLOSE else depth
        if k + 1 < len(parts):       # the whitespace after parts[k], at the bracket depth reached there
            if depth > 0:
                glued = parts[k][-1:] in _OPEN or parts[k + 2][:1] in _CLOSE
                parts[k + 1] = "" if glued else " "
            else:
                parts[k + 1] = "\n" * parts[k + 1].count("\n") or " "
    return "".join(parts), numbers


def same_output(a, b):
    """Whether two printed texts show the same words and the same numbers to their printed precision."""
    if a == b:
        return True
    skeleton_a, numbers_a = split(a)
    skeleton_b, numbers_b = split(b)
    return (skeleton_a == skeleton_b and len(numbers_a) == len(numbers_b)
            and all(same_number(x, y) for x, y in zip(numbers_a, numbers_b)))


class Printed(str):
    """A sanitized output string that nbval's ``!=`` compares with :func:`same_output`."""

    def __eq__(self, other):
        return isinstance(other, str) and same_output(str(self), str(other))

    def __ne__(self, other):
        return not self.__eq__(other)

    __hash__ = str.__hash__


def first_difference(a, b):
    """A short description of where two outputs differ, for failure messages (None when they agree)."""
    skeleton_a, numbers_a = split(a)
    skeleton_b, numbers_b = split(b)
    if skeleton_a != skeleton_b:
        k = next((i for i, (x, y) in enumerate(zip(skeleton_a, skeleton_b)) if x != y),
                 min(len(skeleton_a), len(skeleton_b)))
        return f"text differs at {skeleton_a[max(k - 30, 0):k + 30]!r} vs {skeleton_b[max(k - 30, 0):k + 30]!r}"
    if len(numbers_a) != len(numbers_b):
        return f"{len(numbers_a)} numbers vs {len(numbers_b)}"
    for x, y in zip(numbers_a, numbers_b):
        if not same_number(x, y):
            return f"{x} vs {y} (more than one unit in the last digit + {RELATIVE:g} relative)"
    return None

