"""The package's top level: what ``import dqlib`` exports, and that it stays light.

``import dqlib`` loads NumPy, SciPy and the compiled kernels only; the submodules with heavy dependencies
(jsonschema, SymPy, Matplotlib) load on first attribute access (``dqlib.__getattr__``).
"""

import subprocess
import sys
from pathlib import Path

import pytest

import dqlib

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("matplotlib", "sympy", "jsonschema", "cvxpy", "IPython")


def _loaded_after(code):
    probe = f"import sys; {code}; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_import_dqlib_loads_no_heavy_dependency():
    assert _loaded_after("import dqlib") == set()


@pytest.mark.parametrize("name, heavy", [("ledger", "jsonschema"), ("symbolic", "sympy")])
def test_lazy_submodules_load_on_first_access(name, heavy):
    assert heavy in _loaded_after(f"import dqlib; dqlib.{name}")


def test_the_merged_modules_are_exported():
    import dqlib.interop
    import dqlib.ledger
    import dqlib.output

    assert dqlib.output is sys.modules["dqlib.output"] and dqlib.fmt is dqlib.output.fmt
    assert dqlib.output_dir is dqlib.output.output_dir
    assert dqlib.DQRoboticsArm is dqlib.interop.DQRoboticsArm
    assert dqlib.to_serial_manipulator is dqlib.interop.to_serial_manipulator
    assert dqlib.ledger.record_claims is sys.modules["dqlib.ledger"].record_claims
    assert {"ledger", "symbolic", "plotting", "robot_plot", "output", "interop"} <= set(dir(dqlib))
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        dqlib.no_such_name


def test_the_kernel_cache_is_discarded_when_any_kernel_source_changes(tmp_path):
    # numba re-uses a cached function while its own file is unchanged, even if a kernel it
    # inlines from another file was edited; dqlib._jit_cache deletes the whole set then
    from dqlib import _jit_cache

    modules = ("_a", "_b")
    for name in modules:
        (tmp_path / f"{name}.py").write_text(f"# {name}\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def fill():
        for f in ("_a.f-10.py311.nbi", "_a.f-10.py311.1.nbc", "_b.g-3.py311.nbi", "other.h-1.py311.nbi"):
            (cache / f).write_text("x")

    fill()
    assert _jit_cache.discard_if_stale(tmp_path, modules)            # no stamp yet: the entries go
    assert sorted(p.name for p in cache.iterdir()) == ["dqlib-kernels.sha256", "other.h-1.py311.nbi"]
    fill()
    assert not _jit_cache.discard_if_stale(tmp_path, modules)        # sources unchanged: kept
    assert len(list(cache.glob("_*.nb?"))) == 3
    (tmp_path / "_b.py").write_text("# _b, edited\n")                # the callee changes ...
    assert _jit_cache.discard_if_stale(tmp_path, modules)            # ... so the caller's entry goes too
    assert not list(cache.glob("_a.*")) and not list(cache.glob("_b.*"))
    assert (cache / "dqlib-kernels.sha256").read_text().strip() == _jit_cache.source_digest(tmp_path, modules)


def test_every_module_with_cached_kernels_is_in_the_digest():
    # a module whose numba kernels are cached but missing from KERNEL_MODULES would keep stale kernels of
    # the modules it calls (the hazard the digest exists for)
    import re

    from dqlib import _jit_cache

    package = Path(_jit_cache.__file__).parent
    cached = {f.stem for f in package.glob("*.py")
              if re.search(r"cache=True|\*\*NO_NRT", f.read_text()) and f.stem != "_jit_cache"}
    assert cached == set(_jit_cache.KERNEL_MODULES), cached ^ set(_jit_cache.KERNEL_MODULES)


def test_the_kernel_cache_check_leaves_a_redirected_cache_alone(tmp_path, monkeypatch):
    from dqlib import _jit_cache

    (tmp_path / "_a.py").write_text("")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "_a.f-1.py311.nbi").write_text("x")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert not _jit_cache.discard_if_stale(tmp_path, ("_a",))
    assert (tmp_path / "__pycache__" / "_a.f-1.py311.nbi").exists()
