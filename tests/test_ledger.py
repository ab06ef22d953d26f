"""The reproduction ledger: claims and their checks, the validated, atomic, locked store, the tables, and the
committed ``figures/claims.json``."""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dqlib import ledger

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = ROOT / "figures" / "claims.json"
REPORT = ROOT / "book" / "10_report.ipynb"

#: Claims the brief requires the ledger to cover (issue 6).
REQUIRED_IDS = {
    "V.x_init", "V.x_d", "V.gamma", "V.B", "V.ratio", "IV-B.cor1_norm_formula",
    "IV-B.sigma_hat", "V.effort_up_to_5", "V.fig1_component_convergence", "V.fig2_cartesian_convergence",
    "V.fig3_error_norm_decay", "V.all_designs_feasible", "V.alpha", "V.time_span",
}


def claim(**changes):
    base = dict(id="t.x", paper_section="V", quantity="a number", paper_value=1.0, our_value=1.0,
                tolerance=0.0, status="reproduced", model=None, alpha=None, note="", choice=None)
    base.update(changes)
    return base


def stored(**changes):
    """An entry as the file holds it (every field present)."""
    return ledger.Claim(**claim(**changes)).as_dict()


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
    for status in ("identity", "beyond the paper"):
        ledger.check_claim(claim(status=status, paper_value=None, tolerance=None, note="x"))
        with pytest.raises(ValueError, match="needs a note"):
            ledger.check_claim(claim(status=status, paper_value=None, tolerance=None))


def test_the_vocabulary_is_the_contracts():
    assert ledger.STATUSES == ("reproduced", "calibrated", "input", "identity", "depends on a modelling choice",
                               "differs", "not stated in the paper", "beyond the paper")
    assert ledger.MODELS == ("error", "robot", "robot-sampled", "linearised", "kinematics", None)
    assert ledger.FIELDS[-1] == "choice" and len(ledger.FIELDS) == 11
    assert ledger.AGREEING == ("reproduced", "calibrated", "input")


def test_calibrated_and_input_claims_must_agree_too():
    ledger.check_claim(claim(status="calibrated", paper_value=0.0013, our_value=0.0013, tolerance=1e-9,
                             note="alpha fitted so that the ratio is the paper's"))
    with pytest.raises(ValueError, match="marked calibrated but"):
        ledger.check_claim(claim(status="calibrated", our_value=2.0, note="fitted"))
    with pytest.raises(ValueError, match="needs a note"):
        ledger.check_claim(claim(status="input"))
    with pytest.raises(ValueError, match="needs a tolerance"):
        ledger.check_claim(claim(status="input", tolerance=None, note="the paper's gamma"))


def test_a_modelling_choice_must_be_named():
    entry = claim(status="depends on a modelling choice", our_value=1.5, note="c depends on the injection")
    with pytest.raises(ValueError, match="choice"):
        ledger.check_claim(entry)
    ledger.check_claim({**entry, "choice": "injection J+B"})
    with pytest.raises(ValueError, match="choice must be"):
        ledger.check_claim({**entry, "choice": " "})


def test_claim_is_a_frozen_record_with_defaults():
    c = ledger.Claim(id="V.x", paper_section="V", quantity="q", status="beyond the paper", note="ours")
    assert (c.paper_value, c.our_value, c.tolerance, c.model, c.alpha, c.choice) == (None,) * 6
    with pytest.raises(Exception):
        c.note = "changed"
    assert list(c.as_dict()) == list(ledger.FIELDS)
    ledger.check_claim(c)


@pytest.mark.parametrize("changes, message", [
    (dict(status="ok"), "status must be"),
    (dict(model="simulation"), "model must be"),
    (dict(alpha="2"), "alpha must be"),
    (dict(tolerance=-1.0), "tolerance must be"),
    (dict(tolerance=math.inf), "tolerance must be"),
    (dict(tolerance=math.nan), "tolerance must be"),
    (dict(alpha=math.nan), "alpha must be"),
    (dict(model="robot-sampled", status="nonsense"), "status must be"),
    (dict(tolerance=None), "needs a tolerance"),
    (dict(quantity=""), "quantity must be"),
])
def test_malformed_entries_are_rejected(changes, message):
    with pytest.raises(ValueError, match=message):
        ledger.check_claim(claim(**changes))


def test_missing_and_unknown_fields_are_rejected():
    entry = claim()
    del entry["status"]
    with pytest.raises(ValueError, match="missing fields"):
        ledger.check_claim(entry)
    with pytest.raises(ValueError, match="missing fields"):
        ledger.record_claims([entry], path="/nonexistent/never-written.json")
    with pytest.raises(ValueError, match="unknown fields"):
        ledger.check_claim(claim(source="nb"))


# --- record_claims / load_claims -----------------------------------------------------------------

def test_record_merges_by_id_sorts_and_rounds(tmp_path):
    path = tmp_path / "claims.json"
    ledger.record_claims([claim(id="b", our_value=np.float64(1.0) + 1e-12, tolerance=1e-9)], path=path)
    ledger.record_claims([claim(id="a", paper_value=[1.0, 2.0], our_value=np.array([1.0, 2.0]))], path=path)
    ledger.record_claims([ledger.Claim(**claim(id="b", our_value=np.float64(1.0), tolerance=np.float64(1e-9)))],
                         path=path)
    entries = ledger.load_claims(path)
    assert [c["id"] for c in entries] == ["a", "b"]
    assert entries[0]["our_value"] == [1.0, 2.0]
    assert entries[1]["our_value"] == 1.0
    assert list(entries[0]) == list(ledger.FIELDS)


def test_the_default_file_is_in_the_output_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("DQLIB_OUTPUT_DIR", str(tmp_path / "out"))
    ledger.record_claims([claim()])
    assert ledger.ledger_path() == tmp_path / "out" / "claims.json"
    assert [c["id"] for c in ledger.load_claims()] == ["t.x"]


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
    assert not list(tmp_path.glob(".claims.json.*.tmp"))   # no temporary file left behind
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask   # as open() would create it, not mkstemp's 0600


def test_a_bad_entry_writes_nothing(tmp_path):
    path = tmp_path / "claims.json"
    with pytest.raises(ValueError):
        ledger.record_claims([claim(id="ok"), claim(id="bad", status="differs")], path=path)
    assert not path.exists()


@pytest.mark.parametrize("changes, message", [
    (dict(our_value=math.nan, status="differs", note="x"), "finite numbers only"),
    (dict(our_value=[1.0, math.inf], paper_value=[1.0, 1.0], status="differs", note="x"), r"our_value\[1\] is inf"),
    (dict(paper_value=-math.inf, status="differs", note="x"), "finite numbers only"),
    (dict(tolerance=math.inf), "tolerance"),
    (dict(alpha=math.nan), "finite numbers only"),
    (dict(our_value={"a": 1}), "ledger values must be"),
])
def test_non_finite_numbers_are_refused_at_write_time(tmp_path, changes, message):
    path = tmp_path / "claims.json"
    with pytest.raises(ValueError, match=message):
        ledger.record_claims([claim(**changes)], path=path)
    assert not path.exists()


def test_duplicate_ids_are_refused(tmp_path):
    path = tmp_path / "claims.json"
    with pytest.raises(ValueError, match="duplicate claim ids: \\['a'\\]"):
        ledger.record_claims([claim(id="a"), claim(id="a", our_value=1.0)], path=path)
    assert not path.exists()


def write_raw(path, entries_text):
    path.write_text(entries_text, encoding="utf8")
    return path


@pytest.mark.parametrize("corrupt, message", [
    # what re-executing the report page used to launder: the file is refused, by load and by record
    (lambda e: [e, dict(e)], "duplicate claim ids"),
    (lambda e: [{**e, "our_value": "NaN-placeholder"}], None),     # replaced by a literal NaN below
    (lambda e: [{**e, "tolerance": "Infinity-placeholder"}], None),
    (lambda e: [{**e, "status": "reproduced!"}], "schema violation at 0/status"),
    (lambda e: [{**e, "model": "simulation"}], "schema violation at 0/model"),
    (lambda e: [{k: v for k, v in e.items() if k != "choice"}], "'choice' is a required property"),
    (lambda e: [{**e, "extra": 1}], "Additional properties"),
    (lambda e: [{**e, "note": None}], "schema violation at 0/note"),
    (lambda e: [{**e, "status": "differs", "note": ""}], "schema violation at 0/note"),
    (lambda e: [{**e, "status": "depends on a modelling choice", "note": "n"}], "schema violation at 0/choice"),
    (lambda e: [{**e, "our_value": [1.0, {"x": 1}]}], "schema violation at 0/our_value"),
    (lambda e: [{**e, "tolerance": -1}], "schema violation at 0/tolerance"),
    (lambda e: [{**e, "our_value": 2.0}], "exceeds the tolerance"),
    (lambda e: {"id": "t.x"}, "schema violation at \\(top level\\)"),
])
def test_an_untrustworthy_file_is_refused(tmp_path, corrupt, message):
    path = tmp_path / "claims.json"
    text = json.dumps(corrupt(stored()))
    text = text.replace('"NaN-placeholder"', "NaN").replace('"Infinity-placeholder"', "Infinity")
    write_raw(path, text)
    message = message or "strict JSON does not allow"
    with pytest.raises(ValueError, match=message):
        ledger.load_claims(path)
    with pytest.raises(ValueError, match=message):     # and nothing is merged over it
        ledger.record_claims([claim(id="new")], path=path)
    assert path.read_text(encoding="utf8") == text


def test_the_schema_alone_accepts_nan_which_is_why_validate_checks_numbers():
    import jsonschema

    entry = stored(our_value=math.nan, status="differs", note="x")
    jsonschema.validate([entry], ledger.claims.SCHEMA)          # JSON Schema's "number" includes NaN
    with pytest.raises(ValueError, match="finite numbers only"):
        ledger.validate([entry])


WRITER = textwrap.dedent("""
    import sys
    from dqlib import ledger
    path, first, count = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    for k in range(first, first + count):
        ledger.record_claims([dict(id=f"c{k:04d}", paper_section="V", quantity="q", paper_value=1.0,
                                   our_value=1.0, tolerance=0.0, status="reproduced")], path=path)
""")


def test_concurrent_writers_lose_nothing(tmp_path):
    path = tmp_path / "claims.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(100 * w), "25"], env=env)
               for w in range(4)]
    assert [w.wait(timeout=120) for w in writers] == [0] * 4
    ids = [c["id"] for c in ledger.load_claims(path)]
    assert len(ids) == 100 and len(set(ids)) == 100
    assert not list(tmp_path.glob(".claims.json.*.tmp"))


KILLED = textwrap.dedent("""
    import os, signal, sys
    from dqlib import output
    real_replace = os.replace
    def replace(src, dst):            # stop the writer between writing its temporary file and renaming it
        print("written", flush=True)
        signal.pause()
    os.replace = replace
    output.write_atomic(sys.argv[1], "new")
""")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_killed_writer_leaves_the_old_file_and_no_temporary_file(tmp_path, signum):
    path = tmp_path / "claims.json"
    path.write_text("old")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    writer = subprocess.Popen([sys.executable, "-c", KILLED, str(path)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    assert writer.stdout.readline().strip() == "written"
    assert len(list(tmp_path.glob(".claims.json.*.tmp"))) == 1     # the temporary file exists mid-write
    writer.send_signal(signum)
    writer.wait(timeout=30)
    assert writer.returncode != 0
    assert path.read_text() == "old"
    assert not list(tmp_path.glob(".claims.json.*.tmp")), "the killed writer left its temporary file"


def test_a_writer_killed_with_sigkill_is_cleaned_up_by_the_next(tmp_path):
    path = tmp_path / "claims.json"
    (tmp_path / ".claims.json.abc123.tmp").write_text("half a file")
    ledger.record_claims([claim()], path=path)
    assert not list(tmp_path.glob(".claims.json.*.tmp"))


def test_table_groups_by_section_in_paper_order_and_counts():
    entries = [claim(id="v", paper_section="V"), claim(id="ivb", paper_section="IV-B"),
               claim(id="d", paper_section="V", status="differs", note="a | b"),
               claim(id="c", paper_section="V", status="depends on a modelling choice", note="n",
                     choice="injection J+B")]
    text = ledger.claims_table(entries)
    assert text.index("Section IV-B") < text.index("Section V")
    assert "4. `v` (tolerance 0; model —; alpha —)" in text          # numbered across sections, in paper order
    assert "3. `d` (tolerance 0; model —; alpha —): a | b" in text   # notes follow the table, with details
    assert "2. `c` (tolerance 0; model —; alpha —; choice: injection J+B): n" in text
    assert text.rstrip().endswith(
        "**4 entries: 2 reproduced independently**; 0 calibrated, 0 input, 0 identity, "
        "1 depends on a modelling choice, 1 differs, 0 not stated in the paper, 0 beyond the paper.")
    assert list(ledger.status_counts(entries).values()) == [2, 0, 0, 0, 1, 1, 0, 0]


def test_notebook_channels_are_gone():
    assert not hasattr(ledger, "save_data") and not hasattr(ledger, "load_data")


# --- the committed ledger -----------------------------------------------------------------------

def committed_claims():
    if not CLAIMS.exists():
        pytest.fail(f"{CLAIMS} is missing: run `make figures` (it copies the ledger of a strict build)")
    return json.loads(CLAIMS.read_text())


def test_the_committed_ledger_is_valid():
    claims = ledger.load_claims(CLAIMS)     # schema, unique ids, finite numbers, each claim's check
    assert claims, "the ledger is empty"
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
