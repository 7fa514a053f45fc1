"""The report's sections, each on a small hand-made results object."""

import dataclasses

import pytest

from sklearn_qann.study import _sections
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._render import to_markdown
from sklearn_qann.study._tasks import SearchKey


def _headings(blocks):
    return [b[2] for b in blocks if b[0] == "h"]


def _kinds(blocks):
    return [b[0] for b in blocks]


def _figures(blocks):
    return [b[1] for b in blocks if b[0] == "fig"]


def _replace(results, **changes):
    return dataclasses.replace(results, **changes)


def test_the_report_is_its_sections_in_order(study_results):
    blocks = _sections.report_blocks(study_results)
    by_section = [b for s in _sections.SECTIONS for b in s(study_results)]
    assert to_markdown(blocks) == to_markdown(by_section)
    assert _headings(blocks) == [
        "QANN vs CANN: identifying robot mass and inertia",
        "Verdict",
        "What this means for the paper's claims",
        "Table 3 analogue: architecture and tuned learning rates",
        "How fragile the tuned learning rate is (paper protocol)",
        "Table 4 analogue: paper protocol",
        "Table 4 analogue: standardised protocol",
        "QANN against CANN over the trials",
        "Convergence: epochs to a training R^2 of 0.99",
        "Where the two networks cross: the learning curve",
        "Sensor noise: networks and least squares on the same robots",
        "Robustness: constants the identifier does not know",
        "Fit health",
        "The robots and the activations",
        "Files and compute",
    ]
    # Every figure once, by its path beside the report.
    assert sorted(_figures(blocks)) == sorted(
        f"figures/{name}.png" for name in study_results.figures
    )


def test_title_says_what_ran(study_results):
    (title, text) = _sections.title_section(study_results)
    assert title == ("h", 1, "QANN vs CANN: identifying robot mass and inertia")
    assert text[1].startswith(
        "Preset 'quick', seed 0: 4 paired trials per protocol on randomised 40/10 "
        "splits of 50 simulated robots"
    )
    assert "10 epochs" in text[1] and "a 6 x 4 particle swarm" in text[1]
    assert "stops once its best hold-out RMSE has not improved by 0.0001" in text[1]
    s = dataclasses.replace(study_results.settings, swarm_patience=None)
    (_, text) = _sections.title_section(_replace(study_results, settings=s))
    assert "(every swarm runs all its steps)" in text[1]


def test_verdict_section_lists_every_verdict(study_results):
    blocks = _sections.verdict_section(study_results)
    assert _kinds(blocks) == ["h", "table", "p", "list"]
    assert blocks[3][1] == study_results.verdicts and len(blocks[3][1]) == 8
    assert len(blocks[1][1]) == 8


def test_claims_section(study_results):
    blocks = _sections.claims_section(study_results)
    assert _kinds(blocks) == ["h", "p", "list", "table"]
    assert "on the randomised 40/10 splits" in blocks[1][1]
    assert blocks[2][1][0] == (
        "paper protocol: of the paper's 5 claims, 1 reproduced, 3 not reproduced, "
        "1 not testable here."
    )


def test_table3_section_names_the_dtype_and_shows_the_swarm(study_results):
    blocks = _sections.table3_section(study_results)
    assert "trains its candidates in float32 (the trials in float64)" in blocks[1][1]
    assert len(blocks[2][1]) == 4
    assert blocks[3] == (
        "fig",
        "figures/swarm.png",
        "The swarm's best hold-out RMSE per step, and every particle",
    )


def test_fragility_section_with_and_without_a_multi_split_fitness(study_results):
    blocks = _sections.fragility_section(study_results)
    assert "`--search-splits K` adds a search" in blocks[1][1]
    key = SearchKey("paper", "QANN", 3)
    searches = {
        **study_results.searches,
        key: {**study_results.searches[SearchKey("paper", "QANN")], "splits": 3},
    }
    s = make_settings("quick", {"n_train": 40, "n_val": 10, "search_splits": 3})
    blocks = _sections.fragility_section(
        _replace(study_results, searches=searches, settings=s)
    )
    assert blocks[1][1].endswith(
        "The second fitness is the mean hold-out RMSE over 3 random 80/20 splits "
        "of the tuning robots (the first is the paper's split); its swarm stops "
        "like the standardised protocol's, and its trials repeat the randomised "
        "splits at its value."
    )
    trials = study_results.trials
    no_paper = _replace(study_results, trials=trials[trials.protocol != "paper"])
    assert _sections.fragility_section(no_paper) == []


def test_table4_section_per_protocol(study_results):
    blocks = _sections.table4_section(study_results)
    assert _headings(blocks) == [
        "Table 4 analogue: paper protocol",
        "Table 4 analogue: standardised protocol",
    ]
    assert _figures(blocks) == [
        f"figures/{kind}_{protocol}.png"
        for protocol in ("paper", "standardised")
        for kind in ("cost", "predictions", "residuals")
    ]
    assert "(scaled to 10 epochs), mean over the 4 trials" in blocks[1][1]
    s = dataclasses.replace(study_results.settings, protocols=("standardised",))
    blocks = _sections.table4_section(_replace(study_results, settings=s))
    assert _headings(blocks) == ["Table 4 analogue: standardised protocol"]


def test_comparison_section(study_results):
    blocks = _sections.comparison_section(study_results)
    assert _kinds(blocks) == ["h", "table", "fig", "h", "table"]
    assert len(blocks[1][1]) == 8 and len(blocks[4][1]) == 4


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
    assert _kinds(blocks) == ["h", "p", "table", "fig"]
    assert "oracle no robot can run" in blocks[1][1]
    assert len(blocks[2][1]) == 8


def test_robustness_section_only_when_it_ran(study_results):
    blocks = _sections.robustness_section(study_results)
    assert _kinds(blocks) == ["h", "p", "table", "list", "fig"]
    text = blocks[1][1]
    assert (
        "(cornering_front, cornering_rear each x U[0.8, 1.2]; viscous_surge, "
        "viscous_sway, viscous_yaw each x U[0.7, 1.3])"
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
    assert _kinds(health) == ["h", "p", "table"] and len(health[2][1]) == 18
    robots = _sections.robots_section(study_results)
    assert _figures(robots) == ["figures/trajectories.png", "figures/activations.png"]


def test_compute_section_sums_the_time(study_results):
    blocks = _sections.compute_section(study_results)
    items = blocks[1][1]
    assert (
        items[5] == "wall time: 150 s (2.5 min) in 1 invocation, on 2 cores (n_jobs -1)"
    )
    assert items[6] == (
        "fit time of the searches: 40 s; of the 3 trial fits: 8 s (CPU-seconds "
        "over the workers), of which the robustness section's 2 tasks, "
        "simulations included: 6 s"
    )
    phases = blocks[2][1]
    assert phases.commit.tolist() == ["0123456789ab"] * 2
    assert phases["wall [s]"].tolist() == [1.2, 100.0]


def test_compute_section_of_several_invocations_and_of_none(study_results):
    first = study_results.invocations[0]
    second = {**first, "search_splits": 3, "wall_seconds": 30.0, "commit": None}
    blocks = _sections.compute_section(
        _replace(study_results, invocations=[first, second])
    )
    assert blocks[1][1][5] == (
        "wall time: 180 s (3.0 min) in 2 invocations (150 s for invocation 1; "
        "30 s for invocation 2 (--search-splits 3)), on 2 cores (n_jobs -1)"
    )
    assert blocks[2][1].commit.tolist()[-1] == "-"
    blocks = _sections.compute_section(_replace(study_results, invocations=[]))
    assert blocks[1][1][5] == "wall time: 0 s (0.0 min) in 0 invocations"
    assert blocks[2] == ("p", "No work was timed.")


def test_a_section_needs_its_figure(study_results):
    figures = {k: v for k, v in study_results.figures.items() if k != "noise"}
    with pytest.raises(KeyError, match="noise"):
        _sections.noise_section(_replace(study_results, figures=figures))


def test_the_report_renders(study_results):
    md = to_markdown(_sections.report_blocks(study_results))
    assert md.startswith("# QANN vs CANN: identifying robot mass and inertia\n")
    assert md.count("](figures/") == len(study_results.figures)
