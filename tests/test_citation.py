"""CITATION.cff is valid Citation File Format 1.2.0 and agrees with the package metadata.

The schema is the CFF 1.2.0 JSON Schema shipped inside the PyPI package ``cffconvert==2.0.0``
(``cffconvert/schemas/1.2.0/schema.json``), validated with the project's own pinned ``jsonschema`` (4.x).
cffconvert itself is not imported: version 2.0.0 pins ``jsonschema<4``, which conflicts with our pin, so it is
installed with ``--no-deps`` (requirements-nodeps.txt) and only its data file is read. The file is located
through the import system without executing the package, so the test needs nothing from the network.
"""

import datetime
import importlib.util
import json
import tomllib
from pathlib import Path

import jsonschema
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


def cff_schema():
    spec = importlib.util.find_spec("cffconvert")
    if spec is None or not spec.submodule_search_locations:
        pytest.fail("cffconvert is not installed: pip install --no-deps -r requirements-nodeps.txt")
    path = Path(list(spec.submodule_search_locations)[0]) / "schemas" / "1.2.0" / "schema.json"
    return json.loads(path.read_text(encoding="utf8"))


def as_json(value):
    """YAML dates become the ISO strings CFF expects (PyYAML turns ``2013-05-06`` into a date object)."""
    if isinstance(value, dict):
        return {k: as_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [as_json(v) for v in value]
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    return value


def citation():
    return as_json(yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf8")))


def test_citation_cff_is_valid_cff_1_2_0():
    schema = cff_schema()
    jsonschema.Draft7Validator.check_schema(schema)
    jsonschema.Draft7Validator(schema, format_checker=jsonschema.FormatChecker()).validate(citation())


def test_the_schema_rejects_a_broken_file():
    """The validation can fail: a missing title and a wrong license identifier are both reported."""
    broken = citation()
    del broken["title"]
    broken["license"] = "Not-A-License"
    errors = list(jsonschema.Draft7Validator(cff_schema()).iter_errors(broken))
    assert len(errors) >= 2


def test_citation_agrees_with_the_package_and_cites_the_paper():
    cff = citation()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf8"))["project"]
    assert cff["version"] == project["version"]
    assert project["license"] in cff["license"] and "CC-BY-4.0" in cff["license"]
    (paper,) = [r for r in cff["references"] if "dual quaternion representation" in r["title"]]
    assert paper["year"] == 2013 and [a["family-names"] for a in paper["authors"]] == [
        "Figueredo", "Adorno", "Ishihara", "Borges"]
    license_text = (ROOT / "LICENSE").read_text(encoding="utf8")
    assert "MIT License" in license_text and "CC-BY-4.0" in license_text
