"""The report's blocks, number formats, Markdown and HTML."""

import base64

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study._render import (
    bullets,
    count,
    figure,
    fmt,
    heading,
    paragraph,
    pm,
    table,
    to_html,
    to_markdown,
)


@pytest.mark.parametrize(
    "value, text",
    [
        (0.012345678, "0.01235"),
        (12345.678, "1.235e+04"),
        (np.float32(0.5), "0.5"),
        (float("nan"), "-"),
        (3, "3"),
        (np.int64(7), "7"),
        (True, "True"),
        (np.bool_(False), "False"),
        ("as is", "as is"),
    ],
)
def test_fmt_writes_each_kind_of_cell(value, text):
    assert fmt(value) == text


def test_pm_and_count():
    assert pm(0.123456, float("nan")) == "0.1235 ± -"
    assert count(1, "trial") == "1 trial" and count(0, "trial") == "0 trials"


def test_blocks_are_the_renderers_tuples():
    df = pd.DataFrame({"a": [1]})
    assert heading(2, "T") == ("h", 2, "T")
    assert paragraph("x") == ("p", "x")
    assert bullets(iter(["a", "b"])) == ("list", ["a", "b"])
    assert table(df)[0] == "table" and table(df)[1] is df
    assert figure("figures/f.png", "cap") == ("fig", "figures/f.png", "cap")


def _blocks():
    return [
        heading(1, "Title"),
        paragraph("Some <text> & more."),
        bullets(["one", "two"]),
        table(pd.DataFrame({"x": [0.123456, float("nan")], "n": [1, 2]})),
        figure("figures/f.png", "A <figure>"),
    ]


def test_markdown_renders_every_block_in_order():
    md = to_markdown(_blocks())
    assert md.splitlines() == [
        "# Title",
        "",
        "Some <text> & more.",
        "",
        "- one",
        "- two",
        "",
        "| x | n |",
        "|---|---|",
        "| 0.1235 | 1 |",
        "| - | 2 |",
        "",
        "![A <figure>](figures/f.png)",
        "",
        "*A <figure>*",
    ]


def test_html_escapes_text_and_embeds_the_figures(tmp_path):
    (tmp_path / "figures").mkdir()
    png = b"\x89PNG fake bytes"
    (tmp_path / "figures" / "f.png").write_bytes(png)
    page = to_html(_blocks(), str(tmp_path), "A & B")
    assert page.startswith("<!DOCTYPE html>")
    assert "<title>A &amp; B</title>" in page
    assert "<h1>Title</h1>" in page and "<p>Some &lt;text&gt; &amp; more.</p>" in page
    assert "<ul><li>one</li><li>two</li></ul>" in page
    assert "<td>0.1235</td>" in page and "<td>-</td>" in page
    data = base64.b64encode(png).decode("ascii")
    assert f'src="data:image/png;base64,{data}"' in page
    assert "<figcaption>A &lt;figure&gt;</figcaption>" in page
    assert "figures/f.png" not in page  # self-contained
    assert page.endswith("</body></html>")


def test_html_needs_the_figure_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="f.png"):
        to_html([figure("figures/f.png", "gone")], str(tmp_path), "t")
