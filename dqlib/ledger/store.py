"""The ledger file ``<output_dir>/claims.json``: refused at write time unless it can be trusted.

:func:`record_claims` merges entries by ``id`` into the file and :func:`load_claims` reads it back; both
validate the whole ledger with :func:`validate`:

* the JSON Schema ``claims.schema.json`` (fields, types, status and model vocabulary, notes and choices);
* the rules a schema cannot state: unique ids, every number finite (lists too; JSON Schema's ``number``
  accepts NaN and infinity), and each entry's own check (:func:`~dqlib.ledger.claims.check_claim`: values
  within tolerance for an agreeing status);
* strict JSON: written with ``allow_nan=False``, read refusing ``NaN``/``Infinity`` literals.

Writes go through :func:`dqlib.output.write_atomic` (a killed writer leaves the old file and no temporary
file) under an exclusive ``fcntl.flock`` on ``.claims.json.lock`` beside the file, held from reading the old
entries to renaming the new file over them, so concurrent writers (several notebooks, several processes)
cannot lose each other's entries.  Floats are stored to 6 significant digits and values below ``1e-12`` in
magnitude (round-off of zero) as ``0.0``, so a re-run on another CPU writes the same file.
"""

import fcntl
import json
import math
from contextlib import contextmanager
from numbers import Integral, Real
from pathlib import Path

import jsonschema

from ..output import output_dir, write_atomic
from .claims import FIELDS, SCHEMA, as_claim, check_claim

__all__ = ["LEDGER_NAME", "ledger_path", "validate", "load_claims", "record_claims"]

LEDGER_NAME = "claims.json"
_SIGNIFICANT = 6
_NOISE_FLOOR = 1e-12
_VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def ledger_path(directory=None):
    """The ledger file, ``<directory>/claims.json``.

    Parameters
    ----------
    directory : path-like, optional
        Default :func:`dqlib.output.output_dir`.

    Returns
    -------
    pathlib.Path
    """
    return Path(directory if directory is not None else output_dir()) / LEDGER_NAME


def _plain(value, where):
    """NumPy scalars and arrays -> Python values; floats to 6 significant digits, round-off of zero to 0.0."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()          # numpy scalar or array
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{where} is {value}: the ledger stores finite numbers only")
        if abs(value) < _NOISE_FLOOR:
            return 0.0
        return float(f"{value:.{_SIGNIFICANT}g}")
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{where}[{k}]") for k, v in enumerate(value)]
    raise ValueError(f"{where}: ledger values must be numbers, strings, lists or None, got {type(value).__name__}")


def _non_finite(value, where):
    if isinstance(value, float) and not math.isfinite(value):
        yield f"{where} is {value}"
    elif isinstance(value, list):
        for k, v in enumerate(value):
            yield from _non_finite(v, f"{where}[{k}]")


def validate(entries):
    """Raise ``ValueError`` unless ``entries`` (a list of dicts, as stored) is a trustworthy ledger.

    Checks the JSON Schema, unique ids, finite numbers everywhere and :func:`check_claim` on each entry; the
    message names the entry and the rule.

    Parameters
    ----------
    entries : list of dict
        The ledger as stored (every field of :data:`~dqlib.ledger.claims.FIELDS` present in each).

    Raises
    ------
    ValueError
        On the first rule broken.
    """
    errors = list(_VALIDATOR.iter_errors(entries))
    if errors:
        first = jsonschema.exceptions.best_match(errors)
        where = "/".join(str(p) for p in first.absolute_path) or "(top level)"
        raise ValueError(f"ledger schema violation at {where}: {first.message} ({len(errors)} in all)")
    ids = [e["id"] for e in entries]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ValueError(f"duplicate claim ids: {duplicates}")
    for entry in entries:
        bad = [msg for field in FIELDS for msg in _non_finite(entry[field], f"claim {entry['id']!r}: {field}")]
        if bad:
            raise ValueError("; ".join(bad) + ": the ledger stores finite numbers only")
        check_claim(entry)


def _refuse_constant(name):
    raise ValueError(f"the ledger file contains {name}, which strict JSON does not allow")


def _read(path):
    entries = json.loads(path.read_text(encoding="utf8"), parse_constant=_refuse_constant)
    validate(entries)
    return entries


def load_claims(path=None):
    """The validated entries of the ledger at ``path``; ``[]`` if it is absent.

    Parameters
    ----------
    path : path-like, optional
        Default :func:`ledger_path` (``<output_dir>/claims.json``).

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        If the file is not strict JSON or breaks a rule of :func:`validate`.
    """
    path = Path(path) if path is not None else ledger_path()
    return _read(path) if path.exists() else []


@contextmanager
def _locked(path):
    lock = path.with_name(f".{path.name}.lock")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _dumps(entries):
    # One field per line, each value (lists included) on one line: short, readable diffs.
    def entry(e):
        return " {\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(e[k], ensure_ascii=False, allow_nan=False)}"
                                   for k in FIELDS) + "\n }"
    return "[\n" + ",\n".join(entry(e) for e in entries) + "\n]\n"


def record_claims(claims, path=None):
    """Check ``claims`` and merge them by ``id`` into the ledger file.

    The whole merged ledger is validated (:func:`validate`) before anything is written; the file is rewritten
    atomically, under a lock, sorted by ``id``, so re-running a notebook that finds the same numbers leaves it
    byte for byte unchanged and notebooks running at the same time keep each other's entries.

    Parameters
    ----------
    claims : iterable of Claim or dict
        Entries (a dict is read as ``Claim(**d)``: unknown fields are refused, optional ones default).  NumPy
        scalars and arrays are stored as Python numbers and lists, floats to 6 significant digits and those
        below ``1e-12`` in magnitude (round-off) as ``0.0``.
    path : path-like, optional
        Default :func:`ledger_path` (``<output_dir>/claims.json``).

    Returns
    -------
    list of dict
        The entries written, in the order given.

    Raises
    ------
    ValueError
        If an entry is malformed or not finite, two entries share an ``id``, or the existing file cannot be
        trusted (then nothing is written).
    """
    written = []
    for claim in claims:
        entry = as_claim(claim).as_dict()
        written.append({f: _plain(v, f"claim {entry['id']!r}: {f}") for f, v in entry.items()})
    validate(written)     # each claim, duplicates within one call, the schema: before taking the lock
    path = Path(path) if path is not None else ledger_path()
    with _locked(path):
        for stale in path.parent.glob(f".{path.name}.*.tmp"):
            stale.unlink(missing_ok=True)       # left by a writer killed with SIGKILL (others hold no temp now)
        merged = {c["id"]: c for c in (_read(path) if path.exists() else [])}   # validated as read
        merged.update({c["id"]: c for c in written})                            # validated above
        write_atomic(path, _dumps([merged[k] for k in sorted(merged)]))
    return written
