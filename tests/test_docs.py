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


# --------------------------------------------------------------------------- #
# The docs describe the package, not the story of its making
# --------------------------------------------------------------------------- #

#: Phrases that belong to the bookkeeping of the work (tickets, runs named by
#: letter, sessions and stops), not to a description of the package. The
#: changelog, which is history, is not scanned.
WORK_TALK = {
    "an issue or a ticket by number": r"\b(?:issues?|tickets?)\s*#?\d+",
    "a ticket": r"\btickets?\b",
    "a number after '#'": r"(?:^|[\s(\[,;])#\d+\b",
    "a run named by letter": r"\b[Rr]uns? [A-H]\d?(?![\w/'-])",
    "a session": (
        r"\b(?:this|that|the last|the previous|an earlier|a later|the same|one) "
        r"session\b"
    ),
    "a stop": r"\b(?:this|the last|last|the previous|an earlier) stop\b",
    "a part of the work": (
        r"\bpart \d+ of\b"
        r"|\bparts? of (?:the|this|that) (?:issue|ticket|work|plan)\b"
        # "(seventh part)", "the sixth part: ...": a part of a ticket's work
        # (but "the second part that joins the wings" is the package's).
        r"|\b(?:second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth)"
        r" parts?(?=[:)])"
    ),
}
# Any run of spaces and line breaks stands for a space: a phrase may be
# wrapped. "run a", "run e.g." are fine: runs by letter are matched by case.
_CASED = {"a run named by letter"}
_WORK_TALK = [
    (what, re.compile(p.replace(" ", r"\s+"), 0 if what in _CASED else re.I))
    for what, p in WORK_TALK.items()
]
#: Pages the docs build writes (the studies' reports), not sources.
GENERATED = {"reproduction.md", "results_paper.md"}


def work_talk(text, name):
    """``"name:line: 'phrase' (what it is)"`` for each such phrase in ``text``."""
    found = []
    for what, pattern in _WORK_TALK:
        for match in pattern.finditer(text):
            start = (
                match.start()
                + len(match.group(0))
                - len(match.group(0).lstrip(" ([,;\n"))
            )
            line = text.count("\n", 0, start) + 1
            phrase = " ".join(match.group(0).split()).strip(" ([,;")
            found.append((line, f"{name}:{line}: {phrase!r} ({what})"))
    return [entry for _, entry in sorted(found, key=lambda e: e[0])]


def described_files():
    """The pages, README, examples, benchmarks and the package's sources."""
    files = [ROOT / "README.md", ROOT / "benchmarks" / "README.md"]
    files += [
        p for p in sorted((ROOT / "docs").glob("*.md")) if p.name not in GENERATED
    ]
    files += sorted((ROOT / "docs").glob("*.rst"))
    files += sorted((ROOT / "docs").glob("*.py"))
    files += sorted((ROOT / "examples").glob("*.py"))
    files += sorted((ROOT / "benchmarks").glob("*.py"))
    files += sorted((ROOT / "sklearn_qann").rglob("*.py"))
    return [p for p in files if p.exists()]


def assert_no_work_talk(files, root):
    found = []
    for path in files:
        found += work_talk(path.read_text(), path.relative_to(root))
    assert not found, "the work's bookkeeping in the docs:\n" + "\n".join(found)


def test_the_docs_speak_of_the_package_not_of_the_work():
    files = described_files()
    assert len(files) > 40
    assert_no_work_talk(files, ROOT)


@pytest.mark.parametrize(
    "line, what",
    [
        ("See issue 9 for the targets.", "an issue or a ticket by number"),
        ("Issue 9's targets, measured", "an issue or a ticket by number"),
        ("fixed in #12.", "a number after '#'"),
        ("(#12) fixed it", "a number after '#'"),
        ("the ticket asked for it", "a ticket"),
        ("Run D: the last release", "a run named by letter"),
        ("in run E2, with 962 s of steal", "a run named by letter"),
        ("runs A to C", "a run named by letter"),
        ("measured in this session", "a session"),
        ("the last stop's code", "a stop"),
        ("(issue 9, seventh part)", "a part of the work"),
        ("part 2 of 3 of the plan", "a part of the work"),
        ("(the sixth part)", "a part of the work"),
        ("the fifth part: populations", "a part of the work"),
        ("the third part of the issue", "a part of the work"),
    ],
)
def test_work_talk_is_found_with_its_file_and_line(line, what):
    text = f"# A page\n\nA first line.\n{line}\n"
    found = work_talk(text, "docs/page.md")
    assert found, line
    assert all(f.startswith("docs/page.md:4: ") for f in found)
    assert any(f.endswith(f"({what})") for f in found), found


@pytest.mark.parametrize(
    "line",
    [
        "`examples/plot_pso_search.py` fits `make_friedman1` data",
        "padding:0 1em;color:#222}table{border-collapse:collapse}",
        "Each member runs L-BFGS-B's own steps.",
        "python benchmarks/bench_simulator.py  # speed: compiled vs NumPy batch",
        "Training stops early; fit issues a ConvergenceWarning.",
        "run a study; the runs are seeded; run X through the simulator",
        "the second part of the path is an arc",
        "The second part that joins the wings, beside the study",
        "stop on the bound; stops when stalled",
        "Non-regression test for https://github.com/scikit-learn/scikit-learn/issues/24764",
    ],
)
def test_work_talk_leaves_the_package_words_alone(line):
    assert work_talk(line, "docs/page.md") == []


def test_a_page_that_names_a_ticket_or_a_run_fails_the_scan(tmp_path):
    (tmp_path / "docs").mkdir()
    readme = tmp_path / "README.md"
    readme.write_text("# A package\n\nIt fits robots.\n")
    page = tmp_path / "docs" / "speed.md"
    page.write_text("# Speed\n\nRun D took 18.7 min.\n\nSee issue 9.\n")
    assert_no_work_talk([readme], tmp_path)  # a clean page passes
    with pytest.raises(AssertionError) as failure:
        assert_no_work_talk([readme, page], tmp_path)
    message = str(failure.value)
    assert "docs/speed.md:3: 'Run D' (a run named by letter)" in message
    assert "docs/speed.md:5: 'issue 9' (an issue or a ticket by number)" in message
    assert "README.md" not in message
