"""Sphinx extension: titles with math show as math everywhere they appear.

* MathJax on every page, not only on pages with math: a page title with math (``The $H_\\infty$ designs``)
  appears in the navigation sidebar and in the previous/next links of every page, where it would otherwise be
  left as raw ``\\(H_\\infty\\)`` text. The "always" assets policy is Sphinx's own switch for this.
* ``{doc}`` and ``{ref}`` references without an explicit text take the target's title as plain text, which
  turns the math of such a title into its TeX source (``The H_\\infty designs``). Every title with math is
  remembered when its page is read; after references are resolved, the text of each such reference is replaced
  by a copy of the title, math nodes included, so MathJax typesets it.
"""

from docutils import nodes
from sphinx.util.nodes import clean_astext

REFERENCE_CLASSES = ("doc", "std-ref")


def remember_math_titles(app, doctree):
    titles = {clean_astext(t): t.deepcopy() for t in doctree.findall(nodes.title) if t.next_node(nodes.math)}
    if not hasattr(app.env, "book_math_titles"):
        app.env.book_math_titles = {}
    app.env.book_math_titles[app.env.docname] = titles


def purge(app, env, docname):
    getattr(env, "book_math_titles", {}).pop(docname, None)


def merge(app, env, docnames, other):
    env.book_math_titles = getattr(env, "book_math_titles", {})
    env.book_math_titles.update({d: t for d, t in getattr(other, "book_math_titles", {}).items() if d in docnames})


def typeset_reference_titles(app, doctree, docname):
    titles = {}
    for per_page in getattr(app.env, "book_math_titles", {}).values():
        titles.update(per_page)
    if not titles:
        return
    for inline in list(doctree.findall(nodes.inline)):
        if (isinstance(inline.parent, nodes.reference)
                and any(c in inline.get("classes", ()) for c in REFERENCE_CLASSES)):
            title = titles.get(inline.astext())
            if title is not None:
                inline.children = []
                inline.extend(child.deepcopy() for child in title.children)


def setup(app):
    app.set_html_assets_policy("always")
    app.connect("doctree-read", remember_math_titles)
    app.connect("env-purge-doc", purge)
    app.connect("env-merge-info", merge)
    app.connect("doctree-resolved", typeset_reference_titles)
    # env_version: the environment stores the titles, so a change here must re-read every page.
    return {"version": "1.1", "env_version": 1, "parallel_read_safe": True, "parallel_write_safe": True}
