"""The package's shape: three independent wings, the study and the identifier
joining them."""

import ast
import importlib
from pathlib import Path

import pytest

import sklearn_qann

PACKAGE = Path(sklearn_qann.__file__).parent
WINGS = ("networks", "search", "robot")


def imported_modules(path):
    """Absolute names of the sklearn_qann modules a file imports."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            names.add(module)
    return {n for n in names if n and n.startswith("sklearn_qann")}


@pytest.mark.parametrize("wing", WINGS)
def test_wings_never_import_each_other(wing):
    others = [f"sklearn_qann.{w}" for w in WINGS if w != wing]
    others += ["sklearn_qann.study", "sklearn_qann.identify"]
    files = sorted((PACKAGE / wing).rglob("*.py"))
    assert files
    for path in files:
        for module in imported_modules(path):
            assert module.startswith(f"sklearn_qann.{wing}"), (
                f"{path.relative_to(PACKAGE)} imports {module}"
            )
            assert not any(module.startswith(o) for o in others)


def test_the_identifier_never_imports_the_study():
    files = sorted((PACKAGE / "identify").rglob("*.py"))
    assert files
    for path in files:
        for module in imported_modules(path):
            assert not module.startswith("sklearn_qann.study"), (path, module)


def test_each_part_is_a_subpackage_of_private_modules():
    for part in (*WINGS, "identify", "study"):
        modules = {p.stem for p in (PACKAGE / part).glob("*.py")} - {"__init__"}
        public = {m for m in modules if not m.startswith("_")}
        # Public submodules only where a module is itself the API.
        assert public <= {"activations", "pso"}, (part, public)


# Every public name the package had before the four subpackages.
NAMES_BEFORE_THE_LAYOUT = [
    "CANNRegressor",
    "CarLikeRobotSimulator",
    "Categorical",
    "Integer",
    "PAPER_LEARNING_RATES",
    "PAPER_PSO_SETTINGS",
    "PSOSearchCV",
    "QANNRegressor",
    "Real",
    "activations",
    "identify_least_squares",
    "make_paper_splits",
    "make_robot_dataset",
    "paper_learning_rate_search",
    "pso",
    "robot",
    "simulate",
    "__version__",
]


def test_no_public_name_lost():
    assert set(NAMES_BEFORE_THE_LAYOUT) <= set(sklearn_qann.__all__)
    for name in sklearn_qann.__all__:
        assert hasattr(sklearn_qann, name), name
    # The old module paths still import, with the same objects.
    from sklearn_qann.activations import ACTIVATIONS, get_activation
    from sklearn_qann.pso import Swarm, minimize

    assert ACTIVATIONS is sklearn_qann.networks.activations.ACTIVATIONS
    assert get_activation is sklearn_qann.networks.activations.get_activation
    assert Swarm is sklearn_qann.search.pso.Swarm
    assert minimize is sklearn_qann.search.pso.minimize


@pytest.mark.parametrize("part", [*WINGS, "identify", "study"])
def test_subpackage_names_are_re_exported_at_the_top(part):
    module = importlib.import_module(f"sklearn_qann.{part}")
    assert module.__all__
    names = module.__all__
    if part == "study":
        # The study keeps its helpers in its own namespace; its two entry
        # points are at the top.
        names = ["make_identification_pipeline", "run_study"]
    elif part in ("robot", "identify"):
        names = []  # robot and identify keep their own namespaces
    for name in names:
        assert getattr(sklearn_qann, name) is getattr(module, name), name


def test_tests_mirror_the_package():
    tests = Path(__file__).parent
    for part in (*WINGS, "identify", "study"):
        assert list((tests / part).glob("test_*.py")), part
