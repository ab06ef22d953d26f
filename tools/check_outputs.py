"""Refuse notebook outputs a reader must not see, or that flip with the CPU's round-off.

    python tools/check_outputs.py [--fresh] [NOTEBOOK_OR_DIR ...]     (default: book/)

Checks every code-cell output of the given notebooks (stored ones in book/, or with ``--fresh`` the executed
copies the book build leaves in _build/jupyter_execute/) and fails, naming notebook and cell, on

* a stream written to stderr (a warning, a traceback or a solver's chatter that reached the page);
* a printed NaN (``nan``, ``NaN``, ``-nan``): a number the computation lost;
* a printed negative zero (``-0.``, ``-0.0``, ``-0.000``): its sign is round-off, and NumPy widens every column
  of an array when one entry has it (print with dqlib.output.fmt, or clean the array, instead). Stored outputs
  only: in a fresh run on another CPU a ``-0.`` is exactly the round-off nbval's comparison tolerates;
* a printed round-off residual (a number below 1e-13 that is not a power of ten, e.g. ``3.7e-16``): its digits
  differ between CPUs, so print the bound the cell asserts instead (``< 1e-14``). Pages that only read a file
  written elsewhere (:data:`READS_STORED_RESULTS`) are exempt: re-running them prints the same digits.

Exit status 1 when anything is found. Used by ``make test`` on the stored notebooks (tests/test_book_sanitize.py)
and after the strict build on what the build produced.
"""

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The before-stop hook's pattern for a printed negative zero.
NEGATIVE_ZERO = re.compile(r"(?<![\w.])-0\.(?:0*)(?![0-9]*[1-9])")
NAN = re.compile(r"(?<![\w.])[-+]?nan(?!\w)", re.IGNORECASE)
#: A round-off-sized number: exponent -14 or below, mantissa not 1 (``1e-14`` is a bound someone chose).
ROUND_OFF = re.compile(r"(?<![\w.])[-+]?(?!1(?:\.0*)?e)\d(?:\.\d+)?e-(?:1[4-9]|[2-9]\d|\d{3})(?!\d)")
#: Notebooks that print numbers read from a stored file (the benchmark's), not computed when they run.
READS_STORED_RESULTS = ("11_performance.ipynb",)


def output_texts(output):
    """``(kind, text)`` for every text an output shows: its stream, or each text/* MIME type."""
    if output.get("output_type") == "stream":
        yield f"stream {output.get('name')}", "".join(output.get("text", ""))
    for mime, value in output.get("data", {}).items():
        if mime.startswith("text/") or mime in ("application/json", "image/svg+xml"):
            yield mime, "".join(value) if isinstance(value, list) else str(value)


def output_problems(outputs, fresh=False, round_off=True):
    """Findings for one cell's outputs (dicts as in a notebook file).

    ``fresh``: not the negative-zero rule; ``round_off``: apply the round-off-residual rule.
    """
    found = []
    rules = [(NAN, "a NaN")]
    if round_off:
        rules.append((ROUND_OFF, "a round-off residual"))
    if not fresh:
        rules.append((NEGATIVE_ZERO, "a negative zero"))
    for output in outputs:
        if output.get("output_type") == "stream" and output.get("name") == "stderr":
            found.append(f"writes to stderr: {''.join(output.get('text', ''))[:200]!r}")
            continue
        if output.get("output_type") == "error":
            found.append(f"stored error {output.get('ename')}")
        for kind, text in output_texts(output):
            for pattern, what in rules:
                match = pattern.search(text)
                if match:
                    found.append(f"{kind} prints {what}: {text[max(match.start() - 40, 0):match.end() + 40]!r}")
    return found


def problems(path, fresh=False):
    """Findings for one notebook file, each prefixed with its code cell's number."""
    notebook = json.loads(Path(path).read_text(encoding="utf8"))
    cells = [c for c in notebook.get("cells", []) if c.get("cell_type") == "code"]
    return [f"cell {number}: {finding}" for number, cell in enumerate(cells)
            for finding in output_problems(cell.get("outputs", []), fresh, checks_round_off(path))]


def checks_round_off(path):
    """Whether the round-off-residual rule applies to the notebook at ``path`` (see :data:`READS_STORED_RESULTS`)."""
    return Path(str(path)).name not in READS_STORED_RESULTS


def notebooks(args):
    paths = []
    for arg in args or [ROOT / "book"]:
        arg = Path(arg)
        paths += sorted(arg.rglob("*.ipynb")) if arg.is_dir() or not arg.exists() else [arg]
    return [p for p in paths if ".ipynb_checkpoints" not in p.parts]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", nargs="*", type=Path)
    parser.add_argument("--fresh", action="store_true", help="outputs of a fresh run: stderr and NaN only")
    args = parser.parse_args(argv)
    paths = notebooks(args.paths)
    if not paths:       # e.g. a build of Markdown pages only: it executed nothing
        print(f"no notebooks under {', '.join(map(str, args.paths or ['book']))}: nothing to check")
        return 0
    bad = {str(p): problems(p, args.fresh) for p in paths}
    bad = {p: f for p, f in bad.items() if f}
    for path, found in bad.items():
        print(f"{path}:", *("  " + f for f in found), sep="\n")
    print(f"checked {len(paths)} notebooks: " + (f"{sum(map(len, bad.values()))} problems" if bad else "clean"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
