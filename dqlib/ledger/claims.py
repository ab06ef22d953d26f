"""A ledger entry: one quantitative claim of the paper beside ours, and the rules it must satisfy.

Fields (:data:`FIELDS`, in the order they are stored):

``id``
    Stable identifier, e.g. ``"V.x_init"``; entries are merged by it and must be unique.
``paper_section``
    Where the paper makes the claim (``"V"``, ``"IV-B"``, ...).
``quantity``
    What is compared, in words.
``paper_value``, ``our_value``
    Numbers, lists of numbers, strings, booleans or ``None`` (nothing stated).  A paper value such as
    ``"< 0.002"`` is a bound the paper claims our value satisfies (:func:`parse_bound`).
``tolerance``
    Largest accepted ``|paper - ours|`` (entry by entry for lists), or ``None``.
``status``
    How the number was obtained, one of :data:`STATUSES`:

    * ``"reproduced"`` -- computed independently and within ``tolerance`` of the paper;
    * ``"calibrated"`` -- fitted to, or matched with, the paper's value by construction (agrees, proves little);
    * ``"input"`` -- the paper's value used as an input;
    * ``"identity"`` -- a formula identity checked to round-off (no number printed in the paper);
    * ``"depends on a modelling choice"`` -- holds under a choice the paper leaves open, named in ``choice``;
    * ``"differs"`` -- ours differs from the paper's;
    * ``"not stated in the paper"`` -- the paper gives no value; ours fills the gap;
    * ``"beyond the paper"`` -- a result of ours the paper does not address.
``model``
    One of :data:`MODELS`: the error model (eq. (8)), the robot in the loop (continuous or sampled), the
    linearised arm, pure kinematics, or ``None`` when no model is involved.
``alpha``
    The Corollary 1 / Theorem 2 parameter the value was computed with, or ``None``.
``note``
    Why the entry has its status and where the evidence is; required unless ``reproduced``.
``choice``
    Which modelling choice the value depends on (e.g. ``"injection J+B"``), or ``None``; required for
    ``"depends on a modelling choice"``.
"""

import json
import math
import re
from dataclasses import asdict, dataclass, fields
from importlib import resources
from numbers import Real

__all__ = ["SCHEMA", "FIELDS", "STATUSES", "AGREEING", "MODELS", "Claim", "as_claim", "check_claim",
           "parse_bound"]

#: The JSON Schema of the ledger file (package data ``claims.schema.json``): the one list of fields, statuses
#: and models; the tuples below are read from it.
SCHEMA = json.loads(resources.files(__package__).joinpath("claims.schema.json").read_text(encoding="utf8"))
_CLAIM = SCHEMA["$defs"]["claim"]
FIELDS = tuple(_CLAIM["required"])
STATUSES = tuple(_CLAIM["properties"]["status"]["enum"])
MODELS = tuple(_CLAIM["properties"]["model"]["enum"])
#: Statuses that assert our value agrees with the paper's: they need a tolerance and must be within it.
AGREEING = tuple(_CLAIM["allOf"][0]["if"]["properties"]["status"]["enum"])


@dataclass(frozen=True)
class Claim:
    """One ledger entry; checked by :func:`check_claim` (the module docstring gives the rules of each field).

    Attributes
    ----------
    id : str
        Stable identifier (``"V.x_init"``); entries are merged by it and must be unique.
    paper_section : str
        Where the paper makes the claim (``"V"``, ``"IV-B"``, ...).
    quantity : str
        What is compared, in words.
    status : str
        One of :data:`STATUSES`: how ``our_value`` was obtained.
    paper_value : number, list, str, bool or None
        The paper's value (``None``: nothing stated); a string such as ``"< 0.002"`` is a bound.
    our_value : number, list, str, bool or None
        Ours.
    tolerance : float or None
        Largest accepted ``|paper - ours|`` (entry by entry for lists).
    model : str or None
        One of :data:`MODELS`, or ``None`` when no model is involved.
    alpha : float or None
        The Corollary 1 / Theorem 2 parameter the value was computed with.
    note : str
        Why the entry has its status and where the evidence is (required unless ``"reproduced"``).
    choice : str or None
        The modelling choice the value depends on (required for ``"depends on a modelling choice"``).
    """

    id: str
    paper_section: str
    quantity: str
    status: str
    paper_value: object = None
    our_value: object = None
    tolerance: float | None = None
    model: str | None = None
    alpha: float | None = None
    note: str = ""
    choice: str | None = None

    def as_dict(self):
        """The entry as stored: a dict with the fields in :data:`FIELDS` order."""
        values = asdict(self)
        return {f: values[f] for f in FIELDS}


assert {f.name for f in fields(Claim)} == set(FIELDS)
#: The fields without a default.
REQUIRED = ("id", "paper_section", "quantity", "status")


def as_claim(entry):
    """``entry`` (a :class:`Claim` or a mapping of its fields) as a :class:`Claim`.

    Parameters
    ----------
    entry : Claim or dict
        A dict needs the fields without a default (``id``, ``paper_section``, ``quantity``, ``status``) and
        no others than :data:`FIELDS`.

    Returns
    -------
    Claim

    Raises
    ------
    ValueError
        On unknown fields, missing required ones, or anything else that is not a claim.
    """
    if isinstance(entry, Claim):
        return entry
    if not isinstance(entry, dict):
        raise ValueError(f"a claim must be a Claim or a dict, got {type(entry).__name__}")
    unknown = sorted(set(entry) - set(FIELDS))
    missing = [f for f in REQUIRED if f not in entry]
    if unknown or missing:
        raise ValueError(f"claim {entry.get('id')!r}: missing fields {missing}, unknown fields {unknown}")
    return Claim(**entry)


def _is_number(x):
    return isinstance(x, Real) and not isinstance(x, bool)


_BOUND = re.compile(r"^\s*(<=|>=|<|>|≤|≥)\s*([-+0-9.eE]+)\s*$")


def parse_bound(value):
    """``("<", 0.002)`` for a paper value written as a bound such as ``"< 0.002"``, else ``None``.

    The operators ``<``, ``<=``, ``>``, ``>=`` (and ``≤``, ``≥``) are understood.

    Parameters
    ----------
    value : object
        A paper value; anything but a string of that form gives ``None``.

    Returns
    -------
    tuple of (str, float) or None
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
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b):
        return max((_distance(x, y) for x, y in zip(a, b)), default=0.0)
    return math.inf


def _nonempty(text):
    return isinstance(text, str) and bool(text.strip())


def check_claim(claim):
    """Raise ``ValueError`` unless ``claim`` (a :class:`Claim` or a dict) is a well-formed, honest entry.

    An agreeing entry (:data:`AGREEING`: reproduced, calibrated, input) needs a finite ``tolerance`` and
    numeric values (or equal-length lists of them) within it, entry by entry, or equal values of any other
    kind; a paper value written as a bound (``"< 0.002"``, see :func:`parse_bound`) is met when our value
    satisfies it with the slack ``tolerance``.  Every status but ``reproduced`` needs a non-empty ``note``
    saying why; ``"depends on a modelling choice"`` also needs ``choice``.

    Parameters
    ----------
    claim : Claim or dict
        The entry (a dict is read by :func:`as_claim`).

    Raises
    ------
    ValueError
        Naming the entry and the rule it breaks.
    """
    c = as_claim(claim)
    for field in ("id", "paper_section", "quantity"):
        if not _nonempty(getattr(c, field)):
            raise ValueError(f"claim {c.id!r}: {field} must be a non-empty string")
    if c.status not in STATUSES:
        raise ValueError(f"claim {c.id!r}: status must be one of {STATUSES}, got {c.status!r}")
    if c.model not in MODELS:
        raise ValueError(f"claim {c.id!r}: model must be one of {MODELS}, got {c.model!r}")
    if c.alpha is not None and not (_is_number(c.alpha) and math.isfinite(c.alpha)):
        raise ValueError(f"claim {c.id!r}: alpha must be a finite number or None, got {c.alpha!r}")
    tol = c.tolerance
    if tol is not None and not (_is_number(tol) and 0 <= tol < math.inf):
        raise ValueError(f"claim {c.id!r}: tolerance must be a finite number >= 0 or None, got {tol!r}")
    if not isinstance(c.note, str):
        raise ValueError(f"claim {c.id!r}: note must be a string, got {type(c.note).__name__}")
    if c.choice is not None and not _nonempty(c.choice):
        raise ValueError(f"claim {c.id!r}: choice must be a non-empty string or None, got {c.choice!r}")
    if c.status in AGREEING:
        if tol is None:
            raise ValueError(f"claim {c.id!r}: a {c.status} claim needs a tolerance")
        gap = _distance(c.paper_value, c.our_value)
        if not gap <= tol:
            raise ValueError(f"claim {c.id!r}: marked {c.status} but |paper - ours| = {gap:.3g} "
                             f"exceeds the tolerance {tol}")
    if c.status != "reproduced" and not _nonempty(c.note):
        raise ValueError(f"claim {c.id!r}: status {c.status!r} needs a note saying why")
    if c.status == "depends on a modelling choice" and c.choice is None:
        raise ValueError(f"claim {c.id!r}: status {c.status!r} needs `choice` naming the modelling choice")
