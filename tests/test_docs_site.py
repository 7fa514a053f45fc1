"""The documentation site's sources: every public name has an API page.

The site itself is built by ``.ci/run`` (``python -m sphinx -W --keep-going``);
these checks are the cheap part that can fail without a build.
"""

import importlib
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
    for page in ("auto_examples/index", "reproduction", "api"):
        assert f"\n{page}\n" in index, page


def test_version_is_the_sites_release():
    text = (DOCS / "conf.py").read_text()
    assert "release = sklearn_qann.__version__" in text
    assert sklearn_qann.__version__
