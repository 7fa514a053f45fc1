"""Write the reproduction page: the quick study, run by the docs build.

``builder-inited`` calls :func:`write_reproduction_page`, which runs
``sklearn_qann.run_study(preset="quick")`` into ``docs/_reproduction/study``
(resumed, not rerun, when that folder already holds it; replaced when
it holds another configuration) and writes
``docs/reproduction.md`` from its report, with the figures copied beside it.
"""

import re
import shutil
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "_reproduction" / "study"
PAGE = HERE / "reproduction.md"
FIGURES = HERE / "_reproduction_figures"

HEADER = """\
# Reproduction: the quick study, run by this build

This page is the report of `sklearn-qann study` (the quick preset, seed 0),
run by the documentation build itself ({seconds:.0f} s on the build
machine), so every table and figure below comes from the code it documents.
The same command is the README's first; `--preset paper` runs the paper's
sizes. How to read the report: [the study's page](study.md).

"""


def write_reproduction_page(app=None):
    from sklearn.exceptions import ConvergenceWarning

    from sklearn_qann import run_study
    from sklearn_qann.study import StudyError

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        try:
            result = run_study(preset="quick", out=OUT, progress=False)
        except StudyError:  # a folder left by another release's settings
            result = run_study(preset="quick", out=OUT, progress=False, fresh=True)
    seconds = time.perf_counter() - start
    report = Path(result.report).read_text()
    shutil.rmtree(FIGURES, ignore_errors=True)
    shutil.copytree(OUT / "figures", FIGURES)
    # The report's own title is replaced by the page's; its sections stay.
    body = report.split("\n", 1)[1]
    body = re.sub(r"\]\(figures/", "](_reproduction_figures/", body)
    PAGE.write_text(HEADER.format(seconds=seconds) + body)
