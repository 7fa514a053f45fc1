"""report.md and report.html from one results object."""

import dataclasses

from sklearn_qann.study._render import to_markdown
from sklearn_qann.study._report import write_report
from sklearn_qann.study._sections import report_blocks


def test_write_report_writes_markdown_and_self_contained_html(study_results, tmp_path):
    (tmp_path / "figures").mkdir()
    figures = {}
    for name in study_results.figures:
        path = tmp_path / "figures" / f"{name}.png"
        path.write_bytes(b"png " + name.encode())
        figures[name] = str(path)
    results = dataclasses.replace(study_results, figures=figures)
    path = write_report(str(tmp_path), results)
    assert path == str(tmp_path / "report.md")
    md = (tmp_path / "report.md").read_text()
    assert md == to_markdown(report_blocks(results))
    html = (tmp_path / "report.html").read_text()
    assert "<title>sklearn-qann study</title>" in html
    assert html.count("data:image/png;base64,") == len(figures)
    assert 'src="figures/' not in html
