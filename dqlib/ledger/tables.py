"""The ledger as Markdown, for the report page: tables per paper section, notes, and honest counts."""

from .claims import STATUSES, _is_number, as_claim

__all__ = ["format_value", "status_counts", "markdown_table", "claims_table"]

def format_value(value, digits=4):
    """Short text for a ledger value: numbers to ``digits`` significant digits, lists in brackets.

    Parameters
    ----------
    value : number, list, str, bool or None
        A stored value (``None`` prints as a dash).
    digits : int, optional
        Significant digits of numbers.

    Returns
    -------
    str
    """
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
    """``{status: count}`` for every status of :data:`~dqlib.ledger.claims.STATUSES`, in that order (zeros
    included): independent reproductions first, each other status counted on its own.

    Parameters
    ----------
    claims : iterable of Claim or dict

    Returns
    -------
    dict of str to int
    """
    statuses = [as_claim(c).status for c in claims]
    return {s: statuses.count(s) for s in STATUSES}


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

    Parameters
    ----------
    header : sequence of str
        The column titles.
    rows : iterable of sequences
        One cell per column each.

    Returns
    -------
    str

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

    The closing line leads with the independent reproductions and counts every other status separately,
    so fitted, input and identity entries cannot pass for reproductions.

    Parameters
    ----------
    claims : list of Claim or dict

    Returns
    -------
    str
    """
    claims = [as_claim(c).as_dict() for c in claims]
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
            if c["choice"] is not None:
                details.append(f"choice: {c['choice']}")
            note = f": {c['note']}" if c["note"] else ""
            lines.append(f"{number}. `{c['id']}` ({'; '.join(details)}){note}")
        lines.append("")
    counts = status_counts(claims)
    lead = counts.pop("reproduced")
    lines.append(f"**{len(claims)} entries: {lead} reproduced independently**; "
                 + ", ".join(f"{n} {s}" for s, n in counts.items()) + ".")
    return "\n".join(lines) + "\n"
