"""Sphinx configuration of the sklearn-qann documentation site.

Build it with::

    pip install ".[docs]"
    python -m sphinx -W --keep-going -b html docs docs/_build/html

The build runs every example of ``examples/`` (sphinx-gallery) and the
study's quick preset (the reproduction page, written by
``_reproduction.py`` into ``docs/_reproduction/``; delete that folder to
run it again). The paper preset's study is not run by the build: its
results page is written by ``_results.py`` from the report kept in
``docs/results/paper/`` (or says how to produce it, when that is missing).
It needs no network: the intersphinx inventories of scikit-learn, NumPy,
SciPy and Python are used when reachable and skipped, with a note, when
not.
"""

import sys
import urllib.request
from pathlib import Path

import sklearn_qann

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

project = "sklearn-qann"
author = "sklearn-qann developers"
copyright = "2026, sklearn-qann developers"
release = sklearn_qann.__version__
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]

root_doc = "index"
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
templates_path = ["_templates"]
exclude_patterns = [
    "_build",
    "_reproduction",
    # The paper preset's study: its report.md is read by _results.py into
    # results_paper.md, not parsed as a page of its own.
    "results",
    "auto_examples/*.ipynb",
    "auto_examples/*.py",
    "auto_examples/*.zip",
    "auto_examples/*.json",
    "auto_examples/*.md5",
    "auto_examples/*.codeobj.json",
]

# --- MyST: the user guide's Markdown pages -----------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# --- API reference -----------------------------------------------------------
autosummary_generate = True
autodoc_default_options = {"members": True}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# Parameter types link to NumPy's, SciPy's and scikit-learn's pages where
# intersphinx could load their inventories (plain text otherwise).
numpydoc_xref_param_type = True
numpydoc_xref_aliases = {
    # numpydoc's defaults for these are :term: and :ref: roles, which warn
    # when an inventory is missing; object references just stay text.
    "bool": "bool",
    "boolean": "bool",
    "iterable": "collections.abc.Iterable",
    "sequence": "collections.abc.Sequence",
    "generator": "collections.abc.Generator",
    "array-like": "numpy.typing.ArrayLike",
    "array_like": "numpy.typing.ArrayLike",
    "scalar": "numpy.generic",
    "ndarray": "numpy.ndarray",
    "dtype": "numpy.dtype",
    "RandomState": "numpy.random.RandomState",
    "Generator": "numpy.random.Generator",
    "DataFrame": "pandas.DataFrame",
    "BaseEstimator": "sklearn.base.BaseEstimator",
    "Pipeline": "sklearn.pipeline.Pipeline",
    "GridSearchCV": "sklearn.model_selection.GridSearchCV",
    "MLPRegressor": "sklearn.neural_network.MLPRegressor",
    "OptimizeResult": "scipy.optimize.OptimizeResult",
}
numpydoc_xref_ignore = {"of", "or", "and", "shape", "default", "optional"}

# --- Gallery -----------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "remove_config_comments": True,
    "show_memory": False,
    "write_computation_times": False,
}

# --- Cross-links, when their inventories can be reached ----------------------
_INVENTORIES = {
    "python": "https://docs.python.org/3/",
    "numpy": "https://numpy.org/doc/stable/",
    "scipy": "https://docs.scipy.org/doc/scipy/",
    "sklearn": "https://scikit-learn.org/stable/",
}


def _reachable(url, timeout=3.0):
    try:
        with urllib.request.urlopen(url + "objects.inv", timeout=timeout):
            return True
    except Exception:  # offline, blocked or slow: build without that link
        return False


intersphinx_mapping = {
    name: (url, None) for name, url in _INVENTORIES.items() if _reachable(url)
}
_skipped = sorted(set(_INVENTORIES) - set(intersphinx_mapping))
if _skipped:
    print(f"intersphinx: unreachable, built without links to {_skipped}")

# --- HTML --------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"sklearn-qann {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = ["_static"]
# Wide tables (the reports' have up to 13 columns) scroll within the
# content column, in a smaller font.
html_css_files = ["custom.css"]
html_show_sourcelink = False


def _skip_foreign_members(app, what, name, obj, skip, options):
    # Classes list every member they inherit, and the ones scikit-learn
    # defines (get_params, score, set_fit_request, ...) are scikit-learn's
    # API, documented on its site: show only what this package defines.
    function = getattr(obj, "fget", obj)
    module = getattr(function, "__module__", None) or ""
    if what == "class" and not module.startswith("sklearn_qann"):
        return True
    return None


def setup(app):
    from _reproduction import write_reproduction_page
    from _results import write_results_page

    app.connect("builder-inited", write_reproduction_page)
    app.connect("builder-inited", write_results_page)
    app.connect("autodoc-skip-member", _skip_foreign_members)
