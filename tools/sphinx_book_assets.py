"""Sphinx extension: load the page assets (MathJax above all) on every page, not only on pages with math.

Sphinx adds MathJax only to pages whose own body has math. But a page title with math (``The $H_\\infty$
designs``) appears in the navigation sidebar and in the previous/next links of every page, where it would be
left as raw ``\\(H_\\infty\\)`` text. The "always" policy is Sphinx's own switch for this.
"""


def setup(app):
    app.set_html_assets_policy("always")
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
