"""The report's sections, each on a small hand-made results object."""

import dataclasses
import re

import pandas as pd
import pytest

from sklearn_qann.study import _sections
from sklearn_qann.study._claims import paper_floor_check
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._findings import fragility_table, noise_findings, size_penalties
from sklearn_qann.study._render import to_markdown
from sklearn_qann.study._summary import summary_points
from sklearn_qann.study._tables import health_table, replication_table
from sklearn_qann.study._tasks import SearchKey


def _headings(blocks):
    return [b[2] for b in blocks if b[0] == "h"]


def _kinds(blocks):
    return [b[0] for b in blocks]


def _figures(blocks):
    return [b[1] for b in blocks if b[0] == "fig"]


def _replace(results, **changes):
    return dataclasses.replace(results, **changes)


HEADINGS = [
    "QANN vs CANN: identifying robot mass and inertia",
    "Summary",
    "Verdict",
    "What this means for the paper's claims",
    "Table 3 analogue: the tuned values",
    "What the verdict depends on: the tuned value",
    "Table 4 analogue: paper protocol",
    "Table 4 analogue: standardised protocol",
    "QANN against CANN where both learned",
    "Convergence: epochs (iterations) to a training R^2 of 0.99",
    "Where the two networks cross: the learning curve",
    "Sensor noise: networks and least squares on the same robots",
    "Robustness: constants the identifier does not know",
    "Fit health",
    "The robots and the activations",
    "Files and compute",
]


def test_the_report_is_its_sections_in_order(study_results):
    blocks = _sections.report_blocks(study_results)
    by_section = [b for s in _sections.SECTIONS for b in s(study_results)]
    assert to_markdown(blocks) == to_markdown(by_section)
    assert _headings(blocks) == HEADINGS
    assert _sections.SECTIONS[1] is _sections.summary_section
    # Every figure once, by its path beside the report.
    assert sorted(_figures(blocks)) == sorted(
        f"figures/{name}.png" for name in study_results.figures
    )


def _prose(blocks):
    """Every sentence a reader reads: headings, paragraphs, list items and
    figure captions."""
    for b in blocks:
        if b[0] in ("h",):
            yield b[2]
        elif b[0] == "p":
            yield b[1]
        elif b[0] == "list":
            yield from b[1]
        elif b[0] == "fig":
            yield b[2]


#: Names of the code that a report's prose must not use.
CODE_NAMES = (
    "learning_rate_init",
    "alpha",
    "n_jobs",
    "--search-splits",
    "--swarm-seeds",
    "identify_least_squares",
    "StandardScaler",
    "float32",
    "float64",
    "swarm_patience",
    "swarm_seeds",
    "search_splits",
    "n_iter_no_change",
    "PSOSearchCV",
    "MLPRegressor",
    "lbfgs",
    "np.inf",
)


def test_no_sections_prose_names_the_code(study_results):
    for section in _sections.SECTIONS:
        for text in _prose(section(study_results)):
            assert "`" not in text, f"{section.__name__}: code in {text!r}"
            for name in CODE_NAMES:
                assert not re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", text), (
                    f"{section.__name__}: {name!r} in {text!r}"
                )
    # The search's precision, for one, is said in words.
    s = dataclasses.replace(study_results.settings, search_dtype="float64")
    text = _sections.table3_section(_replace(study_results, settings=s))[1][1]
    assert "in double precision, the trials in double" in text


def test_every_report_table_has_at_most_eight_columns(study_results):
    blocks = _sections.report_blocks(study_results)
    tables = [b[1] for b in blocks if b[0] == "table"]
    assert len(tables) >= 14
    assert all(len(t.columns) <= 8 for t in tables), [
        list(t.columns) for t in tables if len(t.columns) > 8
    ]


def test_title_says_what_ran(study_results):
    (title, text) = _sections.title_section(study_results)
    assert title == ("h", 1, "QANN vs CANN: identifying robot mass and inertia")
    assert text[1].startswith(
        "Preset 'quick', seed 0: 4 paired trials per protocol on randomised 40/10 "
        "splits of 50 simulated robots"
    )
    assert "gradient descent for all 10 epochs" in text[1]
    assert "a 6-particle swarm tunes" in text[1]
    assert "at most 10 iterations" in text[1]
    assert (
        "each swarm stops once its best hold-out RMSE has not improved by 0.0001 "
        "standard deviations of the targets in 5 steps"
    ) in text[1]
    assert "each is repeated with 2 seeds" in text[1]


def test_title_of_swarms_that_run_every_step_keeps_their_repeats(study_results):
    s = dataclasses.replace(study_results.settings, swarm_patience=None)
    (_, text) = _sections.title_section(_replace(study_results, settings=s))
    assert "each swarm runs all its steps, as the paper's did" in text[1]
    assert "stops once" not in text[1]
    # The swarms are repeated whether or not they stop early.
    assert "2 seeds" in text[1]


def test_summary_section_is_the_summary_points(study_results):
    blocks = _sections.summary_section(study_results)
    assert blocks == [("h", 2, "Summary"), ("list", summary_points(study_results))]


def test_verdict_section_lists_every_verdict(study_results):
    blocks = _sections.verdict_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "list"]
    assert blocks[3][1] == study_results.verdicts and len(blocks[3][1]) == 14
    assert len(blocks[2][1]) == 14
    text = blocks[1][1]
    assert f"The report's {study_results.n_tests} tests are corrected together" in text
    assert "validation R^2 against the mean predictor" in text
    assert "at least 0.5" in text and "'neither learned'" in text


def test_claims_section(study_results):
    blocks = _sections.claims_section(study_results)
    assert _kinds(blocks) == ["h", "p", "list", "table", "p", "table"]
    assert "on the randomised 40/10 splits" in blocks[1][1]
    assert blocks[2][1][0] == (
        "paper protocol: of the paper's 7 claims, 1 reproduced, 5 not reproduced, "
        "1 not testable here."
    )
    assert len(blocks[3][1]) == 14
    assert blocks[5][1].equals(paper_floor_check())
    assert "range / sqrt(12)" in blocks[4][1]


def test_table3_section_names_the_precision_and_shows_the_swarm(study_results):
    blocks = _sections.table3_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "fig"]
    text = blocks[1][1]
    assert "trains its candidates in single precision, the trials in double" in text
    assert "Each swarm runs 2 times" in text
    assert len(blocks[2][1]) == 4
    assert blocks[3] == (
        "fig",
        "figures/swarm.png",
        "Each swarm's best hold-out RMSE per step, and every particle",
    )


def test_fragility_section_with_and_without_the_tuned_sizes(study_results):
    r = study_results
    blocks = _sections.fragility_section(r)
    assert _kinds(blocks) == ["h", "p", "table", "p", "table", "p", "table"]
    assert blocks[2][1].equals(replication_table(r.comparisons, r.settings))
    assert blocks[4][1].equals(fragility_table(r.trials, r.searches, r.settings))
    assert blocks[6][1].equals(size_penalties(r.searches))
    main = {k: v for k, v in r.searches.items() if not k.size}
    blocks = _sections.fragility_section(_replace(r, searches=main))
    assert _kinds(blocks) == ["h", "p", "table", "p", "table"]
    key = SearchKey("paper", "QANN", 3)
    searches = {**main, key: {**r.searches[SearchKey("paper", "QANN")], "splits": 3}}
    s = make_settings("quick", {"n_train": 40, "n_val": 10, "search_splits": 3})
    split = r.trials[
        (r.trials.split == "40/10 random") & (r.trials.protocol == "paper")
    ].assign(split="40/10 random, 3-split fitness")
    trials = pd.concat([r.trials, split])
    blocks = _sections.fragility_section(
        _replace(r, searches=searches, settings=s, trials=trials)
    )
    assert "swarm over 3 splits" in set(blocks[4][1]["value from"])
    no_random = r.trials[~r.trials.split.str.contains("random")]
    assert _sections.fragility_section(_replace(r, trials=no_random)) == []


def test_table4_section_per_protocol(study_results):
    blocks = _sections.table4_section(study_results)
    assert _headings(blocks) == [
        "Table 4 analogue: paper protocol",
        "Table 4 analogue: standardised protocol",
    ]
    # The paper protocol's learned and failed QANN trials after its trial 0.
    assert _figures(blocks) == [
        "figures/cost_paper.png",
        "figures/predictions_paper.png",
        "figures/residuals_paper.png",
        "figures/qann_outcomes.png",
        "figures/cost_standardised.png",
        "figures/predictions_standardised.png",
        "figures/residuals_standardised.png",
    ]
    paper = blocks[1][1]
    assert "(scaled to 10), mean over the fits of the 4 trials" in paper
    assert "learned and failed fits apart" in paper
    assert paper.endswith("Every fit ran all its epochs unless it diverged.")
    assert "An L-BFGS fit stops when it has converged" in blocks[8][1]
    figures = {k: v for k, v in study_results.figures.items() if k != "qann_outcomes"}
    blocks = _sections.table4_section(_replace(study_results, figures=figures))
    assert "figures/qann_outcomes.png" not in _figures(blocks)
    s = dataclasses.replace(study_results.settings, protocols=("standardised",))
    blocks = _sections.table4_section(_replace(study_results, settings=s))
    assert _headings(blocks) == ["Table 4 analogue: standardised protocol"]


def test_comparison_section(study_results):
    blocks = _sections.comparison_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "fig", "h", "table"]
    assert len(blocks[2][1]) == 14 and len(blocks[5][1]) == 4
    assert "no number of trials gets below" in blocks[1][1]


def test_learning_section_only_when_the_curve_ran(study_results):
    blocks = _sections.learning_section(study_results)
    assert _kinds(blocks) == ["h", "p", "list", "table", "fig"]
    assert "trial j (j < 3) trains both networks" in blocks[1][1]
    assert blocks[2][1] == study_results.learning and len(blocks[2][1]) == 4
    trials = study_results.trials
    no_curve = _replace(study_results, trials=trials[trials.split != "learning"])
    assert _sections.learning_section(no_curve) == []


def test_noise_section(study_results):
    blocks = _sections.noise_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "list", "fig"]
    assert "oracle no robot can run" in blocks[1][1]
    assert len(blocks[2][1]) == 8
    assert blocks[3][1] == noise_findings(study_results.trials)


def test_robustness_section_only_when_it_ran(study_results):
    blocks = _sections.robustness_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "list", "fig"]
    text = blocks[1][1]
    assert (
        "(front cornering stiffness, rear cornering stiffness each x U[0.8, 1.2]; "
        "surge damping, sway damping, yaw damping each x U[0.7, 1.3])"
    ) in text
    assert "trained on 40 robots" in text and "tested on 10 mismatched" in text
    assert "the L2 penalty the swarm tuned for that protocol" in text
    assert "2 trials, each with robots and a seed of its own" in text
    assert blocks[3][1] == study_results.robustness
    s = make_settings("quick", {"protocols": "paper", "robustness_trials": 1})
    text = _sections.robustness_section(_replace(study_results, settings=s))[1][1]
    assert "its default L2 penalty" in text and "1 trial, each" in text
    trials = study_results.trials
    none = _replace(study_results, trials=trials[trials.split != "robustness"])
    assert _sections.robustness_section(none) == []


def test_health_and_robots_sections(study_results):
    health = _sections.health_section(study_results)
    assert _kinds(health) == ["h", "p", "table"]
    assert health[2][1].equals(health_table(study_results.trials, 10))
    assert "ran short" in health[1][1]
    robots = _sections.robots_section(study_results)
    assert _figures(robots) == ["figures/trajectories.png", "figures/activations.png"]


def test_compute_section_sums_the_time(study_results):
    blocks = _sections.compute_section(study_results)
    assert _kinds(blocks) == ["h", "p", "list", "table"]
    items = blocks[2][1]
    assert items[5] == (
        "wall time: 150 s (2.5 min) in 1 invocation, on 2 cores (every core)"
    )
    n_searches = len(study_results.searches)
    assert items[6] == (
        f"fit time of the searches: {10 * n_searches} s; of the 3 trial fits: 8 s "
        "(CPU-seconds over the workers), of which the robustness section's 2 tasks, "
        "simulations included: 6 s"
    )
    phases = blocks[3][1]
    assert phases.commit.tolist() == ["0123456789ab+dirty"] * 2
    assert phases["wall [s]"].tolist() == [1.2, 100.0]
    # A tree with uncommitted changes is not reproduced by its commit.
    assert blocks[1][1].startswith("A rerun of the same command at the same commit")
    assert blocks[1][1].endswith(
        "Invocation 1 ran from a tree with uncommitted changes: its commit does not "
        "reproduce it."
    )


def test_compute_section_of_several_invocations_and_of_none(study_results):
    first = study_results.invocations[0]
    second = {
        **first,
        "search_splits": 3,
        "wall_seconds": 30.0,
        "commit": None,
        "n_jobs": 2,
    }
    blocks = _sections.compute_section(
        _replace(study_results, invocations=[second, first])
    )
    assert blocks[2][1][5] == (
        "wall time: 180 s (3.0 min) in 2 invocations (30 s for invocation 1 (with "
        "the 3-split fitness); 150 s for invocation 2), on 2 cores (2 parallel fits)"
    )
    assert blocks[3][1].commit.tolist()[0] == "-"
    assert "Invocation 2 ran from a tree with uncommitted changes" in blocks[1][1]
    clean = {**first, "commit": "0123456789abcdef"}
    blocks = _sections.compute_section(_replace(study_results, invocations=[clean]))
    assert "uncommitted" not in blocks[1][1]
    assert blocks[3][1].commit.tolist() == ["0123456789ab"] * 2
    blocks = _sections.compute_section(_replace(study_results, invocations=[]))
    assert blocks[2][1][5] == "wall time: 0 s (0.0 min) in 0 invocations"
    assert blocks[3] == ("p", "No work was timed.")


def test_a_section_needs_its_figure(study_results):
    figures = {k: v for k, v in study_results.figures.items() if k != "noise"}
    with pytest.raises(KeyError, match="noise"):
        _sections.noise_section(_replace(study_results, figures=figures))


def test_the_report_renders(study_results):
    md = to_markdown(_sections.report_blocks(study_results))
    assert md.startswith("# QANN vs CANN: identifying robot mass and inertia\n")
    assert md.count("](figures/") == len(study_results.figures)
