"""Every public function, class and method of dqlib documents every parameter of its signature, and
documents no parameter it does not have (as python-control's ``control/tests/docstrings_test.py``).

Docstrings are parsed with Sphinx's own NumPy-style parser (``sphinx.ext.napoleon``, already pinned with
Sphinx), which understands ``a, b : type`` entries: no extra dependency is needed.

Known gaps are listed in ``ALLOWED_GAPS`` by module.  An entry that is no longer needed fails the test, so
the list only shrinks.
"""

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest
from sphinx.ext.napoleon import Config
from sphinx.ext.napoleon.docstring import NumpyDocstring

import dqlib

_CONFIG = Config(napoleon_use_param=True, napoleon_use_rtype=True)
#: Private modules whose names are nevertheless shared API (the checkers of the contract).
SHARED_PRIVATE = {"dqlib._validation"}

#: "module.qualname" -> the parameters allowed to be undocumented (known gaps, to be documented).
ALLOWED_GAPS = {
    # dqlib/controllers.py and dqlib/simulation.py
    "dqlib.controllers.BaselineController.error": {"x_d", "x_m"},
    "dqlib.controllers.BaselineController.law_matrices": {"x_d"},
    "dqlib.controllers.HInfController.error": {"x_d", "x_m"},
    "dqlib.controllers.HInfController.law_matrices": {"x_d"},
    "dqlib.simulation.error_model_exact": {"Bw", "K", "amplitude", "e0", "frequency", "t"},
    "dqlib.simulation.simulate_error_model": {"atol", "rtol"},
    "dqlib.simulation.Trajectory": {"e", "omega", "x", ""},   # "t : ...;  e : ..." on one line: not numpydoc
}


def _modules():
    # With the "dqlib." prefix walk_packages imports subpackages under their real names and so descends into
    # them (dqlib.ledger.claims, ...); without it the subpackages' modules were silently never checked.
    names = ["dqlib"] + [m.name for m in pkgutil.walk_packages(dqlib.__path__, prefix="dqlib.") if
                         not any(part.startswith("_") for part in m.name.split(".")) or m.name in SHARED_PRIVATE]
    return [importlib.import_module(name) for name in names]


def _public_callables():
    seen = {}
    for module in _modules():
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                seen[f"{module.__name__}.{name}"] = (obj, obj)
            elif inspect.isclass(obj):
                seen[f"{module.__name__}.{name}"] = (obj.__init__, obj)      # __init__ documented on the class
                for attr, member in vars(obj).items():
                    if inspect.isfunction(member) and (not attr.startswith("_") or attr == "__call__"):
                        seen[f"{module.__name__}.{name}.{attr}"] = (member, member)
    return seen


def _signature_params(func):
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")
            and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _var_params(func):
    # *args / **kwargs: may be documented, need not be
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return set()
    return {p.name for p in sig.parameters.values() if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}


def _documented_params(doc_owner):
    doc = inspect.getdoc(doc_owner) or ""
    text = str(NumpyDocstring(doc, _CONFIG))
    names = set()
    entries = re.findall(r"^:param ([^:]+):", text, re.M)
    if dataclasses.is_dataclass(doc_owner):
        # a dataclass's constructor parameters are its fields, documented under "Attributes"
        entries += re.findall(r"^\.\. attribute:: (\S+)", text, re.M)
    for entry in entries:
        for name in entry.split(","):
            names.add(name.replace("\\", "").strip().lstrip("*").strip())   # napoleon writes \*args
    return names


def _gaps():
    gaps = {}
    for qualname, (func, doc_owner) in _public_callables().items():
        if func is object.__init__:
            continue
        params = _signature_params(func)
        documented = _documented_params(doc_owner)
        missing = {p for p in params if p not in documented}
        extra = {d for d in documented if d not in params and d not in _var_params(func)}
        if qualname.count(".") >= 2 and inspect.isclass(doc_owner) and not params:
            extra = set()
        if missing or extra:
            gaps[qualname] = (missing, extra)
    return gaps


GAPS = _gaps()


def test_the_parser_sees_parameters():
    assert _documented_params(dqlib.mul) == {"a", "b"}
    assert _documented_params(dqlib.SerialManipulator) == {"dh", "convention", "base", "effector", "name"}


def test_every_public_parameter_is_documented():
    problems = []
    for qualname, (missing, extra) in sorted(GAPS.items()):
        allowed = ALLOWED_GAPS.get(qualname, set())
        if missing - allowed:
            problems.append(f"{qualname}: undocumented parameter(s) {sorted(missing - allowed)}")
        if extra - allowed:
            problems.append(f"{qualname}: documents parameter(s) not in its signature {sorted(extra - allowed)}")
    assert not problems, "\n".join(problems)


def test_the_allow_list_only_shrinks():
    def current(q):
        missing, extra = GAPS.get(q, (set(), set()))
        return missing | extra

    stale = [f"{q}: {sorted(allowed - current(q))} now documented (or gone)"
             for q, allowed in sorted(ALLOWED_GAPS.items()) if allowed - current(q)]
    assert not stale, "remove from ALLOWED_GAPS:\n" + "\n".join(stale)


@pytest.mark.parametrize("module", ["dqlib.algebra", "dqlib.kinematics", "dqlib.robots", "dqlib.error",
                                    "dqlib.designs", "dqlib.metrics", "dqlib._validation"])
def test_valid_modules_have_no_allowed_gaps(module):
    assert not [q for q in ALLOWED_GAPS if q.startswith(module + ".")]
