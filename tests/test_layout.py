"""The package's shape: three independent wings, the study and the identifier
joining them."""

import ast
import importlib
from pathlib import Path

import pytest

import sklearn_qann

PACKAGE = Path(sklearn_qann.__file__).parent
WINGS = ("networks", "search", "robot")
#: Top-level modules every part may use: they import nothing from the package.
SHARED = ("sklearn_qann._cli", "sklearn_qann._utils")


def from_imports(path):
    """``(module, names)`` of each import in a file, relative ones made
    absolute (``names`` empty for ``import module``)."""
    me = path.relative_to(PACKAGE.parent).with_suffix("").parts
    package = me if me[-1] == "__init__" else me[:-1]
    package = ".".join(p for p in package if p != "__init__")
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            module = node.module
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            yield module, tuple(alias.name for alias in node.names)


def imported_modules(path):
    """Absolute names of the sklearn_qann modules a file imports."""
    names = {module for module, _ in from_imports(path)}
    return {n for n in names if n and n.startswith("sklearn_qann")}


@pytest.mark.parametrize("wing", WINGS)
def test_wings_never_import_each_other(wing):
    others = [f"sklearn_qann.{w}" for w in WINGS if w != wing]
    others += ["sklearn_qann.study", "sklearn_qann.identify"]
    files = sorted((PACKAGE / wing).rglob("*.py"))
    assert files
    for path in files:
        for module in imported_modules(path):
            if module in SHARED:
                continue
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


# -- the import graph -----------------------------------------------------------
PARTS = (*WINGS, "identify", "study")


def module_name(path):
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def import_edges(path):
    """The package modules a file imports, at any depth of its code; ``from
    package import module`` counts as importing that module."""
    out = set()
    for module, names in from_imports(path):
        subs = {f"{module}.{name}" for name in names} & set(MODULES)
        out.update(subs)
        if not names or len(subs) < len(names):
            out.add(module)
    return {m for m in out if m in MODULES and m != module_name(path)}


def test_no_import_circle():
    # Function-level imports count: they are how a circle hides.
    graph = {m: import_edges(p) for m, p in MODULES.items()}
    state = {}

    def visit(module, trail):
        state[module] = "open"
        for other in sorted(graph[module]):
            if state.get(other) == "open":
                cycle = trail[trail.index(other) :] + [other]
                pytest.fail("import circle: " + " -> ".join(cycle))
            if other not in state:
                visit(other, trail + [other])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])


@pytest.mark.parametrize("part", PARTS)
def test_parts_use_each_others_public_faces_only(part):
    # Another part's name comes from its package (its __init__) or a public
    # module of it; never from a private module, and never from the top of
    # the package (an import running back up).
    files = sorted((PACKAGE / part).rglob("*.py"))
    for path in files:
        for module in import_edges(path):
            assert module != "sklearn_qann", (
                f"{path.relative_to(PACKAGE)} imports sklearn_qann"
            )
            if module.startswith(f"sklearn_qann.{part}") or module in SHARED:
                continue
            leaf = module.rsplit(".", 1)[-1]
            assert module.count(".") == 1 or not leaf.startswith("_"), (
                f"{path.relative_to(PACKAGE)} imports the private {module}"
            )


@pytest.mark.parametrize("module", SHARED)
def test_shared_modules_import_nothing_of_the_package(module):
    assert not import_edges(MODULES[module])


def code_lines(node, lines):
    """Lines of code of a function: no docstring, blank or comment lines."""
    body = node.body
    doc = None
    first = body[0] if body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            doc = range(first.lineno, first.end_lineno + 1)
    count = 0
    for number in range(node.lineno, node.end_lineno + 1):
        text = lines[number - 1].strip()
        if text and not text.startswith("#") and not (doc and number in doc):
            count += 1
    return count


def is_kernel(node):
    """A numba-compiled kernel: its loops are written out on purpose."""
    names = {ast.unparse(d).split("(")[0].split(".")[-1] for d in node.decorator_list}
    return bool(names & {"njit", "jit", "vectorize", "guvectorize"})


def test_functions_fit_on_a_screen():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        source = path.read_text()
        lines = source.splitlines()
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if not is_kernel(node) and code_lines(node, lines) > 120:
                    long.append(f"{path.relative_to(PACKAGE)}:{node.name}")
    assert not long, long
