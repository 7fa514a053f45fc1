"""The README's code and the examples run as written."""

import re
import runpy
import warnings
from pathlib import Path

import pytest
from sklearn.exceptions import ConvergenceWarning

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("plot_*.py"))


def python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    commands = re.findall(r"```bash\n(.*?)\n```", text, flags=re.DOTALL)[:2]
    assert "-m sklearn_qann" in commands[0] and "pip install ." in commands[0]
    assert '".[test]"' in commands[1] and "-m pytest" in commands[1]
    # .ci/run finds the test command by this pattern.
    assert re.match(r"^python3 -m venv .*\[test\]", commands[1])


def test_readme_python_blocks_run(capsys):
    blocks = python_blocks((ROOT / "README.md").read_text())
    assert blocks
    namespace = {}  # one namespace: the blocks build on each other, like a notebook
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for block in blocks:
            exec(compile(block, "README.md", "exec"), namespace)
    assert (namespace["scores"] > 0.99).all()
    search = namespace["search"]
    assert search.convergence_curve_.shape == (4,)
    assert 1e-4 <= search.best_params_["qannregressor__learning_rate_init"] <= 1e-1


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(path, monkeypatch, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        runpy.run_path(str(path), run_name="__main__")
    assert plt.get_fignums(), f"{path.name} drew no figure"
    plt.close("all")
