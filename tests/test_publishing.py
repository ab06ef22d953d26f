"""Publishing: the buttons the build shows, and a page that runs outside the repository.

* The issues and edit buttons appear only with a real repository URL (tools/book_config.py); with the
  placeholder they stay off, and there is never a Colab button (dqlib is not on PyPI, so a notebook opened on
  Colab could not import it).
* A notebook copied to a directory with no ``_config.yml`` above it (as a Binder user's download, or a reader
  working elsewhere) runs top to bottom: dqlib's outputs then go to ``./dqlib-outputs`` (the contract's
  fallback in ``dqlib.output.output_dir``). ``DQLIB_OUTPUT_DIR`` is left unset on purpose.
"""

import os
import shutil
import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import book_config  # noqa: E402


def test_issue_and_edit_buttons_only_with_a_real_url():
    placeholder = book_config.derived_config()
    assert book_config.PLACEHOLDER_MARK in placeholder["repository"]["url"]
    assert not placeholder["html"]["use_issues_button"] and not placeholder["html"]["use_edit_page_button"]
    real = book_config.derived_config(repository_url="https://github.com/someone/companion/")
    assert real["repository"]["url"] == "https://github.com/someone/companion"
    assert real["html"]["use_issues_button"] and real["html"]["use_edit_page_button"]


def test_binder_is_the_only_launch_button_and_ignored_parse_keys_are_gone():
    config = book_config.derived_config()
    assert set(config["launch_buttons"]) == {"notebook_interface", "binderhub_url", "thebe"}
    # Jupyter Book 1.0.4 copies only these keys from `parse:`; anything else would be silently dropped.
    assert set(config["parse"]) <= {"myst_enable_extensions", "myst_url_schemes", "myst_substitutions"}
    sphinx_config = config["sphinx"]["config"]
    assert sphinx_config["myst_heading_anchors"] == 3 and sphinx_config["myst_dmath_double_inline"] is True
    assert "sphinx.ext.viewcode" in config["sphinx"]["extra_extensions"]


def test_a_page_runs_from_a_directory_without_config(tmp_path, monkeypatch):
    for variable in ("DQLIB_OUTPUT_DIR", "DQLIB_FIGURES"):
        monkeypatch.delenv(variable, raising=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    assert not [p for p in (tmp_path, *tmp_path.parents) if (p / "_config.yml").is_file()]
    page = tmp_path / "02_robot.ipynb"
    shutil.copy(ROOT / "book" / "02_robot.ipynb", page)
    nb = nbformat.read(page, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = tmp_path / "dqlib-outputs"
    assert outputs.is_dir() and any(outputs.iterdir())
