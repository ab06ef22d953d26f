"""Where the book's outputs go, and the one way they are written.

Every file a notebook writes -- figures (PNG and PDF) and the claims ledger -- goes to :func:`output_dir`,
never into the committed ``figures/``: a build or a test run leaves every tracked file as it was. The committed
copies in ``figures/`` (the report page's ledger, the figures of the README) are refreshed only by
``make figures``, which copies the outputs of a strict build there.

Every file is written by :func:`write_atomic`: a temporary file beside the target, renamed over it, so a
reader (or a commit, or a second notebook) never sees half a file, and an interrupted writer leaves none behind.

Numbers meant for a reader's eyes are printed with :func:`fmt`, whose text does not depend on the last bits of
round-off (no ``-0``, no NumPy column widths).
"""

import hashlib
import io
import math
import os
import pickle
import signal
import tempfile
import threading
from pathlib import Path

__all__ = ["OUTPUT_DIR_ENV", "book_root", "output_dir", "cache_dir", "cached", "committed_dir", "write_atomic",
           "save_figure", "save_csv", "fmt"]

#: Environment variable that chooses the output directory (set by the tests, and by ``make figures``).
OUTPUT_DIR_ENV = "DQLIB_OUTPUT_DIR"


def book_root(start=None):
    """The book's root: the first directory at or above ``start`` (default the cwd) holding ``_config.yml``.

    When that directory is ``book/`` the root is its parent.  ``None`` when there is none.

    Parameters
    ----------
    start : path-like, optional
        Where to start looking (default the working directory).

    Returns
    -------
    pathlib.Path or None
    """
    here = Path(start if start is not None else Path.cwd()).resolve()
    for directory in (here, *here.parents):
        if (directory / "_config.yml").is_file():
            return directory.parent if directory.name == "book" else directory
    return None


def output_dir():
    """The directory outputs are written to (created if missing).

    ``$DQLIB_OUTPUT_DIR`` if set; else ``<book root>/_build/outputs`` when a ``_config.yml`` is found at or
    above the working directory (see :func:`dqlib.output.book_root`); else ``./dqlib-outputs``.

    Returns
    -------
    pathlib.Path
    """
    chosen = os.environ.get(OUTPUT_DIR_ENV, "").strip()
    if chosen:
        path = Path(chosen)
    else:
        root = book_root()
        path = root / "_build" / "outputs" if root is not None else Path.cwd() / "dqlib-outputs"
    path.mkdir(parents=True, exist_ok=True)
    return path


def cache_dir():
    """Where :func:`cached` keeps results: ``<output_dir()>-cache``, beside the outputs (created if missing).

    Beside, not inside: nothing in it is an output, and ``make figures`` copies only outputs. The strict
    build's pages share ``_build/outputs-cache``; nbval gives every notebook its own output directory, hence
    its own empty cache, so there every page computes everything itself.

    Returns
    -------
    pathlib.Path
    """
    out = output_dir()
    path = out.parent / f"{out.name}-cache"
    path.mkdir(parents=True, exist_ok=True)
    return path


def cached(kind, key, compute):
    """``compute()``, computed once per ``key`` by all the processes that share :func:`cache_dir`.

    The value is pickled to ``<cache_dir()>/<kind>-<sha256 of repr(key)>.pkl`` (written with
    :func:`write_atomic`, so concurrent pages never read half a file); a missing or unreadable file is
    recomputed. ``key`` must name everything the value depends on (inputs, code and solver versions): a
    cached value is the same one ``compute()`` returned, bit for bit, so a page that reads it prints what it
    would have printed computing it on the same machine.

    Parameters
    ----------
    kind : str
        A file-name prefix (letters, digits, ``-``, ``_``).
    key : object
        Anything with a deterministic ``repr`` (numbers, strings, tuples, bytes).
    compute : callable
        Returns the value (picklable).
    """
    if not kind or not all(c.isalnum() or c in "-_" for c in kind):
        raise ValueError(f"kind must be a non-empty file-name prefix of letters, digits, '-' and '_', got {kind!r}")
    digest = hashlib.sha256(repr((kind, key)).encode()).hexdigest()[:32]
    path = cache_dir() / f"{kind}-{digest}.pkl"
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        pass
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
        pass                                   # unreadable or from another dqlib: compute afresh
    value = compute()
    write_atomic(path, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
    return value


def committed_dir():
    """``<book root>/figures``: the committed figures and ledger (read-only for notebooks).

    Raises
    ------
    FileNotFoundError
        If no ``_config.yml`` is found at or above the working directory.
    """
    root = book_root()
    if root is None:
        raise FileNotFoundError("no _config.yml at or above the working directory: not inside the book")
    return root / "figures"


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


class _Terminated(BaseException):
    """SIGTERM arrived while a file was being written (re-delivered once the temporary file is gone)."""


def _raise_terminated(signum, frame):
    raise _Terminated


def _remove(tmp):
    if tmp is not None and os.path.exists(tmp):
        os.remove(tmp)


def write_atomic(path, data):
    """Write ``data`` (``str``, UTF-8 encoded, or bytes) to ``path`` atomically.

    The data goes to a temporary file in the same directory, which is then renamed over ``path``
    (``os.replace``, atomic on POSIX): readers see the old file or the new one, never a part.  On any
    exception, ``KeyboardInterrupt`` or SIGTERM the temporary file is removed and ``path`` is untouched.
    The file gets the permissions ``open()`` would give it (``0o666`` minus the umask).

    Parameters
    ----------
    path : path-like
        Target file; its directory is created if missing.
    data : str or bytes

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    TypeError
        If ``data`` is neither ``str`` nor bytes-like.
    """
    path = Path(path)
    if isinstance(data, str):
        payload = data.encode("utf8")
    elif isinstance(data, (bytes, bytearray, memoryview)):
        payload = bytes(data)
    else:
        raise TypeError(f"data must be str or bytes, got {type(data).__name__}")
    path.parent.mkdir(parents=True, exist_ok=True)
    # SIGTERM becomes an exception while the file is written (signal handlers can only be set from the main
    # thread), so the temporary file is removed; then the signal is re-delivered to the previous handler.
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main else None
    tmp, terminated = None, False
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
        tmp = None
    except _Terminated:
        terminated = True
    finally:
        _remove(tmp)
        if in_main:     # None: the previous handler was not set from Python (the default, then)
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    if terminated:
        os.kill(os.getpid(), signal.SIGTERM)
        raise InterruptedError(f"SIGTERM while writing {path}; it was left as it was")
    return path


def _check_name(name):
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError(f"figure name must be letters, digits, '-' or '_', got {name!r}")


def save_figure(fig, name, *, dpi=150):
    """Write ``fig`` to ``<output_dir>/NAME.png`` (``dpi``) and ``NAME.pdf``, deterministically.

    No timestamp or software version is stored in either file, so the same figure gives the same bytes on one
    machine (across machines, compare figures by what they show: ``make test-outputs``).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        File stem, letters, digits, ``-`` and ``_`` only.
    dpi : float, optional
        Resolution of the PNG.

    Returns
    -------
    pathlib.Path
        The PNG path.

    Raises
    ------
    ValueError
        On an empty name or one with other characters.
    """
    _check_name(name)
    out = output_dir()
    formats = {"png": dict(dpi=dpi, metadata={"Software": None}),
               "pdf": dict(metadata={"Creator": None, "Producer": None, "CreationDate": None, "ModDate": None})}
    for ext, options in formats.items():
        buffer = io.BytesIO()
        fig.savefig(buffer, format=ext, **options)
        write_atomic(out / f"{name}.{ext}", buffer.getvalue())
    return out / f"{name}.png"


def save_csv(name, columns):
    """Write the data behind a figure to ``<output_dir>/NAME.csv``: one header line, one row per sample.

    Numbers are written with 12 significant digits; ``make test-outputs`` compares a fresh file with the
    committed one to 6 significant digits, so round-off that differs between CPUs cannot fail it.

    Parameters
    ----------
    name : str
        File stem, letters, digits, ``-`` and ``_`` only (the figure's name).
    columns : dict of str to array_like
        Column name -> 1-D values, all of the same length; a 2-D value of shape (T, k) becomes the k
        columns ``NAME[0]`` ... ``NAME[k-1]``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        On a bad name, an empty ``columns``, columns of different lengths or non-finite values.
    """
    import numpy as np

    _check_name(name)
    if not isinstance(columns, dict) or not columns:
        raise ValueError("columns must be a non-empty dict of column name -> values")
    header, data = [], []
    for key, values in columns.items():
        arr = np.asarray(values, dtype=float)
        if arr.ndim == 1:
            header.append(str(key))
            data.append(arr)
        elif arr.ndim == 2:
            header += [f"{key}[{k}]" for k in range(arr.shape[1])]
            data += list(arr.T)
        else:
            raise ValueError(f"column {key!r} must be 1-D or 2-D, got shape {arr.shape}")
    if len({d.size for d in data}) != 1:
        raise ValueError(f"columns must have one length, got {sorted({d.size for d in data})}")
    table = np.column_stack(data)
    if not np.all(np.isfinite(table)):
        raise ValueError("columns contain non-finite values (NaN or inf)")
    lines = [",".join(header)] + [",".join(f"{v:.12g}" for v in row) for row in table]
    path = output_dir() / f"{name}.csv"
    write_atomic(path, "\n".join(lines) + "\n")
    return path


def fmt(x, digits=4):
    """``x`` to ``digits`` significant digits, as text that round-off cannot change the look of.

    A zero (or a value below ``1e-12`` in magnitude, round-off of one) prints as ``0``, never ``-0``; other
    values as ``format(x, f".{digits}g")``.  Sequences print as ``[a, b, ...]``.

    Parameters
    ----------
    x : float, sequence of floats or numpy.ndarray
        The value(s); an array prints as a (nested) list.
    digits : int, optional
        Significant digits.

    Returns
    -------
    str

    Examples
    --------
    >>> fmt(-1e-17), fmt(0.0013001), fmt([1.0, -2e-18, 2.5], 3)
    ('0', '0.0013', '[1, 0, 2.5]')
    """
    if hasattr(x, "tolist"):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(fmt(v, digits) for v in x) + "]"
    x = float(x)
    if math.isfinite(x) and abs(x) < 1e-12:
        return "0"
    return format(x, f".{digits}g")
