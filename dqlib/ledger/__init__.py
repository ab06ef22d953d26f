"""The reproduction ledger: every quantitative claim of the paper beside ours, and how ours was obtained.

Notebooks record the claims they check with :func:`record_claims` (into ``<output_dir>/claims.json``, see
:mod:`dqlib.output`); the report page renders the committed copy (``figures/claims.json``, refreshed by
``make figures``) with :func:`claims_table`.  No other page reads the ledger: values a page needs come from
:mod:`dqlib.experiment`, not from another page's output.

* :mod:`dqlib.ledger.claims` -- the :class:`Claim` record, its vocabulary (read from the shipped JSON Schema
  ``claims.schema.json``) and :func:`check_claim`;
* :mod:`dqlib.ledger.store` -- the file: validated, strict, atomic and locked;
* :mod:`dqlib.ledger.tables` -- Markdown for the report page.
"""

from .claims import AGREEING, FIELDS, MODELS, STATUSES, Claim, as_claim, check_claim, parse_bound
from .store import ledger_path, load_claims, record_claims, validate
from .tables import claims_table, format_value, markdown_table, status_counts

__all__ = ["Claim", "FIELDS", "STATUSES", "AGREEING", "MODELS", "as_claim", "check_claim", "parse_bound",
           "ledger_path", "load_claims", "record_claims", "validate",
           "claims_table", "format_value", "markdown_table", "status_counts"]
