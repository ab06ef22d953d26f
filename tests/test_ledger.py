"""The reproduction ledger: the module's checks, and the committed ``figures/claims.json``."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from dqlib import ledger

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = ROOT / "figures" / "claims.json"
REPORT = ROOT / "book" / "10_report.ipynb"

#: Claims the brief requires the ledger to cover (issue 6).
REQUIRED_IDS = {
    "V.x_init", "V.x_d", "V.gamma", "V.B", "V.ratio", "V.ratio_below_gamma", "IV-B.cor1_norm_formula",
    "IV-B.sigma_hat", "V.effort_up_to_5", "V.fig1_component_convergence", "V.fig2_cartesian_convergence",
    "V.fig3_error_norm_decay", "V.all_designs_feasible", "V.alpha", "V.time_span",
}


def claim(**changes):
    base = dict(id="t.x", paper_section="V", quantity="a number", paper_value=1.0, our_value=1.0,
                tolerance=0.0, status="reproduced", model=None, alpha=None, note="")
    base.update(changes)
    return base


# --- check_claim -------------------------------------------------------------------------------

def test_reproduced_within_tolerance_passes_and_outside_fails():
    ledger.check_claim(claim(paper_value=0.0013, our_value=0.00131, tolerance=2e-5))
    with pytest.raises(ValueError, match="exceeds the tolerance"):
        ledger.check_claim(claim(paper_value=0.0013, our_value=0.0014, tolerance=2e-5))


def test_lists_are_compared_entry_by_entry():
    ledger.check_claim(claim(paper_value=[0.1, 0.2], our_value=[0.1004, 0.1996], tolerance=5e-4))
    with pytest.raises(ValueError, match="exceeds"):
        ledger.check_claim(claim(paper_value=[0.1, 0.2], our_value=[0.1, 0.21], tolerance=5e-4))
    with pytest.raises(ValueError, match="exceeds"):   # a length mismatch is never reproduced
        ledger.check_claim(claim(paper_value=[1] * 7, our_value=[1] * 8, tolerance=0.0))


def test_bounds_are_checked_with_their_operator():
    ledger.check_claim(claim(paper_value="< 0.002", our_value=0.0013, tolerance=0.0))
    ledger.check_claim(claim(paper_value="<= 0.002", our_value=0.002, tolerance=0.0))
    ledger.check_claim(claim(paper_value="≥ 1", our_value=1.5, tolerance=0.0))
    with pytest.raises(ValueError, match="exceeds"):     # touching a strict bound is outside it
        ledger.check_claim(claim(paper_value="< 0.002", our_value=0.002, tolerance=0.0))
    with pytest.raises(ValueError, match="exceeds"):
        ledger.check_claim(claim(paper_value="> 1", our_value=0.5, tolerance=0.1))
    assert ledger.parse_bound("< 2e-3") == ("<", 0.002)
    assert ledger.parse_bound("up to 5") is None


def test_equal_non_numbers_are_reproduced():
    ledger.check_claim(claim(paper_value=[True, True, True], our_value=[True, True, True]))
    with pytest.raises(ValueError):
        ledger.check_claim(claim(paper_value=True, our_value=False))


def test_other_statuses_need_a_note():
    with pytest.raises(ValueError, match="needs a note"):
        ledger.check_claim(claim(status="differs", our_value=3.0, note="  "))
    ledger.check_claim(claim(status="differs", our_value=3.0, note="because"))
    ledger.check_claim(claim(status="not stated in the paper", paper_value=None, tolerance=None, note="x"))


@pytest.mark.parametrize("changes, message", [
    (dict(status="ok"), "status must be"),
    (dict(model="simulation"), "model must be"),
    (dict(alpha="2"), "alpha must be"),
    (dict(tolerance=-1.0), "tolerance must be"),
    (dict(tolerance=None), "needs a tolerance"),
    (dict(quantity=""), "quantity must be"),
])
def test_malformed_entries_are_rejected(changes, message):
    with pytest.raises(ValueError, match=message):
        ledger.check_claim(claim(**changes))


def test_missing_and_unknown_fields_are_rejected():
    entry = claim()
    del entry["note"]
    with pytest.raises(ValueError, match="missing fields"):
        ledger.check_claim(entry)
    with pytest.raises(ValueError, match="missing fields"):   # record_claims must not fill them in
        ledger.record_claims([entry], path="/nonexistent/never-written.json")
    with pytest.raises(ValueError, match="unknown fields"):
        ledger.check_claim(claim(source="nb"))


# --- record_claims / load_claims -----------------------------------------------------------------

def test_record_merges_by_id_sorts_and_rounds(tmp_path):
    path = tmp_path / "claims.json"
    ledger.record_claims([claim(id="b", our_value=np.float64(1.0) + 1e-12, tolerance=1e-9)], path=path)
    ledger.record_claims([claim(id="a", paper_value=[1.0, 2.0], our_value=np.array([1.0, 2.0]))], path=path)
    ledger.record_claims([claim(id="b", our_value=np.float64(1.0), tolerance=np.float64(1e-9))], path=path)
    stored = ledger.load_claims(path)
    assert [c["id"] for c in stored] == ["a", "b"]
    assert stored[0]["our_value"] == [1.0, 2.0]
    assert stored[1]["our_value"] == 1.0
    assert list(stored[0]) == list(ledger.FIELDS)


def test_round_off_is_stored_as_zero_and_lists_stay_on_one_line(tmp_path):
    path = tmp_path / "claims.json"
    ledger.record_claims([claim(paper_value=[0.0, 1.0], our_value=np.array([-1.7e-16, 1.0 + 1e-9]),
                                tolerance=1e-6)], path=path)
    assert ledger.load_claims(path)[0]["our_value"] == [0.0, 1.0]
    assert '"our_value": [0.0, 1.0],' in path.read_text()


def test_rerunning_with_the_same_claims_leaves_the_file_unchanged(tmp_path):
    path = tmp_path / "claims.json"
    entries = [claim(id="a", our_value=1.0000000001, tolerance=1e-6), claim(id="z")]
    ledger.record_claims(entries, path=path)
    first = path.read_bytes()
    ledger.record_claims(entries[::-1], path=path)
    assert path.read_bytes() == first
    assert not list(tmp_path.glob(".claims-*"))   # no temporary file left behind
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask   # as open() would create it, not mkstemp's 0600


def test_a_bad_entry_writes_nothing(tmp_path):
    path = tmp_path / "claims.json"
    with pytest.raises(ValueError):
        ledger.record_claims([claim(id="ok"), claim(id="bad", status="differs")], path=path)
    assert not path.exists()
    with pytest.raises(ValueError, match="duplicate"):
        ledger.record_claims([claim(id="a"), claim(id="a")], path=path)


def test_table_groups_by_section_in_paper_order_and_counts():
    entries = [claim(id="v", paper_section="V"), claim(id="ivb", paper_section="IV-B"),
               claim(id="d", paper_section="V", status="differs", note="a | b")]
    text = ledger.claims_table(entries)
    assert text.index("Section IV-B") < text.index("Section V")
    assert "3. `v` (tolerance 0; model —; alpha —)" in text          # numbered across sections, in paper order
    assert "2. `d` (tolerance 0; model —; alpha —): a | b" in text   # notes follow the table, with details
    assert "3 entries:** 2 reproduced, 1 differs, 0 not stated in the paper." in text


# --- the committed ledger -----------------------------------------------------------------------

def committed_claims():
    if not CLAIMS.exists():
        pytest.fail(f"{CLAIMS} is missing: execute the book's notebooks (they write it)")
    return json.loads(CLAIMS.read_text())


def test_every_committed_claim_is_reproduced_or_explains_itself():
    claims = committed_claims()
    assert claims, "the ledger is empty"
    for entry in claims:
        ledger.check_claim(entry)
    assert [c["id"] for c in claims] == sorted(c["id"] for c in claims)


def test_the_ledger_covers_the_required_claims():
    ids = {c["id"] for c in committed_claims()}
    assert REQUIRED_IDS <= ids, f"missing from the ledger: {sorted(REQUIRED_IDS - ids)}"


def _report_markdown():
    notebook = json.loads(REPORT.read_text())
    shown = []
    for cell in notebook["cells"]:
        if cell["cell_type"] != "code" or "ledger-table" not in cell["metadata"].get("tags", []):
            continue
        for output in cell.get("outputs", []):
            text = output.get("data", {}).get("text/markdown")
            if text is not None:
                shown.append("".join(text))
    return shown


def test_the_report_page_shows_the_current_ledger():
    shown = _report_markdown()
    assert len(shown) == 1, "10_report.ipynb must have one cell tagged 'ledger-table' with a Markdown output"
    assert shown[0] == ledger.claims_table(committed_claims()), (
        "the stored output of 10_report.ipynb is not the current figures/claims.json: re-execute it")


def test_saved_data_round_trips_and_is_deterministic(tmp_path):
    data = {"t": np.linspace(0, 1, 5), "peak": np.float64(3.14159265358979), "alpha": 2.37}
    path = ledger.save_data("run", data, directory=tmp_path)
    first = path.read_bytes()
    ledger.save_data("run", dict(reversed(list(data.items()))), directory=tmp_path)
    assert path.read_bytes() == first
    loaded = ledger.load_data("run", directory=tmp_path)
    assert loaded == {"alpha": 2.37, "peak": 3.14159, "t": [0.0, 0.25, 0.5, 0.75, 1.0]}
    with pytest.raises(FileNotFoundError, match="execute the notebook"):
        ledger.load_data("absent", directory=tmp_path)
    with pytest.raises(ValueError, match="data name"):
        ledger.save_data("../x", data, directory=tmp_path)
