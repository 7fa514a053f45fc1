"""The study's report: its sections rendered into report.md and report.html."""

from __future__ import annotations

import os

from ._render import to_html, to_markdown
from ._sections import report_blocks
from ._store import write_atomic

#: The HTML page's title.
TITLE = "sklearn-qann study"


def write_report(out, results):
    """Write ``report.md`` and the self-contained ``report.html`` into ``out``.

    Parameters
    ----------
    out : str
        The study's folder (its figures are in ``out/figures``).
    results : StudyResults
        What the report says.

    Returns
    -------
    path : str
        The path of report.md.
    """
    blocks = report_blocks(results)
    path = os.path.join(out, "report.md")
    write_atomic(path, to_markdown(blocks))
    write_atomic(os.path.join(out, "report.html"), to_html(blocks, out, TITLE))
    return path
