"""Sphinx extension: resolve Python cross-references of dqlib's docstrings to what they name in code.

The book builds with ``-n`` (nitpicky), so every unresolved reference fails the build. A docstring may name
an object by a name the Python domain does not index: a re-export (``dqlib.normalize`` is
``dqlib.algebra.normalize``), a constant imported from another module (``UNIT_TOLERANCE`` in
``dqlib.algebra`` is ``dqlib._validation.UNIT_TOLERANCE``), or a constant without a doc comment. For such a
reference this extension imports the name from the module whose docstring holds it; if it exists in code,
the reference links to the documented object that *is* it, or else is shown as code without a link. A name
that does not exist in code is left alone, so Sphinx still reports it and the strict build still fails.
"""

import importlib

from docutils import nodes


def _lookup(modname, target):
    """The Python object ``target`` names, seen from module ``modname``; ``(False, None)`` if none."""
    candidates = []
    if modname:
        candidates.append((modname, target))
    parts = target.split(".")
    for i in range(len(parts) - 1, 0, -1):
        candidates.append((".".join(parts[:i]), ".".join(parts[i:])))
    for module_name, attr_path in candidates:
        try:
            obj = importlib.import_module(module_name)
        except Exception:
            continue
        try:
            for attr in attr_path.split("."):
                obj = getattr(obj, attr)
        except AttributeError:
            continue
        return True, obj
    return False, None


def _documented_name(env, obj, short_name):
    """The full name of a documented Python object that is ``obj`` (same identity), if any."""
    domain = env.get_domain("py")
    for fullname, entry in domain.objects.items():
        if fullname.rsplit(".", 1)[-1] != short_name:
            continue
        found, candidate = _lookup(None, fullname)
        if found and candidate is obj:
            return fullname, entry
    return None, None


def _resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    modname = node.get("py:module")
    if not (target.startswith("dqlib") or (modname or "").startswith("dqlib")):
        return None
    found, obj = _lookup(modname, target)
    if not found:
        return None  # really missing: let Sphinx warn
    fullname, entry = _documented_name(env, obj, target.rsplit(".", 1)[-1])
    if fullname is not None:
        from sphinx.util.nodes import make_refnode

        return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, fullname)
    return nodes.literal(text=contnode.astext())


def setup(app):
    app.connect("missing-reference", _resolve)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
