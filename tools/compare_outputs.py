"""Compare the outputs of a fresh build with the committed ones by what they show, or refresh the committed ones.

    python tools/compare_outputs.py FRESH COMMITTED             (make test-outputs: _build/outputs vs figures)
    python tools/compare_outputs.py --refresh FRESH COMMITTED   (make figures: copy them over)

Figures are compared as images, never as bytes: ``matplotlib.testing.compare.compare_images`` with an RMS
tolerance of :data:`RMS_TOLERANCE` (on the 0-255 scale; pytest-mpl's default). Two runs on one machine give
RMS 0; a different CPU moves a line by a fraction of a pixel at most (round-off of ~1e-12 in the data); a real
change -- a curve moved, a label changed -- gives RMS well above 2. The ledger is compared entry by entry: the
same ids and fields, strings and booleans equal, numbers equal to one unit in their 6th significant digit (they
are stored to 6, so a value on a rounding boundary may flip by one unit: relative 1e-5) or 1e-11 absolute (values
below 1e-12 are stored as 0). PDFs are not compared (they are drawn from the same figure as the PNGs), but a PDF
must exist for every PNG.

Exit status 1 on any difference, with one line per difference.
"""

import argparse
import math
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RMS_TOLERANCE = 2.0
RELATIVE = 1e-5
ABSOLUTE = 1e-11
KINDS = ("*.png", "*.pdf", "*.csv", "claims.json")


def _files(directory):
    return {p.name: p for kind in KINDS for p in Path(directory).glob(kind)
            if not p.name.endswith("-failed-diff.png")}      # compare_images' own diff pictures


def same_value(a, b):
    """Ledger values equal as stored: numbers to their 6th significant digit, lists entry by entry."""
    numbers = (int, float)
    if isinstance(a, bool) or isinstance(b, bool) or not (isinstance(a, numbers) and isinstance(b, numbers)):
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b))
        return a == b and type(a) is type(b)
    return math.isclose(a, b, rel_tol=RELATIVE, abs_tol=ABSOLUTE)


def compare_ledgers(fresh, committed):
    """Differences between two ledger files (lists of dicts), as text lines."""
    sys.path.insert(0, str(ROOT))
    from dqlib.ledger import load_claims

    ledgers = []
    for which, path in (("fresh", fresh), ("committed", committed)):
        try:
            ledgers.append({c["id"]: c for c in load_claims(path)})
        except ValueError as exc:
            return [f"claims.json ({which}, {path}) is not a valid ledger: {exc}"]
    new, old = ledgers
    found = [f"claims.json: {i} is new (run `make figures`)" for i in sorted(set(new) - set(old))]
    found += [f"claims.json: {i} is no longer written" for i in sorted(set(old) - set(new))]
    for i in sorted(set(new) & set(old)):
        for field, value in new[i].items():
            if not same_value(value, old[i].get(field)):
                found.append(f"claims.json: {i}.{field}: committed {old[i].get(field)!r}, fresh {value!r}")
    return found


def compare_figures(fresh, committed, tolerance=RMS_TOLERANCE):
    """Differences between two PNG files, as text lines (empty when within the RMS tolerance)."""
    from matplotlib.testing.compare import compare_images

    try:
        result = compare_images(str(committed), str(fresh), tolerance, in_decorator=True)
    except Exception as exc:        # e.g. the sizes differ
        return [f"{fresh.name}: {exc}"]
    if result is None:
        return []
    return [f"{fresh.name}: RMS {result['rms']:.2f} > {tolerance} (diff image {result['diff']})"]


def compare(fresh_dir, committed_dir, tolerance=RMS_TOLERANCE):
    fresh, committed = _files(fresh_dir), _files(committed_dir)
    found = [f"{n}: committed but not produced by the build" for n in sorted(set(committed) - set(fresh))]
    found += [f"{n}: produced but not committed (run `make figures`)" for n in sorted(set(fresh) - set(committed))]
    found += [f"{n}: no PDF beside it" for n in sorted(fresh) if n.endswith(".png")
              and n[:-4] + ".pdf" not in fresh]
    for name in sorted(set(fresh) & set(committed)):
        if name.endswith(".png"):
            found += compare_figures(fresh[name], committed[name], tolerance)
        elif name == "claims.json":
            found += compare_ledgers(fresh[name], committed[name])
        elif name.endswith(".csv") and not same_csv(fresh[name], committed[name]):
            found.append(f"{name}: data differ beyond one unit in the 6th significant digit")
    return found, fresh


def same_csv(a, b):
    rows = [[line.split(",") for line in p.read_text().splitlines()] for p in (a, b)]
    if len(rows[0]) != len(rows[1]):
        return False

    def cell(x):
        try:
            return float(x)
        except ValueError:
            return x
    return all(len(r) == len(s) and same_value([cell(x) for x in r], [cell(y) for y in s])
               for r, s in zip(*rows))


def refresh(fresh_dir, committed_dir):
    """Make ``committed_dir`` hold exactly the fresh outputs (of the kinds in :data:`KINDS`)."""
    fresh, committed = _files(fresh_dir), _files(committed_dir)
    if "claims.json" not in fresh:
        raise SystemExit(f"{fresh_dir} has no claims.json: did the build run?")
    Path(committed_dir).mkdir(parents=True, exist_ok=True)
    for name in sorted(set(committed) - set(fresh)):
        committed[name].unlink()
        print(f"removed {committed_dir}/{name}")
    for name, path in sorted(fresh.items()):
        shutil.copyfile(path, Path(committed_dir) / name)
    print(f"copied {len(fresh)} files from {fresh_dir} to {committed_dir}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fresh", type=Path)
    parser.add_argument("committed", type=Path)
    parser.add_argument("--refresh", action="store_true", help="copy the fresh outputs over the committed ones")
    parser.add_argument("--tolerance", type=float, default=RMS_TOLERANCE, help="RMS tolerance for figures")
    args = parser.parse_args(argv)
    if args.refresh:
        refresh(args.fresh, args.committed)
        return 0
    if not args.fresh.is_dir():
        print(f"{args.fresh} does not exist: build the book first", file=sys.stderr)
        return 1
    found, fresh = compare(args.fresh, args.committed, args.tolerance)
    print("\n".join(found))
    print(f"compared {len(fresh)} fresh outputs with {args.committed}/ (figures: RMS <= {args.tolerance}; "
          f"ledger: 6 significant digits): " + (f"{len(found)} differences" if found else "the same"))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
