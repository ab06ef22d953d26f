"""dqlib.output: where outputs go, the one atomic writer, deterministic figure files, round-off-proof numbers."""

import os

import numpy as np
import pytest

from dqlib import output


def test_output_dir_rules(tmp_path, monkeypatch):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path / "chosen"))
    assert output.output_dir() == tmp_path / "chosen" and (tmp_path / "chosen").is_dir()
    monkeypatch.delenv("DQLIB_OUTPUT_DIR")
    (tmp_path / "book").mkdir()
    (tmp_path / "_config.yml").write_text("title: t\n")
    monkeypatch.chdir(tmp_path / "book")
    assert output.output_dir() == tmp_path / "_build" / "outputs"   # never the committed figures/
    assert output.committed_dir() == tmp_path / "figures"
    elsewhere = tmp_path.parent / (tmp_path.name + "-elsewhere")
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert output.output_dir() == elsewhere / "dqlib-outputs"
    with pytest.raises(FileNotFoundError, match="_config.yml"):
        output.committed_dir()


def test_write_atomic_writes_text_and_bytes_with_open_permissions(tmp_path):
    path = output.write_atomic(tmp_path / "sub" / "a.txt", "α\n")
    assert path.read_bytes() == "α\n".encode()
    output.write_atomic(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    with pytest.raises(TypeError, match="str or bytes"):
        output.write_atomic(path, 3)
    assert os.listdir(path.parent) == ["a.txt"]


def test_write_atomic_cleans_up_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "a.txt"
    path.write_text("old")

    def broken(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(KeyboardInterrupt):
        output.write_atomic(path, "new")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_save_figure_is_deterministic_and_stamp_free(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path))
    files = []
    for _ in range(2):
        fig = Figure(figsize=(3, 2))
        fig.add_subplot().plot(np.linspace(0, 1, 50) ** 2)
        png = output.save_figure(fig, "fig_test")
        files.append((png.read_bytes(), png.with_suffix(".pdf").read_bytes()))
    assert png == tmp_path / "fig_test.png"
    assert files[0] == files[1]
    png_bytes, pdf_bytes = files[0]
    assert b"Software" not in png_bytes and b"matplotlib" not in png_bytes.lower()
    for stamp in (b"CreationDate", b"ModDate", b"Producer", b"Creator"):
        assert stamp not in pdf_bytes
    assert sorted(os.listdir(tmp_path)) == ["fig_test.pdf", "fig_test.png"]


@pytest.mark.parametrize("name", ["", "a b", "../x", "fig.png", None])
def test_bad_figure_names_are_rejected(tmp_path, monkeypatch, name):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path))
    with pytest.raises(ValueError, match="figure name"):
        output.save_figure(None, name)


def test_fmt_never_prints_a_negative_zero():
    assert output.fmt(-0.0) == output.fmt(-1e-17) == output.fmt(3e-13) == "0"
    assert output.fmt(np.array([1.0, -2e-18, 2.5]), 3) == "[1, 0, 2.5]"
    assert output.fmt(0.00130019, 3) == "0.0013"
    assert output.fmt(-0.5) == "-0.5"


def test_save_csv_round_trips_the_columns(tmp_path, monkeypatch):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path))
    t = np.linspace(0.0, 1.0, 5)
    x = np.column_stack([np.cos(t), np.sin(t)])
    path = output.save_csv("data_test", {"t": t, "x": x})
    lines = path.read_text().splitlines()
    assert lines[0] == "t,x[0],x[1]" and len(lines) == 6
    back = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.allclose(back, np.column_stack([t, x]), rtol=1e-11, atol=0)


@pytest.mark.parametrize("columns, match", [
    ({}, "non-empty"),
    ({"t": [0.0, 1.0], "y": [1.0]}, "one length"),
    ({"t": [0.0, np.nan]}, "non-finite"),
    ({"t": np.zeros((2, 2, 2))}, "1-D or 2-D"),
])
def test_save_csv_refuses_bad_columns(tmp_path, monkeypatch, columns, match):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path))
    with pytest.raises(ValueError, match=match):
        output.save_csv("data_test", columns)


def test_cached_computes_once_per_key_and_recovers_from_a_bad_file(tmp_path, monkeypatch):
    monkeypatch.setenv(output.OUTPUT_DIR_ENV, str(tmp_path / "out"))
    calls = []

    def compute():
        calls.append(1)
        return {"K": np.arange(4.0) / 3}

    first = output.cached("demo", (b"\x00\x01", 0.002), compute)
    again = output.cached("demo", (b"\x00\x01", 0.002), compute)
    assert len(calls) == 1 and np.array_equal(first["K"], again["K"])
    assert output.cache_dir() == tmp_path / "out-cache"          # beside the outputs, never among them
    assert not any((tmp_path / "out").iterdir())
    output.cached("demo", (b"\x00\x01", 0.003), compute)         # another key: computed
    assert len(calls) == 2
    for f in output.cache_dir().iterdir():
        f.write_bytes(b"not a pickle")
    assert np.array_equal(output.cached("demo", (b"\x00\x01", 0.002), compute)["K"], first["K"])
    assert len(calls) == 3
    with pytest.raises(ValueError, match="kind"):
        output.cached("../escape", 1, compute)


def test_theorem1_design_is_shared_between_processes_and_equal_to_a_fresh_solve(tmp_path):
    """A second process reads the first one's LMI solution: the same gain, without importing cvxpy."""
    import subprocess
    import sys
    from pathlib import Path

    script = ("import sys, numpy as np; from dqlib import experiment as ex; d = ex.theorem1_design(); "
              "sys.stdout.write(repr(d.K.tobytes().hex()) + ' ' + str('cvxpy' in sys.modules))")
    env = dict(os.environ, DQLIB_OUTPUT_DIR=str(tmp_path / "out"),
               PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    runs = [subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
            for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr[-2000:] + runs[1].stderr[-2000:]
    (k1, imported1), (k2, imported2) = (r.stdout.split() for r in runs)
    assert k1 == k2 and imported1 == "True" and imported2 == "False"
