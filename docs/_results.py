"""Write the paper preset's results page, and the README's block of them.

The paper preset's study is run once, outside the docs build, into
``docs/results/paper/`` (``sklearn-qann study --preset paper --out
docs/results/paper``). From its ``report.md``:

- ``builder-inited`` calls :func:`write_results_page`, which writes
  ``docs/results_paper.md``: a header naming the command, the seed and the
  commit (from ``config.json``), then the report without its title, its
  figure and file paths rewritten to resolve from ``docs/``. Without a
  report it writes a page saying how to produce one.
- ``python docs/_results.py --readme`` rewrites the README's block between
  ``<!-- paper-results:start -->`` and ``<!-- paper-results:end -->`` with
  :func:`readme_block`: the report's verdict table, verbatim, with the trial
  count and the run's wall time.
"""

import argparse
import json
import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "paper"
PAGE = HERE / "results_paper.md"
README = ROOT / "README.md"

COMMAND = "sklearn-qann study --preset paper --out docs/results/paper"
START = "<!-- paper-results:start -->"
END = "<!-- paper-results:end -->"
VERDICT_HEADER = (
    "| trials | target | verdict | learned QANN / CANN | McNemar p (Holm) "
    "| QANN - CANN where both learned [95 % CI] | p (Holm) "
    "| mean over every trial, QANN / CANN |"
)

TITLE = "# Results at the paper's scale\n\n"

HEADER = """\
This page is the report of the study at the paper's preset, written by

```bash
{command}
```

{provenance}Its files are in `docs/results/paper/`: `report.md` (this
report, its figures in `figures/`), `trials.csv` (one row per trial, network
and protocol, every metric), `config.json` (the settings, the seeds, the
package versions and the machine) and `cv_results/` (each search's
`cv_results_`). Rerunning the command at the same seed and commit on the
same machine reproduces every number below but the timings, and
`--trials 3` (into another folder) gives the same first three trials, row
for row; on another CPU rounding can move a swarm's pick, and the report's swarm seeds
show how far a verdict moves with it. How to read the report:
[the study's page](study.md); the quick preset, run by this build:
[the reproduction page](reproduction.md).

"""

MISSING = """\
The paper preset's results are not in this checkout:
`docs/results/paper/report.md` is missing. To produce them, run from the
repository root

```bash
{command}
```

then build the documentation again: this page then shows the report, its
verdicts, tables and figures, and the run's compute. `--n-jobs` and
`--scheduler` spread the fits over the cores of a machine or a cluster
([the study's page](study.md), [Performance](performance.md)), and a killed
run resumes where it stopped when the command is run again.
"""


# --------------------------------------------------------------------------- #
# Reading the report
# --------------------------------------------------------------------------- #


def _section(report_text, title):
    """The lines of the report's ``## title`` section, up to the next one."""
    match = re.search(
        rf"^## {re.escape(title)}[ \t]*\n(.*?)(?=^## |\Z)",
        report_text,
        flags=re.MULTILINE | re.DOTALL,
    )
    if match is None:
        raise ValueError(f"the report has no '## {title}' section")
    return match.group(1).splitlines()


def verdict_table(report_text):
    """The verdict table of the report's ``## Verdict`` section.

    Raises
    ------
    ValueError
        If the section is missing or holds no verdict table.
    """
    lines = [line.rstrip() for line in _section(report_text, "Verdict")]
    while lines and lines[0] != VERDICT_HEADER:
        lines.pop(0)
    if not lines:
        raise ValueError(
            f"the report's '## Verdict' section holds no table {VERDICT_HEADER!r}"
        )
    table = []
    for line in lines:
        if not line.startswith("|"):
            break
        table.append(line)
    return "\n".join(table)


def summary(report_text):
    """The bullets of the report's ``## Summary`` section."""
    return "\n".join(
        line.rstrip()
        for line in _section(report_text, "Summary")
        if line.startswith("- ")
    )


def wall_time(report_text):
    """The text of the ``- wall time:`` item of ``## Files and compute``."""
    for line in _section(report_text, "Files and compute"):
        if match := re.match(r"- wall time:\s*(.+?)\.?\s*$", line):
            return match.group(1)
    raise ValueError("the report's '## Files and compute' has no '- wall time:' item")


def load_config(folder=RESULTS):
    """``config.json`` of the study in ``folder``, or ``{}`` if there is none."""
    path = Path(folder) / "config.json"
    return json.loads(path.read_text()) if path.exists() else {}


# --------------------------------------------------------------------------- #
# The README's block
# --------------------------------------------------------------------------- #


def readme_block(report_text, config=None):
    """The README's paper-results block (without the markers) from a report.

    ``config`` is the study's ``config.json``; its ``settings.n_trials``
    gives the trial count (the paper preset's when it is absent).
    """
    n_trials = (config or {}).get("settings", {}).get("n_trials")
    if n_trials is None:
        from sklearn_qann.study import PRESETS

        n_trials = PRESETS["paper"]["n_trials"]
    return (
        f"The paper preset's run ({n_trials} paired trials per network and "
        f"arm; wall time {wall_time(report_text)}), in its report's "
        "summary:\n\n"
        f"{summary(report_text)}\n\n"
        "Its verdicts on validation RMSE:\n\n"
        f"{verdict_table(report_text)}\n\n"
        "The full report, with its tables, figures and compute: "
        "[docs/results/paper/report.md](docs/results/paper/report.md), and "
        "the documentation's page \"Results at the paper's scale\" "
        "(`docs/results_paper.md`, written by the docs build)."
    )


def _between_markers(readme_text):
    """Where the text between the paper-results markers starts and ends."""
    start = readme_text.find(START)
    end = readme_text.find(END, start + 1)
    if start < 0 or end < 0:
        raise ValueError(f"the README has no {START} ... {END} markers")
    return start + len(START), end


def readme_section(readme_text):
    """What the README holds between the paper-results markers, stripped."""
    start, end = _between_markers(readme_text)
    return readme_text[start:end].strip()


def replace_readme_block(readme_text, block):
    """``readme_text`` with ``block`` between the paper-results markers."""
    start, end = _between_markers(readme_text)
    return f"{readme_text[:start]}\n{block.strip()}\n{readme_text[end:]}"


def write_readme(folder=RESULTS, readme=README):
    """Rewrite the README's block from the report in ``folder``."""
    report = (Path(folder) / "report.md").read_text()
    block = readme_block(report, load_config(folder))
    readme = Path(readme)
    readme.write_text(replace_readme_block(readme.read_text(), block))


# --------------------------------------------------------------------------- #
# The page
# --------------------------------------------------------------------------- #


def _rewrite_paths(body, prefix):
    """Relative link and image targets of ``body``, prefixed with ``prefix``."""

    def rewrite(match):
        target = match.group(1)
        if re.match(r"[a-z][a-z0-9+.-]*:|[#/]", target, flags=re.IGNORECASE):
            return match.group(0)  # a URL, an anchor or an absolute path
        return f"]({prefix}/{target})"

    return re.sub(r"\]\(([^)\s]+)\)", rewrite, body)


def results_page(folder=RESULTS, page=PAGE):
    """The text of the results page for the study in ``folder``."""
    folder, page = Path(folder), Path(page)
    report = folder / "report.md"
    if not report.exists():
        return TITLE + MISSING.format(command=COMMAND)
    config = load_config(folder)
    seed = config.get("settings", {}).get("seed")
    commit = config.get("environment", {}).get("commit")
    provenance = "".join(
        [
            f"Seed {seed}. " if seed is not None else "",
            f"Commit `{commit}`. " if commit else "",
        ]
    )
    # The report's own title is replaced by the page's; its sections stay.
    body = report.read_text().split("\n", 1)[1].lstrip("\n")
    prefix = Path(os.path.relpath(folder, page.parent)).as_posix()
    header = HEADER.format(command=COMMAND, provenance=provenance)
    return TITLE + header + _rewrite_paths(body, prefix)


def write_results_page(app=None, folder=RESULTS, page=PAGE):
    """Write the results page (``builder-inited``); unchanged text is not rewritten."""
    page = Path(page)
    text = results_page(folder, page)
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python docs/_results.py",
        description=(
            "Write docs/results_paper.md from docs/results/paper/report.md, "
            "or with --readme the README's paper-results block."
        ),
    )
    parser.add_argument(
        "--readme",
        action="store_true",
        help="rewrite the block between the paper-results markers of README.md",
    )
    args = parser.parse_args(argv)
    if not args.readme:
        write_results_page()
        print(f"wrote {PAGE.relative_to(ROOT)}")
        return 0
    try:
        write_readme()
    except (OSError, ValueError) as error:
        print(f"python docs/_results.py --readme: {error}", file=sys.stderr)
        return 2
    print(f"rewrote the paper-results block of {README.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
