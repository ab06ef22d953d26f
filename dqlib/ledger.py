"""The reproduction ledger: every quantitative claim of the paper beside ours.

Notebooks call :func:`record_claims` with the claims they check; the entries
are merged by ``id`` into ``figures/claims.json`` (sorted by ``id``, so the
file does not depend on the order the notebooks run in), and the
"Reproduction report" page renders that file.
"""

import json
import math
from pathlib import Path

__all__ = ["FIELDS", "STATUSES", "check_claim", "load_claims", "record_claims"]

FIELDS = ("id", "paper_section", "quantity", "paper_value", "our_value", "tolerance",
          "status", "model", "alpha", "note")
STATUSES = ("reproduced", "differs", "not stated in the paper")
_SIGNIFICANT = 6


def _round(value):
    # Stored values keep 6 significant digits, the precision the book compares at.
    if isinstance(value, float) and math.isfinite(value) and value != 0.0:
        return float(f"{value:.{_SIGNIFICANT}g}")
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    return value


def _distance(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return abs(a - b)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return max((_distance(x, y) for x, y in zip(a, b)), default=0.0)
    return math.inf


def check_claim(claim):
    """Raise ``ValueError`` unless ``claim`` is a well-formed, honest ledger entry.

    A ``reproduced`` entry must have numeric values within ``tolerance`` of each
    other (lists compared entry by entry); every other status must carry a
    non-empty ``note`` that says why.
    """
    missing = [f for f in FIELDS if f not in claim]
    extra = [f for f in claim if f not in FIELDS]
    if missing or extra:
        raise ValueError(f"claim {claim.get('id')!r}: missing fields {missing}, unknown fields {extra}")
    if claim["status"] not in STATUSES:
        raise ValueError(f"claim {claim['id']!r}: status must be one of {STATUSES}, got {claim['status']!r}")
    if claim["status"] == "reproduced":
        if claim["tolerance"] is None:
            raise ValueError(f"claim {claim['id']!r}: a reproduced claim needs a tolerance")
        gap = _distance(claim["paper_value"], claim["our_value"])
        if not gap <= claim["tolerance"]:
            raise ValueError(
                f"claim {claim['id']!r}: marked reproduced but |paper - ours| = {gap:.3g} "
                f"exceeds the tolerance {claim['tolerance']}"
            )
    elif not str(claim["note"] or "").strip():
        raise ValueError(f"claim {claim['id']!r}: status {claim['status']!r} needs a note saying why")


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

    Parameters
    ----------
    claims : list of dict
        Entries with exactly the fields :data:`FIELDS`.
    path : path-like, optional
        Default ``figures/claims.json``.

    Returns
    -------
    list of dict
        The entries written (rounded to 6 significant digits), in the order given.
    """
    path = Path(path) if path is not None else _default_path()
    written = []
    for claim in claims:
        entry = {f: _round(claim.get(f)) for f in FIELDS} if set(claim) <= set(FIELDS) else claim
        check_claim(entry)
        written.append(entry)
    merged = {c["id"]: c for c in load_claims(path)}
    merged.update({c["id"]: c for c in written})
    path.write_text(json.dumps([merged[k] for k in sorted(merged)], indent=1) + "\n")
    return written
