"""The report's blocks, its number formats, and its Markdown and HTML.

A report is a list of blocks, each a tuple whose first item says what it
is: ``("h", level, text)``, ``("p", text)``, ``("list", items)``,
``("table", DataFrame)`` and ``("fig", path, caption)`` (the path relative
to the report's folder). :func:`heading`, :func:`paragraph`,
:func:`bullets`, :func:`table` and :func:`figure` make them;
:func:`to_markdown` and :func:`to_html` render a list of them. Table cells
and numbers in sentences are written by :func:`fmt` and :func:`pm`.
"""

from __future__ import annotations

import base64
import html
import math
import os

import numpy as np

# ------------------------------------------------------------ number formats


def fmt(v):
    """A table cell: integers and booleans as they are, floats to 4 digits.

    Examples
    --------
    >>> from sklearn_qann.study._render import fmt
    >>> fmt(0.012345678), fmt(3), fmt(float("nan")), fmt(True)
    ('0.01235', '3', '-', 'True')
    """
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "-" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def pm(mean, sd):
    """``"mean ± sd"``, each by :func:`fmt`."""
    return f"{fmt(mean)} ± {fmt(sd)}"


def count(n, noun):
    """``"1 trial"``, ``"3 trials"``."""
    return f"{n} {noun}" + ("" if n == 1 else "s")


# -------------------------------------------------------------------- blocks


def heading(level, text):
    """A heading block of ``level`` (1: the title)."""
    return ("h", level, text)


def paragraph(text):
    """A paragraph block."""
    return ("p", text)


def bullets(items):
    """A bulleted list block, one item per sentence."""
    return ("list", list(items))


def table(df):
    """A table block: a DataFrame, its cells written by :func:`fmt`."""
    return ("table", df)


def figure(path, caption):
    """A figure block: its path relative to the report, and its caption."""
    return ("fig", path, caption)


# ----------------------------------------------------------------- rendering


def to_markdown(blocks):
    """The blocks as one Markdown text, figures linked by their paths."""
    lines = []
    for kind, *content in blocks:
        if kind == "h":
            level, text = content
            lines += ["#" * level + " " + text, ""]
        elif kind == "p":
            lines += [content[0], ""]
        elif kind == "list":
            lines += [f"- {item}" for item in content[0]] + [""]
        elif kind == "table":
            df = content[0]
            lines.append("| " + " | ".join(map(str, df.columns)) + " |")
            lines.append("|" + "---|" * len(df.columns))
            for row in df.itertuples(index=False):
                lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
            lines.append("")
        elif kind == "fig":
            rel, caption = content
            lines += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    return "\n".join(lines)


_CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:90%}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}
img{max-width:100%}figcaption{font-style:italic;margin-bottom:2em}"""


def to_html(blocks, folder, title):
    """The blocks as one self-contained HTML page, figures embedded.

    Parameters
    ----------
    blocks : list of tuple
        The report's blocks.
    folder : str
        The folder the figures' paths are relative to.
    title : str
        The page's title.

    Returns
    -------
    page : str
    """
    parts = [
        "<!DOCTYPE html>",
        f'<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>',
        f"<style>{_CSS}</style></head><body>",
    ]
    for kind, *content in blocks:
        if kind == "h":
            level, text = content
            parts.append(f"<h{level}>{html.escape(text)}</h{level}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(content[0])}</p>")
        elif kind == "list":
            items = "".join(f"<li>{html.escape(i)}</li>" for i in content[0])
            parts.append(f"<ul>{items}</ul>")
        elif kind == "table":
            df = content[0].map(fmt) if hasattr(content[0], "map") else content[0]
            parts.append(df.to_html(index=False, border=0, escape=True))
        elif kind == "fig":
            rel, caption = content
            with open(os.path.join(folder, rel), "rb") as f:
                data = base64.b64encode(f.read()).decode("ascii")
            parts.append(
                f'<figure><img alt="{html.escape(caption)}" '
                f'src="data:image/png;base64,{data}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)
