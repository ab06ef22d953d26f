"""Figure styles and deterministic figure files for the book.

The only module of :mod:`dqlib` that imports matplotlib; ``import dqlib`` does
not load it.  Every figure of the book is written by :func:`save_figure` to
``figures/NAME.png`` (for the book) and ``figures/NAME.pdf`` (for papers), with
the same name every run and no timestamps inside, so a re-run that changes
nothing leaves ``git status`` clean.
"""

import os
from pathlib import Path

import matplotlib

__all__ = ["STYLES", "figures_dir", "save_figure"]

#: Line styles of the paper's captions (Figs. 1, 2 and 4).
STYLES = {
    "disturbance": {"color": "green", "linestyle": "--", "linewidth": 1.0},       # Fig. 1
    "desired": {"color": "red", "linestyle": "-.", "linewidth": 1.2},             # Fig. 1
    "measured": {"color": "black", "linestyle": "-", "linewidth": 1.2},           # Fig. 1
    "position_reference": {"color": "black", "linestyle": "--", "linewidth": 1.2},  # Fig. 2
    "position_measured": {"color": "green", "linestyle": "-", "linewidth": 1.2},  # Fig. 2
    "corollary1": {"color": "black", "linestyle": "-", "linewidth": 1.2},         # Fig. 4
    "baseline": {"color": "lightgreen", "linestyle": "-", "linewidth": 1.5},      # Fig. 4, "light green"
}


def figures_dir():
    """The directory figures are written to.

    ``$DQLIB_FIGURES`` if set, otherwise ``figures/`` at the root of the book
    (the first parent of the working directory holding ``_config.yml``).

    Raises
    ------
    FileNotFoundError
        If neither is available.
    """
    if os.environ.get("DQLIB_FIGURES"):
        path = Path(os.environ["DQLIB_FIGURES"])
    else:
        here = Path.cwd().resolve()
        roots = [p for p in (here, *here.parents) if (p / "_config.yml").is_file()]
        if not roots:
            raise FileNotFoundError(
                "no _config.yml above the working directory; set DQLIB_FIGURES to choose "
                "where figures go"
            )
        path = roots[0] / "figures"
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig, name):
    """Write ``fig`` to ``figures/NAME.png`` (150 dpi) and ``figures/NAME.pdf``.

    Metadata that would change between runs (creation dates) is left out.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        File stem, letters, digits, ``-`` and ``_`` only.

    Returns
    -------
    pathlib.Path
        The PNG path.
    """
    if not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError(f"figure name must be letters, digits, '-' or '_', got {name!r}")
    out = figures_dir()
    png = out / f"{name}.png"
    fig.savefig(png, dpi=150, metadata={"Software": f"matplotlib {matplotlib.__version__}"})
    fig.savefig(out / f"{name}.pdf", metadata={"CreationDate": None, "ModDate": None})
    return png
