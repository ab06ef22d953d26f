"""Every figure of the book: one figure factory, the paper's styles, the figure builders.

The only module of :mod:`dqlib` that imports matplotlib; ``import dqlib`` does
not load it, and it never imports pyplot (no global state, no GUI backend).

One helper for every figure: :func:`figure` creates it (sizes and margins from
:data:`LAYOUTS`, in one place; fixed margins rather than a layout engine,
which measures every tick label and costs more than the drawing), and
:func:`show` writes it with :func:`save_figure` under the one naming scheme
``NN-slug`` (``NN`` the page number, ``slug`` lowercase words joined by
``-``) and returns the image for the drawing cell to display, so the book
shows the figure through the cell's ``mystnb: figure`` metadata (caption and
name for ``{numref}``), never a file from ``figures/``.

Where files go is :mod:`dqlib.output`'s decision (``_build/outputs`` in the
book); until that module is installed, :func:`save_figure` applies the same
rule itself.

The figure builders take plain arrays (times, poses, norms), not simulation
objects, so any run can be drawn.  The gains of Section V are in the
thousands and the transient lasts milliseconds while the run lasts seconds:
``time_scale="log"`` draws the time axis logarithmically from the first
positive sample, which shows both at once.
"""

import os
import re
import tempfile
from pathlib import Path

import matplotlib
import numpy as np

from ._validation import as_array

__all__ = ["STYLES", "COMPONENT_LABELS", "LAYOUTS", "FIGURE_NAME", "figure", "show", "save_figure", "output_dir",
           "figures_dir", "plot_components", "plot_position", "plot_error_norm", "plot_effort", "set_time_axis"]

#: Line styles of the paper's captions (Figs. 1, 2 and 4), and of the book's own figures.
STYLES = {
    "disturbance": {"color": "green", "linestyle": "--", "linewidth": 1.0},       # Fig. 1
    "desired": {"color": "red", "linestyle": "-.", "linewidth": 1.2},             # Fig. 1
    "measured": {"color": "black", "linestyle": "-", "linewidth": 1.2},           # Fig. 1
    "position_reference": {"color": "black", "linestyle": "--", "linewidth": 1.2},  # Fig. 2
    "position_measured": {"color": "green", "linestyle": "-", "linewidth": 1.2},  # Fig. 2
    "corollary1": {"color": "black", "linestyle": "-", "linewidth": 1.2},         # Fig. 4
    "baseline": {"color": "lightgreen", "linestyle": "-", "linewidth": 1.5},      # Fig. 4, "light green"
    "theorem1": {"color": "tab:blue", "linestyle": "-", "linewidth": 1.2},
    "theorem2": {"color": "tab:orange", "linestyle": "-", "linewidth": 1.2},
    "theorem2_weighted": {"color": "tab:purple", "linestyle": "-", "linewidth": 1.2},
    "error_model": {"color": "black", "linestyle": "-", "linewidth": 1.0},
    "robot_model": {"color": "tab:blue", "linestyle": "--", "linewidth": 1.0},
    "bound": {"color": "red", "linestyle": "-.", "linewidth": 1.0},
    "paper_value": {"color": "gray", "linestyle": ":", "linewidth": 1.0},
    "moved": {"color": "tab:red", "linestyle": "--", "linewidth": 1.0},
}

#: Names of the eight entries of ``vec x = [P(x) w, x, y, z, D(x) w, x, y, z]``.
COMPONENT_LABELS = ("$\\mathcal{P}_w$", "$\\mathcal{P}_x$", "$\\mathcal{P}_y$", "$\\mathcal{P}_z$",
                    "$\\mathcal{D}_w$", "$\\mathcal{D}_x$", "$\\mathcal{D}_y$", "$\\mathcal{D}_z$")

#: Figure sizes (inches) and margins, by kind.  Every figure of the book is one of these.
LAYOUTS = {
    "single": dict(figsize=(6.0, 3.8), left=0.15, right=0.97, bottom=0.14, top=0.95),
    "square": dict(figsize=(5.5, 4.2), left=0.16, right=0.97, bottom=0.13, top=0.96),
    "wide": dict(figsize=(8.4, 3.6), left=0.09, right=0.91, bottom=0.16, top=0.84, wspace=0.45),
    "triple": dict(figsize=(11.0, 3.9), left=0.065, right=0.99, bottom=0.22, top=0.96, wspace=0.32),
    "stacked": dict(figsize=(6.0, 4.8), left=0.14, right=0.97, bottom=0.11, top=0.97, hspace=0.1),
    "components": dict(figsize=(8.0, 7.5), left=0.1, right=0.97, bottom=0.07, top=0.93, wspace=0.3,
                       hspace=0.15),
    "position": dict(figsize=(6.0, 5.5), left=0.14, right=0.95, bottom=0.1, top=0.95, hspace=0.15),
}

#: The naming scheme of figure files: the page number, then lowercase words joined by "-".
FIGURE_NAME = re.compile(r"^[0-9]{2}-[a-z0-9]+(-[a-z0-9]+)*$")


def figure(nrows=1, ncols=1, *, kind="single", sharex=False, sharey=False, **margins):
    """A new figure (no pyplot) and its axes, sized and spaced by :data:`LAYOUTS`.

    Parameters
    ----------
    nrows, ncols : int
    kind : str
        A key of :data:`LAYOUTS`.
    sharex, sharey : bool
    **margins
        Overrides of the layout's ``left``, ``right``, ``bottom``, ``top``,
        ``wspace``, ``hspace`` (fractions of the figure).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of Axes, shape (nrows, ncols)
    """
    from matplotlib.figure import Figure

    if kind not in LAYOUTS:
        raise ValueError(f"kind must be one of {sorted(LAYOUTS)}, got {kind!r}")
    layout = dict(LAYOUTS[kind])
    fig = Figure(figsize=layout.pop("figsize"))
    layout.setdefault("wspace", 0.3)
    layout.setdefault("hspace", 0.15)
    layout.update(margins)
    fig.subplots_adjust(**layout)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=sharex, sharey=sharey)
    return fig, axes


def show(fig, name):
    """Write ``fig`` (:func:`save_figure`) and return it as an image for the drawing cell to display.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        ``NN-slug`` (:data:`FIGURE_NAME`), e.g. ``"05-fig1-components"``.

    Returns
    -------
    IPython.display.Image
        The PNG written, so that the cell's output is the figure and its
        ``mystnb: figure`` metadata can caption and number it.
    """
    if not isinstance(name, str) or not FIGURE_NAME.match(name):
        raise ValueError(f"figure name must follow the scheme NN-slug (page number, lowercase words joined by "
                         f"'-'), got {name!r}")
    from IPython.display import Image

    png = Path(save_figure(fig, name))
    return Image(data=png.read_bytes(), format="png")


try:                                         # INFRA's one place for outputs and the one atomic writer
    from .output import output_dir, save_figure  # noqa: F401
except ImportError:
    def output_dir():
        """Where outputs go: ``$DQLIB_OUTPUT_DIR``; else ``<book root>/_build/outputs``; else ``./dqlib-outputs``."""
        if os.environ.get("DQLIB_OUTPUT_DIR"):
            path = Path(os.environ["DQLIB_OUTPUT_DIR"])
        else:
            here = Path.cwd().resolve()
            roots = [p for p in (here, *here.parents) if (p / "_config.yml").is_file()]
            path = roots[0] / "_build" / "outputs" if roots else here / "dqlib-outputs"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def _save_atomically(fig, path, **options):
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
        os.close(fd)
        try:
            fig.savefig(tmp, format=path.suffix[1:], **options)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)

    def save_figure(fig, name):
        """Write ``fig`` to ``output_dir()/NAME.png`` (150 dpi) and ``NAME.pdf``, without changing metadata.

        Returns
        -------
        pathlib.Path
            The PNG path.

        Raises
        ------
        ValueError
            On an empty name or one with characters other than letters, digits, ``-`` and ``_``.
        """
        if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
            raise ValueError(f"figure name must be letters, digits, '-' or '_', got {name!r}")
        out = output_dir()
        png = out / f"{name}.png"
        _save_atomically(fig, png, dpi=150, metadata={"Software": f"matplotlib {matplotlib.__version__}"})
        _save_atomically(fig, out / f"{name}.pdf", metadata={"CreationDate": None, "ModDate": None})
        return png


def figures_dir():
    """Deprecated alias of :func:`output_dir` (the old ledger module calls it)."""
    return output_dir()


def _as_1d(values, name):
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)):
        raise ValueError(f"{name} must be a finite 1-d array with at least 2 samples, got shape "
                         f"{values.shape}")
    return values


def _check_time(t):
    t = _as_1d(t, "t")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t


def _check_vector(value, name, size):
    value = as_array(value, name, last_dim=size)
    if value.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {value.shape}")
    return value


def _check_series(values, t, name, width=None):
    values = as_array(values, name)
    if values.ndim == 1:
        values = values[:, None]
    if values.shape[0] != t.size or (width is not None and values.shape[1] != width):
        want = f"({t.size}, {width})" if width is not None else f"({t.size},) or ({t.size}, m)"
        raise ValueError(f"{name} must have shape {want}, got {values.shape}")
    return values


def set_time_axis(ax, t, time_scale):
    """Linear axis over ``[t0, t_end]`` or log axis from the first positive sample.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    t : numpy.ndarray
    time_scale : {"linear", "log"}

    Returns
    -------
    numpy.ndarray of bool
        The samples to draw (``t > 0`` on a log axis).
    """
    if time_scale == "linear":
        ax.set_xlim(t[0], t[-1])
        return np.ones(t.size, dtype=bool)
    if time_scale == "log":
        keep = t > 0
        if keep.sum() < 2:
            raise ValueError("a log time axis needs at least two positive samples")
        ax.set_xscale("log")
        ax.set_xlim(t[keep][0], t[-1])
        return keep
    raise ValueError(f"time_scale must be 'linear' or 'log', got {time_scale!r}")


def plot_components(t, x, x_d, omega, *, time_scale="log", labels=COMPONENT_LABELS):
    """Fig. 1: the eight entries of ``vec x_m(t)`` with ``vec x_d`` and the disturbance.

    Measured black solid, desired red dash-dotted, disturbance green dashed
    (the caption's styles).  The disturbance is drawn normalised to unit
    amplitude, ``omega(t) / max|omega|``, on the same axis as the entries (which
    lie in ``[-1, 1]``), so its phase can be read against them; a twin axis per
    panel would double the number of axes to draw.

    Parameters
    ----------
    t : array_like, shape (T,)
    x : array_like, shape (T, 8)
        ``vec x_m(t)``.
    x_d : array_like, shape (8,)
    omega : array_like, shape (T,) or (T, 1)
    time_scale : {"log", "linear"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _check_time(t)
    x = _check_series(x, t, "x", 8)
    x_d = _check_vector(x_d, "x_d", 8)
    omega = _check_series(omega, t, "omega", 1)[:, 0]
    scale = np.abs(omega).max()
    if scale == 0:
        raise ValueError("omega is identically zero")
    fig, axes = figure(4, 2, kind="components", sharex=True)
    for i, ax in enumerate(axes.T.ravel()):   # primary part in the left column, dual part right
        keep = set_time_axis(ax, t, time_scale)
        if i not in (3, 7):                   # x tick labels on the bottom row only; y tick labels everywhere
            ax.tick_params(labelbottom=False)
        ax.plot(t[keep], omega[keep] / scale, **STYLES["disturbance"],
                label=f"disturbance $\\omega(t)/{scale:.3g}$")
        ax.axhline(x_d[i], **STYLES["desired"], label="desired $x_d$")
        ax.plot(t[keep], x[keep, i], **STYLES["measured"], label="measured $x_m$")
        ax.set_ylabel(labels[i])
        if i in (3, 7):
            ax.set_xlabel("time t [s]" + (" (log scale)" if time_scale == "log" else ""))
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper center", ncols=3, fontsize="small")
    return fig


def plot_position(t, p, p_d, *, time_scale="log"):
    """Fig. 2: the Cartesian position ``p_m(t)``, reference black dashed, measured green solid.

    Parameters
    ----------
    t : array_like, shape (T,)
    p : array_like, shape (T, 3)
        ``translation(x_m(t))`` in metres.
    p_d : array_like, shape (3,)
    time_scale : {"log", "linear"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _check_time(t)
    p = _check_series(p, t, "p", 3)
    p_d = _check_vector(p_d, "p_d", 3)
    fig, axes = figure(3, 1, kind="position", sharex=True)
    for i, (ax, name) in enumerate(zip(axes[:, 0], "xyz")):
        keep = set_time_axis(ax, t, time_scale)
        ax.axhline(p_d[i], **STYLES["position_reference"], label="reference")
        ax.plot(t[keep], p[keep, i], **STYLES["position_measured"], label="measured")
        ax.set_ylabel(f"${name}$ [m]")
    axes[-1, 0].set_xlabel("time t [s]" + (" (log scale)" if time_scale == "log" else ""))
    axes[0, 0].legend(loc="best", fontsize="small")
    return fig


def plot_error_norm(t, e_norm, omega, *, time_scales=("linear", "log")):
    """Fig. 3: ``||vec e(t)||_2`` with the disturbance, one panel per time scale.

    The error norm is black on a logarithmic value axis (it falls by orders
    of magnitude, then oscillates with the disturbance); ``omega(t)`` is
    green dashed on a linear twin axis on the right.

    Parameters
    ----------
    t : array_like, shape (T,)
    e_norm : array_like, shape (T,)
    omega : array_like, shape (T,) or (T, m)
    time_scales : sequence of {"linear", "log"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _check_time(t)
    e_norm = _check_series(e_norm, t, "e_norm", 1)[:, 0]
    omega = _check_series(omega, t, "omega")
    fig, axes = figure(1, len(time_scales), kind="wide")
    for ax, scale in zip(axes[0], time_scales):
        keep = set_time_axis(ax, t, scale)
        ax.plot(t[keep], e_norm[keep], **STYLES["measured"], label="$\\|\\mathrm{vec}\\,e(t)\\|_2$")
        ax.set_yscale("log")
        ax.set_xlabel("time t [s]" + (" (log scale)" if scale == "log" else ""))
        twin = ax.twinx()
        twin.plot(t[keep], omega[keep], **STYLES["disturbance"], label="$\\omega(t)$ (right axis)")
        twin.tick_params(axis="y", colors="green", labelsize="small")
    axes[0, 0].set_ylabel("error norm")
    h1, l1 = axes[0, 0].get_legend_handles_labels()
    h2, l2 = fig.axes[-1].get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, loc="upper center", ncols=2, fontsize="small")
    return fig


def plot_effort(t, efforts, *, styles=("corollary1", "baseline"), time_scales=("linear", "log")):
    """Fig. 4: control effort ``||theta_dot(t)||_2`` of several controllers.

    Parameters
    ----------
    t : array_like, shape (T,)
    efforts : dict
        ``{label: array (T,)}``, drawn in order with the styles named in ``styles``
        (Corollary 1 black, the baseline light green, as in the paper).
    styles : sequence of str
        Keys of :data:`STYLES`, one per entry of ``efforts``.
    time_scales : sequence of {"linear", "log"}

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _check_time(t)
    if len(efforts) != len(styles):
        raise ValueError(f"need one style per effort curve, got {len(efforts)} curves and "
                         f"{len(styles)} styles")
    curves = {label: _check_series(v, t, f"efforts[{label!r}]", 1)[:, 0] for label, v in efforts.items()}
    fig, axes = figure(1, len(time_scales), kind="wide")
    for ax, scale in zip(axes[0], time_scales):
        keep = set_time_axis(ax, t, scale)
        # Light green first, underneath, so the black curve stays visible where they overlap.
        for (label, curve), style in reversed(list(zip(curves.items(), styles))):
            ax.plot(t[keep], curve[keep], **STYLES[style], label=label)
        ax.set_xlabel("time t [s]" + (" (log scale)" if scale == "log" else ""))
        ax.set_yscale("log")
    axes[0, 0].set_ylabel("$\\|\\dot\\theta(t)\\|_2$ [rad/s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles[::-1], labels[::-1], loc="upper center", ncols=len(curves), fontsize="small")
    return fig
