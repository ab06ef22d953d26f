"""dqlib.robot_plot: the arm drawn from its kinematics, deterministically.

The drawing is checked by what it shows (the plotted points), as the figures' tests do, and its PNG is
compared with a second rendering in the same process (same inputs, same bytes).
"""

import numpy as np
import pytest

import dqlib
from dqlib import robot_plot
from dqlib.kinematics import PRISMATIC, REVOLUTE


@pytest.fixture(scope="module")
def section_v():
    return robot_plot.section_v_path()


def test_link_points_end_at_the_forward_kinematics():
    rng = np.random.default_rng(15)
    comau = dqlib.comau_smart_six()
    standard = dqlib.SerialManipulator([[0.1, 0, 0.3], [0.3, 0.2, 0.0], [0.0, 0.4, 0.25], [np.pi / 2, 0, -np.pi / 2],
                                        [REVOLUTE, PRISMATIC, REVOLUTE]],
                                       base=dqlib.random_unit(rng=rng), effector=dqlib.random_unit(rng=rng))
    for robot in (comau, standard):
        for q in rng.uniform(-np.pi, np.pi, (20, robot.dof)):
            points = robot_plot.link_points(robot, q)
            assert points.shape == (2 * robot.dof + 2, 3)
            assert np.allclose(points[0], dqlib.translation(robot.base), atol=1e-14)
            assert np.allclose(points[-1], dqlib.translation(robot.fkm(q)), atol=1e-12)


def test_link_points_follow_the_dh_lengths():
    """Each DH step moves the origin by |a_i| (offset) and |d_i + q_i| (screw): the drawing has the arm's size."""
    comau = dqlib.comau_smart_six()
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, comau.dof)
    steps = np.linalg.norm(np.diff(robot_plot.link_points(comau, q)[:-1], axis=0), axis=1)
    assert np.allclose(steps[0::2], np.abs(comau.a), atol=1e-12)      # modified DH: offset first
    assert np.allclose(steps[1::2], np.abs(comau.d), atol=1e-12)


def test_bad_input_is_refused():
    comau = dqlib.comau_smart_six()
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        robot_plot.link_points(comau, np.zeros(5))
    with pytest.raises(ValueError):
        robot_plot.link_points(comau, np.full(6, np.nan))
    with pytest.raises(TypeError, match="SerialManipulator"):
        robot_plot.link_points("comau", np.zeros(6))


def test_section_v_figure_shows_both_poses_and_the_path(section_v):
    setup, run = section_v
    fig = robot_plot.plot_section_v_robot(setup, run)
    data = fig.robot_data
    assert np.allclose(data["initial"][-1], dqlib.translation(setup.x_init), atol=1e-12)
    assert np.allclose(data["desired"][-1], dqlib.translation(setup.x_d), atol=1e-12)
    assert np.allclose(data["path"][0], dqlib.translation(setup.x_init), atol=1e-12)
    assert np.abs(data["path"][-1] - dqlib.translation(setup.x_d)).max() < 3e-3
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert len(lines) == 3
    assert np.allclose(np.array(lines[2].get_data_3d()).T, data["path"])
    assert len(ax.get_legend().get_texts()) == 4


def test_the_figure_is_deterministic(section_v):
    setup, run = section_v
    first = robot_plot.figure_png(robot_plot.plot_section_v_robot(setup, run))
    second = robot_plot.figure_png(robot_plot.plot_section_v_robot(setup, run))
    assert first == second and first[:8] == b"\x89PNG\r\n\x1a\n"
