"""Keep numba's on-disk cache of the compiled kernels consistent with their sources (internal).

numba (``cache=True``) stores each compiled function under ``dqlib/__pycache__`` and
re-uses it while *that function's own file* is unchanged; it does not notice an edit to
a function it calls in another file.  The closed loops of :mod:`dqlib._loop_kernels`
inline the chain of :mod:`dqlib._kernels` and the laws of :mod:`dqlib._control_kernels`,
so after an edit to either the loops would keep running the old code.  At import,
:func:`discard_if_stale` compares one digest of all the kernel sources with the digest
stored beside the cache and, when they differ, deletes the cached kernels so that numba
compiles them again from the current sources.

Only the cache in the package's own ``__pycache__`` (numba's default for a source
checkout) is handled; a cache redirected with ``NUMBA_CACHE_DIR`` is left alone.
"""

import hashlib
import os
from pathlib import Path

#: The modules with ``@njit(cache=True)`` functions, which may call one another.
KERNEL_MODULES = ("_kernels", "_control_kernels", "_lane_kernels", "_loop_kernels", "_bdf_kernel", "sampled_data")

#: The stamp file (in the cache directory) holding the digest the cache was built from.
STAMP = "dqlib-kernels.sha256"


def source_digest(package_dir, modules=KERNEL_MODULES):
    """SHA-256 of the kernel modules' sources, in ``modules`` order.

    Parameters
    ----------
    package_dir : path-like
        The directory holding ``<module>.py`` for each of ``modules``.
    modules : sequence of str
        Module names (without ``.py``).

    Returns
    -------
    str
        The hexadecimal digest.
    """
    h = hashlib.sha256()
    for name in modules:
        h.update(name.encode())
        h.update(Path(package_dir, f"{name}.py").read_bytes())
    return h.hexdigest()


def discard_if_stale(package_dir=None, modules=KERNEL_MODULES):
    """Delete the cached kernels of ``modules`` unless they were built from the current sources.

    Parameters
    ----------
    package_dir : path-like, optional
        The package directory (default: dqlib's).
    modules : sequence of str
        The modules whose cache entries (``__pycache__/<module>.*.nbi`` and ``.nbc``) go together.

    Returns
    -------
    bool
        True when cache files were deleted (the sources changed since the stamp was written, or
        cache files without a stamp were found); False when the cache is current, empty, or
        cannot be checked.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    package_dir = Path(__file__).parent if package_dir is None else Path(package_dir)
    cache = package_dir / "__pycache__"
    try:
        digest = source_digest(package_dir, modules)
        stamp = cache / STAMP
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        removed = False
        for name in modules:
            for path in list(cache.glob(f"{name}.*.nbi")) + list(cache.glob(f"{name}.*.nbc")):
                path.unlink(missing_ok=True)
                removed = True
        cache.mkdir(exist_ok=True)
        tmp = cache / f"{STAMP}.{os.getpid()}"
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)          # atomic: a concurrent import sees the old stamp or the new
        return removed
    except OSError:                     # read-only install: numba uses its own cache directory there
        return False
