"""The robot on screen: a 3-D drawing of a serial arm from its kinematics.

The joint frames come from the DH link dual quaternions themselves: the pose of
frame ``i`` is ``base x_1^0 ... x_i^{i-1}`` with each ``x_i^{i-1}`` from
:func:`dqlib.dh2dq`, and its origin is :func:`dqlib.translation` of that pose.
Each link is drawn in its two DH steps (the constant offset ``a`` along the
previous ``x`` axis, then the joint's ``d`` along its ``z`` axis), so the
polyline follows the arm's real geometry rather than straight joint-to-joint
chords.

The figure is deterministic: a fixed view, fixed limits and margins, no layout
engine, no pyplot (``matplotlib.figure.Figure`` directly), so the same inputs
give the same drawing.  :func:`section_v_path` is the one place that runs the
Section V experiment for the drawing.
"""

import numpy as np

from . import algebra
from ._validation import as_array
from .kinematics import PRISMATIC, SerialManipulator, dh2dq

__all__ = ["ARM_STYLES", "link_points", "section_v_path", "plot_arm", "plot_section_v_robot", "figure_png"]

#: Styles of the two configurations and of the end-effector path.
ARM_STYLES = {
    "initial": {"color": "tab:blue", "linestyle": "-", "linewidth": 2.5, "marker": "o", "markersize": 4},
    "desired": {"color": "tab:red", "linestyle": "-", "linewidth": 2.5, "marker": "o", "markersize": 4},
    "path": {"color": "black", "linestyle": "--", "linewidth": 1.2},
}


def link_points(robot, q):
    """Points along the arm at configuration ``q``: base, each DH step, end effector.

    Parameters
    ----------
    robot : SerialManipulator
    q : array_like, shape (n,)
        Joint positions (radians, metres for prismatic joints).

    Returns
    -------
    numpy.ndarray, shape (2 n + 2, 3)
        Row 0 is the base origin; rows ``2 i + 1`` and ``2 i + 2`` the origins
        after the constant part and after the whole of link ``i + 1``; the last
        row is the end-effector origin, ``translation(robot.fkm(q))``.

    Raises
    ------
    TypeError
        If ``robot`` is not a :class:`~dqlib.SerialManipulator`.
    ValueError
        If ``q`` does not have shape ``(n,)`` or is not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from dqlib import SerialManipulator
    >>> planar = SerialManipulator([[0, 0], [0, 0], [1.0, 1.0], [0, 0]])
    >>> link_points(planar, [0.0, np.pi / 2])[-1].round(12) + 0.0   # elbow up: (1, 1, 0)
    array([1., 1., 0.])
    """
    if not isinstance(robot, SerialManipulator):
        raise TypeError(f"robot must be a SerialManipulator, got {type(robot).__name__}")
    q = as_array(q, "q")
    if q.shape != (robot.dof,):
        raise ValueError(f"q must have shape ({robot.dof},), got shape {q.shape}")
    prismatic = robot.joint_types == PRISMATIC
    theta = robot.theta + np.where(prismatic, 0.0, q)
    d = robot.d + np.where(prismatic, q, 0.0)
    zeros = np.zeros(robot.dof)
    # The two DH steps of each link, as dual quaternions (modified: rotx transx, then rotz transz;
    # standard: rotz transz, then transx rotx); their product is dh2dq of the whole link.
    screw = dh2dq(theta, d, zeros, zeros, robot.convention)
    offset = dh2dq(zeros, zeros, robot.a, robot.alpha, robot.convention)
    steps = (offset, screw) if robot.convention == "modified" else (screw, offset)
    pose = robot.base
    points = [algebra.translation(pose)]
    for i in range(robot.dof):
        for step in steps:
            pose = algebra.mul(pose, step[i])
            points.append(algebra.translation(pose))
    points.append(algebra.translation(algebra.mul(pose, robot.effector)))
    return np.array(points)


def section_v_path():
    """The Section V run drawn by :func:`plot_section_v_robot`: Corollary 1 at the book's alpha.

    The run of Figs. 1-3, :func:`dqlib.experiment.corollary1_run` (the Comau
    from ``theta_init`` to ``x_d`` under ``omega = 1.1 cos 5t``, output times
    :func:`dqlib.experiment.transient_time_grid`), so this page draws the same
    trajectory page 05 plots, computed once per kernel.

    Returns
    -------
    setup : SectionV
    run : Trajectory
    """
    from . import experiment

    return experiment.section_v(), experiment.corollary1_run()


def plot_arm(ax, robot, q, *, style, label=None):
    """Draw the arm at ``q`` on a 3-D axes as a polyline through :func:`link_points`.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
    robot : SerialManipulator
    q : array_like, shape (n,)
    style : dict
        Line keyword arguments (e.g. one of :data:`ARM_STYLES`).
    label : str, optional

    Returns
    -------
    numpy.ndarray, shape (2 n + 2, 3)
        The points drawn.
    """
    points = link_points(robot, q)
    ax.plot(points[:, 0], points[:, 1], points[:, 2], label=label, **style)
    ax.scatter(*points[-1], color=style.get("color"), marker="s", s=30, depthshade=False)
    return points


def plot_section_v_robot(setup=None, run=None, *, elev=22.0, azim=-58.0):
    """The Comau at ``theta_init`` and ``theta_d`` with the end-effector path of the Section V run.

    Parameters
    ----------
    setup, run : SectionV and Trajectory, optional
        Default: :func:`section_v_path`.
    elev, azim : float
        The fixed view (degrees).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.robot_data`` holds the plotted arrays: ``initial`` and
        ``desired`` (link points), ``path`` (end-effector positions, (T, 3)).
    """
    from matplotlib.figure import Figure  # no pyplot: no global state, no GUI backend

    if setup is None or run is None:
        setup, run = section_v_path()
    robot = setup.robot
    fig = Figure(figsize=(6.4, 5.6))
    fig.subplots_adjust(left=0.0, right=0.94, bottom=0.04, top=0.98)
    ax = fig.add_subplot(projection="3d")
    initial = plot_arm(ax, robot, setup.q_init, style=ARM_STYLES["initial"],
                       label=r"$\theta_\mathrm{init} = [-54\ 36\ -90\ 0\ 90\ 0]^\circ$")
    desired = plot_arm(ax, robot, setup.q_desired, style=ARM_STYLES["desired"],
                       label=r"$\theta_d = [90\ 0\ -90\ 0\ 90\ 0]^\circ$ (pose $x_d$)")
    base = algebra.translation(robot.base)
    ax.scatter(*base, color="dimgray", marker="^", s=80, depthshade=False, label="base frame")
    path = algebra.translation(run.x)
    ax.plot(path[:, 0], path[:, 1], path[:, 2], label="end-effector path, Corollary 1 run",
            **ARM_STYLES["path"])
    # The floor under the base, and equal scales on the three axes (a fixed cube around the arm).
    everything = np.vstack([initial, desired, path])
    centre = 0.5 * (everything.min(axis=0) + everything.max(axis=0))
    half = 0.55 * np.ptp(everything, axis=0).max()
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize="small")
    fig.robot_data = {"initial": initial, "desired": desired, "path": path}
    return fig


def figure_png(fig, dpi=110):
    """PNG bytes of ``fig`` with no run-dependent metadata (the same figure gives the same bytes).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float

    Returns
    -------
    bytes
    """
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    return buffer.getvalue()
