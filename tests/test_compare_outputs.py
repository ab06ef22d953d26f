"""tools/compare_outputs.py (make test-outputs, make figures): figures by what they show, the ledger by value."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import compare_outputs  # noqa: E402

from dqlib import ledger, output  # noqa: E402


def draw(directory, monkeypatch, scale=1.0, shift=0.0, name="fig"):
    from matplotlib.figure import Figure

    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(directory))
    t = np.linspace(0, 10, 400)
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.plot(t, scale * np.exp(-t) * np.cos(5 * t) + shift)
    ax.set_xlabel("t [s]")
    return output.save_figure(fig, name)


def claims(directory, monkeypatch, value=0.00130019):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(directory))
    ledger.record_claims([dict(id="V.ratio", paper_section="V", quantity="ratio", paper_value=0.0013,
                               our_value=value, tolerance=1e-5, status="calibrated", note="fitted")])


def test_round_off_in_the_data_does_not_change_a_figure_or_the_ledger(tmp_path, monkeypatch):
    draw(tmp_path / "committed", monkeypatch)
    claims(tmp_path / "committed", monkeypatch)
    draw(tmp_path / "fresh", monkeypatch, scale=1 + 1e-12)          # another CPU's round-off
    claims(tmp_path / "fresh", monkeypatch, value=0.00130019 * (1 + 1e-12))
    found, fresh = compare_outputs.compare(tmp_path / "fresh", tmp_path / "committed")
    assert found == [] and sorted(fresh) == ["claims.json", "fig.pdf", "fig.png"]


def test_a_visible_change_fails(tmp_path, monkeypatch):
    draw(tmp_path / "committed", monkeypatch)
    draw(tmp_path / "fresh", monkeypatch, shift=0.1)               # the curve moved by 10 % of its range
    found, _ = compare_outputs.compare(tmp_path / "fresh", tmp_path / "committed")
    assert len(found) == 1 and found[0].startswith("fig.png: RMS") and "> 2.0" in found[0]
    # and the diff picture compare_images leaves beside it is not an output
    assert "fig-failed-diff.png" not in compare_outputs._files(tmp_path / "fresh")


def test_ledger_values_compare_to_their_sixth_significant_digit(tmp_path, monkeypatch):
    claims(tmp_path / "committed", monkeypatch, value=0.00130019)
    claims(tmp_path / "fresh", monkeypatch, value=0.00130020)       # one unit in the 6th digit: a rounding flip
    assert compare_outputs.compare_ledgers(tmp_path / "fresh" / "claims.json",
                                           tmp_path / "committed" / "claims.json") == []
    claims(tmp_path / "fresh", monkeypatch, value=0.00130090)
    found = compare_outputs.compare_ledgers(tmp_path / "fresh" / "claims.json",
                                            tmp_path / "committed" / "claims.json")
    assert found == ["claims.json: V.ratio.our_value: committed 0.00130019, fresh 0.0013009"]


@pytest.mark.parametrize("a, b, same", [
    (1.0, 1.0 + 5e-6, True), (1.0, 1.0 + 5e-5, False), (0.0, 5e-12, True), ("x", "x", True), ("x", "y", False),
    ([1.0, 2.0], [1.0, 2.0 + 1e-9], True), ([1.0], [1.0, 2.0], False), (True, 1, False), (None, 0.0, False),
])
def test_same_value(a, b, same):
    assert compare_outputs.same_value(a, b) is same


def test_missing_and_extra_outputs_are_reported_and_refresh_makes_them_equal(tmp_path, monkeypatch):
    draw(tmp_path / "committed", monkeypatch, name="old")
    draw(tmp_path / "fresh", monkeypatch, name="new")
    claims(tmp_path / "fresh", monkeypatch)
    found, _ = compare_outputs.compare(tmp_path / "fresh", tmp_path / "committed")
    assert "old.png: committed but not produced by the build" in found
    assert "new.png: produced but not committed (run `make figures`)" in found
    compare_outputs.refresh(tmp_path / "fresh", tmp_path / "committed")
    assert sorted(p.name for p in (tmp_path / "committed").iterdir()) == ["claims.json", "new.pdf", "new.png"]
    assert compare_outputs.compare(tmp_path / "fresh", tmp_path / "committed")[0] == []
    assert json.loads((tmp_path / "committed" / "claims.json").read_text())[0]["id"] == "V.ratio"
