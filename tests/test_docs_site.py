"""The documentation site's sources: every public name has an API page.

The site itself is built by ``.ci/run`` (``python -m sphinx -W --keep-going``);
these checks are the cheap part that can fail without a build.
"""

import importlib
import importlib.util
import json
import re
from pathlib import Path

import pytest

import sklearn_qann

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PUBLIC_MODULES = [
    "sklearn_qann",
    "sklearn_qann.networks",
    "sklearn_qann.search",
    "sklearn_qann.robot",
    "sklearn_qann.identify",
    "sklearn_qann.study",
    "sklearn_qann.activations",
    "sklearn_qann.pso",
]


def documented_names():
    """Full names listed in the autosummary tables of ``docs/api.rst``."""
    names, module, in_table = [], None, False
    for line in (DOCS / "api.rst").read_text().splitlines():
        if m := re.match(r"\.\. currentmodule:: (\S+)", line):
            module = m.group(1)
        if line.startswith(".. autosummary::"):
            in_table = True
            continue
        if in_table:
            if line.startswith("   ") and not line.strip().startswith(":"):
                if line.strip():
                    names.append(f"{module}.{line.strip()}")
            elif line.strip() and not line.startswith("   "):
                in_table = False
    return names


def resolve(full_name):
    module, _, name = full_name.rpartition(".")
    return getattr(importlib.import_module(module), name)


def test_documented_names_exist():
    names = documented_names()
    assert len(names) == len(set(names)), "a name is listed twice"
    for full_name in names:
        resolve(full_name)  # raises if the page would document nothing


@pytest.mark.parametrize("module_name", PUBLIC_MODULES)
def test_every_public_name_has_a_page(module_name):
    pages = [resolve(n) for n in documented_names()]
    module = importlib.import_module(module_name)
    missing = [
        name
        for name in module.__all__
        if not name.startswith("__")
        and not any(getattr(module, name) is obj for obj in pages)
    ]
    assert not missing, f"{module_name}: no API page for {missing}"


def test_every_example_is_in_the_gallery():
    text = (DOCS / "conf.py").read_text()
    pattern = re.search(r'"filename_pattern": r"([^"]+)"', text).group(1)
    examples = sorted((ROOT / "examples").glob("*.py"))
    assert examples
    assert all(re.search(pattern, str(p)) for p in examples)
    assert (ROOT / "examples" / "README.rst").exists()


def test_docs_extra_and_ci_build():
    pyproject = (ROOT / "pyproject.toml").read_text()
    # A regex, not tomllib, which Python 3.10 lacks.
    block = re.search(r"^docs = \[(.*?)^\]", pyproject, re.S | re.M).group(1)
    extras = re.findall(r'"([^"]+)"', block)
    for package in (
        "sphinx",
        "numpydoc",
        "sphinx-gallery",
        "pydata-sphinx-theme",
        "myst-parser",
    ):
        assert any(req.startswith(package) for req in extras), package
    ci = (ROOT / ".ci" / "run").read_text()
    assert "-m sphinx -W --keep-going -b html docs docs/_build/html" in ci


def test_the_user_guide_is_in_the_toctree():
    index = (DOCS / "index.md").read_text()
    for page in ("install", "networks", "search", "robot", "study", "performance"):
        assert (DOCS / f"{page}.md").exists()
        assert f"\n{page}\n" in index, page
    for page in ("auto_examples/index", "reproduction", "results_paper", "api"):
        assert f"\n{page}\n" in index, page


def test_version_is_the_sites_release():
    text = (DOCS / "conf.py").read_text()
    assert "release = sklearn_qann.__version__" in text
    assert sklearn_qann.__version__


# --------------------------------------------------------------------------- #
# The paper preset's results: the page and the README's block
# --------------------------------------------------------------------------- #


def _docs_module(name):
    """``docs/<name>.py``, imported from its path (docs/ is no package)."""
    spec = importlib.util.spec_from_file_location(name, DOCS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


results = _docs_module("_results")

VERDICT_TABLE = """\
| trials | target | verdict | learned QANN / CANN | McNemar p (Holm) | QANN - CANN where both learned [95 % CI] | p (Holm) | mean over every trial, QANN / CANN |
|---|---|---|---|---|---|---|---|
| 1000/100 random, paper | mass | CANN learns more often | 20 / 100 of 100 | 1.6e-24 (3e-23) | -0.05 kg (-40 %) [-0.07, -0.03], 20 trials | 1e-05 (1e-04) | 3.4 / 0.095 kg |
| 1000/100 random, paper | inertia | neither learned | 0 / 0 of 100 | 1 (1) | - (0 trials) | - | 0.073 / 0.044 kg m^2 |"""
SUMMARY = """\
- Reproduced (1 of 14): QANN is more stable (paper).
- On the randomised splits under the paper protocol: mass: CANN learns more often."""

FIXTURE_REPORT = f"""\
# QANN vs CANN: identifying robot mass and inertia

Preset 'paper', seed 0: 100 paired trials per protocol.

## Summary

{SUMMARY}

## Verdict

A fit learned a target when its validation R^2 is at least 0.5.

{VERDICT_TABLE}

Over randomised splits the verdict rests on the corrected resampled t-test.

- paper protocol, mass: QANN is better.

## Table 3 analogue

![The swarm's best hold-out RMSE per step](figures/swarm.png)

See [the trials](trials.csv) and [the paper](https://doi.org/10.3390/x).

## Files and compute

- trials.csv: one row per trial, network and protocol, every metric
- wall time: 3312 s (55.2 min) on 16 cores.
"""


def _fixture_study(folder, config=None):
    folder.mkdir(parents=True)
    (folder / "report.md").write_text(FIXTURE_REPORT)
    if config is not None:
        (folder / "config.json").write_text(json.dumps(config))
    return folder


def test_readme_block_copies_the_summary_verdict_table_and_wall_time():
    block = results.readme_block(FIXTURE_REPORT, {"settings": {"n_trials": 100}})
    assert f"\n{VERDICT_TABLE}\n" in block  # verbatim, and nothing more of it
    assert f"\n{SUMMARY}\n" in block
    assert "A fit learned" not in block  # the section's prose stays in the report
    assert "wall time 3312 s (55.2 min) on 16 cores)" in block
    assert "100 paired trials per network and arm" in block
    assert "docs/results/paper/report.md" in block
    # Without a config.json, the paper preset's trial count.
    assert "100 paired trials" in results.readme_block(FIXTURE_REPORT)


def test_readme_block_refuses_a_report_without_its_table_or_wall_time():
    no_table = FIXTURE_REPORT.replace(VERDICT_TABLE, "- QANN is better.")
    with pytest.raises(ValueError, match="holds no table"):
        results.readme_block(no_table)
    with pytest.raises(ValueError, match="wall time"):
        results.readme_block(FIXTURE_REPORT.replace("- wall time:", "- time:"))


def test_the_readme_block_is_rewritten_between_its_markers(tmp_path):
    folder = _fixture_study(tmp_path / "paper")
    readme = tmp_path / "README.md"
    readme.write_text(
        f"# A package\n\nBefore.\n\n{results.START}\nold\n{results.END}\n\nAfter.\n"
    )
    results.write_readme(folder, readme)
    text = readme.read_text()
    assert results.readme_section(text) == results.readme_block(FIXTURE_REPORT)
    assert text.startswith("# A package\n\nBefore.\n\n")
    assert text.endswith(f"\n{results.END}\n\nAfter.\n")
    results.write_readme(folder, readme)  # again: the same text
    assert readme.read_text() == text
    readme.write_text("# A package without markers\n")
    with pytest.raises(ValueError, match="markers"):
        results.write_readme(folder, readme)


def test_results_page_drops_the_title_and_rewrites_the_paths(tmp_path):
    config = {"settings": {"seed": 7}, "environment": {"commit": "0123abc"}}
    folder = _fixture_study(tmp_path / "docs" / "results" / "paper", config)
    page = tmp_path / "docs" / "results_paper.md"
    results.write_results_page(folder=folder, page=page)
    text = page.read_text()
    assert text.startswith("# Results at the paper's scale\n")
    assert text.count("\n# ") == 0 and "QANN vs CANN: identifying" not in text
    assert results.COMMAND in text
    assert "Seed 7. Commit `0123abc`." in text
    assert "--trials 3" in text
    assert "](results/paper/figures/swarm.png)" in text
    assert "](results/paper/trials.csv)" in text
    assert "](https://doi.org/10.3390/x)" in text  # URLs stay
    assert f"\n\n{VERDICT_TABLE}\n" in text and "## Summary" in text
    assert "- wall time: 3312 s (55.2 min) on 16 cores." in text


def test_results_page_without_a_report_says_how_to_produce_it(tmp_path):
    page = tmp_path / "results_paper.md"
    results.write_results_page(folder=tmp_path / "missing", page=page)
    text = page.read_text()
    assert text.startswith("# Results at the paper's scale\n")
    assert "not in this checkout" in text
    assert results.COMMAND in text
    assert "## " not in text  # none of the report's sections


def test_readme_paper_block_is_generated_from_the_report():
    # Fails while docs/results/paper/ holds no paper preset's study; after
    # the run, `python docs/_results.py --readme` writes the block compared.
    path = results.RESULTS / "report.md"
    assert path.exists(), f"no {path.relative_to(ROOT)}: run {results.COMMAND}"
    report = path.read_text()
    expected = results.readme_block(report, results.load_config(results.RESULTS))
    readme = (ROOT / "README.md").read_text()
    assert results.readme_section(readme) == expected, (
        "README.md's paper-results block is not the report's: run "
        "python docs/_results.py --readme"
    )
