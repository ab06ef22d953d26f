"""Time the project's own heavy steps; run by ``bench.py --notebooks`` in the project's environment.

* every notebook of ``book/``, executed top to bottom with nbclient in a fresh kernel
  (working directory ``book/``, as nbval and the book build run them);
* the strict book build, as ``make test-book`` does it (``tools/book_config.py --execute
  force`` then ``jupyter-book build -W -n --keep-going``), into a temporary directory so
  that the working tree's ``_build`` is left alone;
* the Section V robot-model run (10 s of simulated time) from ``dqlib.experiment``, with the
  Corollary 1 gain at ``alpha = 2`` (median of 3 runs), or "not available".

Prints one JSON object on its last line of output.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
CELL_TIMEOUT = 1200

for _var, _value in (("OMP_NUM_THREADS", "1"), ("OPENBLAS_NUM_THREADS", "1"), ("MKL_NUM_THREADS", "1"),
                     ("NUMBA_NUM_THREADS", "1"), ("MPLBACKEND", "Agg"), ("PYDEVD_DISABLE_FILE_VALIDATION", "1")):
    os.environ.setdefault(_var, _value)


def time_notebooks():
    import nbformat
    from nbclient import NotebookClient

    times = {}
    for path in sorted(BOOK.glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                                resources={"metadata": {"path": str(BOOK)}})
        start = time.perf_counter()
        try:
            client.execute()
            times[path.name] = round(time.perf_counter() - start, 2)
        except Exception as exc:  # a failing notebook is recorded, not fatal to the benchmark
            times[path.name] = f"failed after {time.perf_counter() - start:.1f} s: {type(exc).__name__}"
        print(f"{path.name}: {times[path.name]}", file=sys.stderr)
    return times


def time_book_build():
    with tempfile.TemporaryDirectory(prefix="dqlib-book-") as tmp:
        config = Path(tmp) / "config" / "_config.yml"
        subprocess.run([sys.executable, str(ROOT / "tools" / "book_config.py"), str(config), "--execute", "force"],
                       cwd=ROOT, check=True, capture_output=True)
        jupyter_book = Path(sys.executable).parent / "jupyter-book"
        start = time.perf_counter()
        done = subprocess.run([str(jupyter_book), "build", ".", "--config", str(config), "--path-output", tmp,
                               "-W", "-n", "--keep-going"], cwd=ROOT, capture_output=True, text=True)
        elapsed = round(time.perf_counter() - start, 1)
    if done.returncode == 0:
        return elapsed
    problems = [line for line in (done.stdout + done.stderr).splitlines() if "WARNING" in line or "ERROR" in line]
    first = f": {problems[0].strip()[:200]}" if problems else ""
    return f"failed (exit {done.returncode}) after {elapsed} s{first}"


def time_robot_run():
    try:
        from dqlib.designs import closed_form_gain
        from dqlib.experiment import run_robot_model, section_v
    except ImportError as exc:
        return f"not available ({exc})"
    setup = section_v()
    design = closed_form_gain(setup.Bw, setup.gamma, 2.0)
    run_robot_model(design, setup=setup)                # warm up (numba kernels)
    runs = []
    for _ in range(3):
        start = time.perf_counter()
        run_robot_model(design, setup=setup)
        runs.append(time.perf_counter() - start)
    return round(statistics.median(runs), 3)


def main():
    out = {
        "Section V robot-model run, 10 s simulated (s)": time_robot_run(),
        "notebook execution, fresh kernel each (s)": time_notebooks(),
    }
    numeric = [t for t in out["notebook execution, fresh kernel each (s)"].values() if isinstance(t, float)]
    out["all notebooks together (s)"] = round(sum(numeric), 1)
    out["strict book build, forced execution (s)"] = time_book_build()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
