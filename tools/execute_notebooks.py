"""Re-execute notebooks in place, top to bottom, one fresh kernel each, as nbval will re-run them.

    python tools/execute_notebooks.py [book/NAME.ipynb ...]     (default: every notebook in book/)

The kernel starts in book/ (where the notebooks live), cells are not timed (no timestamps land in the stored
files), and a cell that raises stops the run with the notebook left unchanged.
"""

import argparse
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parent.parent


def execute(path, timeout):
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3", record_timing=False,
                            resources={"metadata": {"path": str(path.parent)}})
    start = time.perf_counter()
    client.execute()
    nbformat.write(nb, path)
    return time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("notebooks", nargs="*", type=Path)
    parser.add_argument("--timeout", type=int, default=600, help="seconds allowed per cell")
    args = parser.parse_args(argv)
    paths = args.notebooks or sorted((ROOT / "book").glob("*.ipynb"))
    for path in paths:
        if not path.is_file():
            sys.exit(f"no such notebook: {path}")
        print(f">>> {path}: executed in {execute(path.resolve(), args.timeout):.1f} s", flush=True)


if __name__ == "__main__":
    main()
