"""Figure helpers: deterministic files, the paper's styles, input checks."""

import subprocess
import sys

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from dqlib import plotting  # noqa: E402


@pytest.fixture
def out(tmp_path, monkeypatch):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path))
    return tmp_path


def sample_run(T=400):
    t = np.concatenate([[0.0], np.logspace(-5, 1, T - 1)])
    x_d = np.array([0.0, 0.707107, 0.707107, 0.0, 0.281807, -0.38007, 0.38007, 0.281807])
    x0 = np.array([-0.275, -0.432, 0.847, -0.140, -0.184, -0.387, -0.197, 0.362])
    decay = np.exp(-t / 2e-3)[:, None]
    x = x_d + (x0 - x_d) * decay
    omega = 1.1 * np.cos(5 * t)
    return t, x, x_d, omega


def test_import_dqlib_does_not_load_matplotlib():
    code = "import sys, dqlib; print('matplotlib' in sys.modules)"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == "False"


def test_saving_the_same_figure_twice_gives_the_same_bytes(out):
    t, x, x_d, omega = sample_run()
    paths = []
    for _ in range(2):
        fig = plotting.plot_components(t, x, x_d, omega)
        png = plotting.save_figure(fig, "fig1_test")
        paths.append((png.read_bytes(), png.with_suffix(".pdf").read_bytes()))
    assert png == out / "fig1_test.png"
    assert paths[0] == paths[1]
    assert b"CreationDate" not in paths[0][1]


@pytest.mark.parametrize("name", ["", "a b", "../x", "fig.png", None])
def test_bad_figure_names_are_rejected(out, name):
    t = sample_run()[0]
    fig = plotting.plot_error_norm(t, np.ones(t.size), np.ones(t.size))
    with pytest.raises(ValueError, match="figure name"):
        plotting.save_figure(fig, name)


def test_outputs_go_under_build_of_the_book(tmp_path, monkeypatch):
    monkeypatch.delenv("DQLIB_OUTPUT_DIR", raising=False)
    (tmp_path / "book").mkdir()
    (tmp_path / "_config.yml").write_text("title: t\n")
    monkeypatch.chdir(tmp_path / "book")
    assert plotting.output_dir() == tmp_path / "_build" / "outputs"


def test_show_writes_under_the_naming_scheme_and_returns_the_image(out):
    t = sample_run()[0]
    fig = plotting.plot_error_norm(t, np.ones(t.size), np.ones(t.size))
    image = plotting.show(fig, "05-fig3-error-norm")
    assert (out / "05-fig3-error-norm.png").read_bytes() == image.data
    for bad in ("fig3", "5-fig3", "05_fig3", "05-Fig3", "05-fig3-"):
        with pytest.raises(ValueError, match="NN-slug"):
            plotting.show(fig, bad)


def test_figure_uses_the_layouts_and_no_pyplot():
    fig, axes = plotting.figure(2, 3, kind="triple")
    assert axes.shape == (2, 3) and tuple(fig.get_size_inches()) == plotting.LAYOUTS["triple"]["figsize"]
    assert fig.subplotpars.left == plotting.LAYOUTS["triple"]["left"]
    with pytest.raises(ValueError, match="kind"):
        plotting.figure(kind="poster")
    code = "import sys, dqlib.plotting as p; p.figure(); print('matplotlib.pyplot' in sys.modules)"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == "False"


def test_fig1_right_column_keeps_its_y_tick_labels():
    t, x, x_d, omega = sample_run()
    fig = plotting.plot_components(t, x, x_d, omega)
    fig.canvas.draw()
    right = fig.axes[1::2]                   # axes are created row by row: odd ones are the right column
    assert all(any(label.get_visible() and label.get_text() for label in ax.get_yticklabels()) for ax in right)


def test_the_caption_styles_of_the_paper():
    s = plotting.STYLES
    assert (s["disturbance"]["color"], s["disturbance"]["linestyle"]) == ("green", "--")
    assert (s["desired"]["color"], s["desired"]["linestyle"]) == ("red", "-.")
    assert (s["measured"]["color"], s["measured"]["linestyle"]) == ("black", "-")
    assert (s["position_reference"]["color"], s["position_reference"]["linestyle"]) == ("black", "--")
    assert (s["position_measured"]["color"], s["position_measured"]["linestyle"]) == ("green", "-")
    assert s["baseline"]["color"] == "lightgreen"


def test_fig1_draws_the_styles_of_its_caption():
    t, x, x_d, omega = sample_run()
    fig = plotting.plot_components(t, x, x_d, omega, time_scale="log")
    assert len(fig.axes) == 8
    first = fig.axes[0]
    assert first.get_xscale() == "log"
    disturbance, desired, measured = first.get_lines()
    assert measured.get_color() == "black" and measured.get_linestyle() == "-"
    assert desired.get_color() == "red" and desired.get_linestyle() == "-."
    assert disturbance.get_color() == "green" and disturbance.get_linestyle() == "--"
    np.testing.assert_array_equal(measured.get_ydata(), x[1:, 0])   # t = 0 is off a log axis
    np.testing.assert_allclose(disturbance.get_ydata(), omega[1:] / 1.1, rtol=1e-15)  # unit amplitude


def test_fig2_fig3_fig4_build():
    t, x, x_d, omega = sample_run()
    p = x[:, 5:8]
    fig2 = plotting.plot_position(t, p, x_d[5:8], time_scale="linear")
    assert fig2.axes[0].get_lines()[1].get_color() == "green"
    fig3 = plotting.plot_error_norm(t, np.linalg.norm(x - x_d, axis=1) + 1e-6, omega)
    assert [ax.get_xscale() for ax in fig3.axes[:2]] == ["linear", "log"]
    fig4 = plotting.plot_effort(t, {"Corollary 1": np.ones(t.size), "baseline": 3 * np.ones(t.size)})
    colors = {line.get_label(): line.get_color() for line in fig4.axes[0].get_lines()}
    assert colors == {"Corollary 1": "black", "baseline": "lightgreen"}


def test_bad_inputs_raise_value_errors():
    t, x, x_d, omega = sample_run()
    with pytest.raises(ValueError, match="x must have shape"):
        plotting.plot_components(t, x[:, :7], x_d, omega)
    with pytest.raises(ValueError, match="strictly increasing"):
        plotting.plot_components(t[::-1], x, x_d, omega)
    with pytest.raises(ValueError, match="time_scale"):
        plotting.plot_components(t, x, x_d, omega, time_scale="loglog")
    with pytest.raises(ValueError, match="one style per"):
        plotting.plot_effort(t, {"a": np.ones(t.size)})
    with pytest.raises(ValueError, match="x contains non-finite"):
        plotting.plot_components(t, np.where(t[:, None] > 0.5, np.nan, x), x_d, omega)
    with pytest.raises(ValueError, match="x_d must have shape"):
        plotting.plot_components(t, x, x_d[:7], omega)
