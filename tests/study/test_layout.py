"""The study's shape: no import circle, small functions, no relayed names."""

import ast
import inspect
from pathlib import Path

import sklearn_qann.study
from sklearn_qann.study._run import run_study
from sklearn_qann.study._settings import SETTING_NAMES

STUDY = Path(sklearn_qann.study.__file__).parent
MODULES = {p.stem: p for p in STUDY.glob("*.py")}


def _imports(path):
    """The study modules a file imports, at module level or in functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                names.add(node.module.split(".")[0])
            else:  # from . import _tables
                names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            module = node.module or ""
            if module.startswith("sklearn_qann.study."):
                names.add(module.split(".")[2])
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("sklearn_qann.study."):
                    names.add(alias.name.split(".")[2])
    return names & set(MODULES)


def test_no_import_circle_among_the_study_modules():
    graph = {name: _imports(path) for name, path in MODULES.items()}
    done, path = set(), []

    def visit(name):
        assert name not in path, f"import circle: {' -> '.join([*path, name])}"
        if name in done:
            return
        path.append(name)
        for dep in sorted(graph[name]):
            visit(dep)
        path.pop()
        done.add(name)

    for name in sorted(graph):
        visit(name)
    assert graph["_trials"] == {"_fitting", "_settings", "_tasks"}
    assert "_trials" not in graph["_fitting"]


def test_no_private_names_imported_across_modules():
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                private = [a.name for a in node.names if a.name.startswith("_")]
                assert not private, f"{name} imports {private} from {node.module}"


def _code_lines(node, lines):
    body = node.body
    doc = set()
    if (
        body
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
    ):
        doc = set(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(
        1
        for i in range(node.lineno, node.end_lineno + 1)
        if i not in doc
        and lines[i - 1].strip()
        and not lines[i - 1].strip().startswith("#")
    )


def test_no_function_over_120_lines_of_code():
    for name, path in MODULES.items():
        text = path.read_text()
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef):
                n = _code_lines(node, lines)
                assert n <= 120, f"{name}.{node.name}: {n} lines of code"


def test_run_studys_keywords_are_the_settings():
    params = inspect.signature(run_study).parameters
    # Every setting is a keyword of run_study, and nothing relays them by hand.
    assert set(SETTING_NAMES) <= set(params) and list(params)[0] == "preset"
    others = set(params) - set(SETTING_NAMES)
    assert others == {"out", "n_jobs", "scheduler", "fresh", "progress", "echo"}
