"""The reproduction ledger: every quantitative claim of the paper beside ours.

Notebooks call :func:`record_claims` with the claims they check; the entries
are merged by ``id`` into ``figures/claims.json`` (sorted by ``id``, so the
file does not depend on the order the notebooks run in), and the
"Reproduction report" page renders that file with :func:`claims_table`.

An entry has exactly the fields :data:`FIELDS`:

``id``
    Stable identifier, e.g. ``"V.x_init"``; entries are merged by it.
``paper_section``
    Where the paper makes the claim (``"V"``, ``"IV-B"``, ...).
``quantity``
    What is compared, in words.
``paper_value``, ``our_value``
    Numbers, lists of numbers, strings, booleans or ``None`` (nothing
    stated).  A paper value such as ``"< 0.002"`` is a bound the paper claims
    our value satisfies.
``tolerance``
    Largest accepted ``|paper - ours|`` (entry by entry for lists), or ``None``.
``status``
    One of :data:`STATUSES`.
``model``
    One of :data:`MODELS`: the error model (eq. (8)), the robot in the loop,
    pure kinematics, or ``None`` when no model is involved.
``alpha``
    The Corollary 1 / Theorem 2 parameter the value was computed with, or ``None``.
``note``
    Why the entry differs or is not stated, where the evidence is; required
    unless the entry is ``reproduced``.
"""

import json
import math
import os
import re
import tempfile
from numbers import Integral, Real
from pathlib import Path

__all__ = ["FIELDS", "STATUSES", "MODELS", "check_claim", "load_claims", "record_claims",
           "claims_table", "status_counts", "format_value", "parse_bound", "markdown_table",
           "save_data", "load_data"]

FIELDS = ("id", "paper_section", "quantity", "paper_value", "our_value", "tolerance",
          "status", "model", "alpha", "note")
STATUSES = ("reproduced", "differs", "not stated in the paper")
MODELS = ("error", "robot", "kinematics", None)
_SIGNIFICANT = 6
_NOISE_FLOOR = 1e-12   # stored values smaller than this in magnitude are round-off: stored as 0.0


def _plain(value):
    """NumPy scalars and arrays -> Python floats/ints/lists, floats to 6 significant digits."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()          # numpy scalar or array
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        value = float(value)
        if abs(value) < _NOISE_FLOOR:
            return 0.0      # round-off (e.g. -1.7e-16 for an exact zero) would differ between machines
        if math.isfinite(value):
            # Stored values keep 6 significant digits, the precision the book compares at.
            return float(f"{value:.{_SIGNIFICANT}g}")
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    raise ValueError(f"ledger values must be numbers, strings, lists or None, got {type(value).__name__}")


def _is_number(x):
    return isinstance(x, Real) and not isinstance(x, bool)


_BOUND = re.compile(r"^\s*(<=|>=|<|>|≤|≥)\s*([-+0-9.eE]+)\s*$")


def parse_bound(value):
    """``("<", 0.002)`` for a paper value written as a bound such as ``"< 0.002"``, else ``None``.

    The operators ``<``, ``<=``, ``>``, ``>=`` (and ``≤``, ``≥``) are understood.
    """
    if not isinstance(value, str):
        return None
    match = _BOUND.match(value)
    if match is None:
        return None
    op = {"≤": "<=", "≥": ">="}.get(match.group(1), match.group(1))
    return op, float(match.group(2))


def _violation(bound, ours):
    # How far ``ours`` lies outside the bound: 0 inside, inf when ours is not a number.
    op, limit = bound
    if not _is_number(ours):
        return math.inf
    excess = ours - limit if op in ("<", "<=") else limit - ours
    if excess < 0 or (excess == 0 and op in ("<=", ">=")):
        return 0.0
    return max(excess, math.ulp(limit))  # touching a strict bound counts as outside


def _distance(a, b):
    bound = parse_bound(a)
    if bound is not None:
        return _violation(bound, b)
    if a == b:
        return 0.0
    if _is_number(a) and _is_number(b):
        return abs(a - b)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return max((_distance(x, y) for x, y in zip(a, b)), default=0.0)
    return math.inf


def check_claim(claim):
    """Raise ``ValueError`` unless ``claim`` is a well-formed, honest ledger entry.

    A ``reproduced`` entry must have numeric values (or equal-length lists of
    them) within ``tolerance`` of each other, entry by entry, or equal values
    of any other kind; a paper value written as a bound (``"< 0.002"``, see
    :func:`parse_bound`) is reproduced when our value satisfies it with the
    slack ``tolerance``.  Every other status must carry a non-empty ``note``
    that says why.
    """
    if not isinstance(claim, dict):
        raise ValueError(f"a claim must be a dict, got {type(claim).__name__}")
    missing = [f for f in FIELDS if f not in claim]
    extra = [f for f in claim if f not in FIELDS]
    if missing or extra:
        raise ValueError(f"claim {claim.get('id')!r}: missing fields {missing}, unknown fields {extra}")
    for field in ("id", "paper_section", "quantity"):
        if not isinstance(claim[field], str) or not claim[field].strip():
            raise ValueError(f"claim {claim['id']!r}: {field} must be a non-empty string")
    if claim["status"] not in STATUSES:
        raise ValueError(f"claim {claim['id']!r}: status must be one of {STATUSES}, got {claim['status']!r}")
    if claim["model"] not in MODELS:
        raise ValueError(f"claim {claim['id']!r}: model must be one of {MODELS}, got {claim['model']!r}")
    if claim["alpha"] is not None and not _is_number(claim["alpha"]):
        raise ValueError(f"claim {claim['id']!r}: alpha must be a number or None, got {claim['alpha']!r}")
    tol = claim["tolerance"]
    if tol is not None and not (_is_number(tol) and tol >= 0):
        raise ValueError(f"claim {claim['id']!r}: tolerance must be a number >= 0 or None, got {tol!r}")
    if claim["status"] == "reproduced":
        if tol is None:
            raise ValueError(f"claim {claim['id']!r}: a reproduced claim needs a tolerance")
        gap = _distance(claim["paper_value"], claim["our_value"])
        if not gap <= tol:
            raise ValueError(
                f"claim {claim['id']!r}: marked reproduced but |paper - ours| = {gap:.3g} "
                f"exceeds the tolerance {tol}"
            )
    elif not str(claim["note"] or "").strip():
        raise ValueError(f"claim {claim['id']!r}: status {claim['status']!r} needs a note saying why")


def _write_atomically(path, text):
    # A temporary file renamed over the target: a reader never sees half a file.  mkstemp
    # creates it private (0600); give it the permissions a plain open() would have.
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def _compact_lists(text):
    # Lists of numbers on one line: one entry per line makes the file long and its diffs hard to read.
    return re.sub(r"\[\s+([-+0-9.eE,\s]*?|(?:true|false|null)[a-z,\s]*?)\s+\]",
                  lambda m: "[" + ", ".join(v.strip() for v in m.group(1).split(",")) + "]", text)


def _default_path():
    from .plotting import figures_dir  # the book's figures/ directory
    return figures_dir() / "claims.json"


def load_claims(path=None):
    """Return the list of ledger entries in ``path`` (default ``figures/claims.json``)."""
    path = Path(path) if path is not None else _default_path()
    if not path.exists():
        return []
    return json.loads(path.read_text())


def record_claims(claims, path=None):
    """Check ``claims`` and merge them by ``id`` into the ledger file.

    The file is rewritten atomically (a temporary file renamed over it), sorted
    by ``id``, so re-running a notebook that finds the same numbers leaves it
    byte for byte unchanged.

    Parameters
    ----------
    claims : list of dict
        Entries with exactly the fields :data:`FIELDS`.  NumPy scalars and
        arrays are accepted and stored as Python numbers and lists, floats
        rounded to 6 significant digits and those below ``1e-12`` in
        magnitude (round-off) stored as ``0.0``.
    path : path-like, optional
        Default ``figures/claims.json``.

    Returns
    -------
    list of dict
        The entries written, in the order given.

    Raises
    ------
    ValueError
        If an entry is malformed (see :func:`check_claim`) or two entries share an ``id``.
    """
    path = Path(path) if path is not None else _default_path()
    written = []
    for claim in claims:
        if not isinstance(claim, dict):
            raise ValueError(f"a claim must be a dict, got {type(claim).__name__}")
        entry = {f: _plain(v) for f, v in claim.items()}
        check_claim(entry)
        written.append({f: entry[f] for f in FIELDS})
    ids = [c["id"] for c in written]
    if len(set(ids)) != len(ids):
        raise ValueError(f"duplicate claim ids: {sorted({i for i in ids if ids.count(i) > 1})}")
    merged = {c["id"]: c for c in load_claims(path)}
    merged.update({c["id"]: c for c in written})
    text = _compact_lists(json.dumps([merged[k] for k in sorted(merged)], indent=1, ensure_ascii=False)) + "\n"
    _write_atomically(path, text)
    return written


def save_data(name, data, directory=None):
    """Write ``data`` (a dict of numbers, lists, arrays) to ``figures/NAME.json``, deterministically.

    For results one notebook computes and a later one reuses (so the same
    simulation is not run twice).  Values are stored like ledger values: 6
    significant digits, round-off as 0.0, keys sorted.

    Returns
    -------
    pathlib.Path
    """
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError(f"data name must be letters, digits, '-' or '_', got {name!r}")
    if not isinstance(data, dict):
        raise ValueError(f"data must be a dict, got {type(data).__name__}")
    if directory is None:
        from .plotting import figures_dir
        directory = figures_dir()
    path = Path(directory) / f"{name}.json"
    text = json.dumps({k: _plain(data[k]) for k in sorted(data)}, ensure_ascii=False) + "\n"
    _write_atomically(path, text)
    return path


def load_data(name, directory=None):
    """Read what :func:`save_data` wrote (lists stay lists; wrap them in ``np.asarray``).

    Raises
    ------
    FileNotFoundError
        With a hint to execute the notebook that writes it.
    """
    if directory is None:
        from .plotting import figures_dir
        directory = figures_dir()
    path = Path(directory) / f"{name}.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: execute the notebook that writes it first")
    return json.loads(path.read_text())


def format_value(value, digits=4):
    """Short text for a ledger value: numbers to ``digits`` significant digits, lists in brackets."""
    if value is None:
        return "—"
    if isinstance(value, bool) or isinstance(value, str):
        return str(value)
    if _is_number(value):
        return f"{value:.{digits}g}"
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v, digits) for v in value) + "]"
    return str(value)


def status_counts(claims):
    """``{status: count}`` for every status of :data:`STATUSES` (zeros included)."""
    return {s: sum(c["status"] == s for c in claims) for s in STATUSES}


def _section_key(section):
    # Roman numeral first ("II" < "IV-B" < "V"), then the rest of the label.
    numerals = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}
    head, _, tail = section.partition("-")
    return (numerals.get(head, 99), head, tail)


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(header, rows):
    """A Markdown table: ``header`` a sequence of column titles, ``rows`` sequences of cells.

    Cells are converted with ``str`` (pipes escaped); format numbers before
    passing them.

    Raises
    ------
    ValueError
        If a row does not have one cell per column.
    """
    header = list(header)
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        row = list(row)
        if len(row) != len(header):
            raise ValueError(f"row {row!r} has {len(row)} cells, the header {len(header)}")
        lines.append("| " + " | ".join(_cell(c) for c in row) + " |")
    return "\n".join(lines) + "\n"


def claims_table(claims):
    """The ledger as Markdown: per paper section a table and its notes, then counts per status.

    The table has the columns a reader scans (number, quantity, paper value,
    ours, status); the id, tolerance, model, alpha and note of each entry follow
    it as a numbered list, so the table stays narrow enough to read on a page.  Sections are in
    the paper's order, entries by ``id`` within one.

    Parameters
    ----------
    claims : list of dict

    Returns
    -------
    str
    """
    lines = []
    sections = sorted({c["paper_section"] for c in claims}, key=_section_key)
    number = 0
    for section in sections:
        rows = sorted((c for c in claims if c["paper_section"] == section), key=lambda c: c["id"])
        first = number + 1
        header = ("#", "quantity", "paper", "ours", "status")
        cells = [(first + k, c["quantity"], format_value(c["paper_value"]), format_value(c["our_value"]),
                  c["status"]) for k, c in enumerate(rows)]
        lines += [f"**Section {section}**", "", markdown_table(header, cells)]
        for c in rows:
            number += 1
            details = [f"tolerance {format_value(c['tolerance'], 2)}", f"model {format_value(c['model'])}",
                       f"alpha {format_value(c['alpha'])}"]
            note = f": {c['note']}" if c["note"] else ""
            lines.append(f"{number}. `{c['id']}` ({'; '.join(details)}){note}")
        lines.append("")
    counts = status_counts(claims)
    lines.append(f"**{len(claims)} entries:** " + ", ".join(f"{n} {s}" for s, n in counts.items()) + ".")
    return "\n".join(lines) + "\n"
