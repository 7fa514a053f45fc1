"""``run_study``: the paper's study end to end, resumable, with its report."""

from __future__ import annotations

import contextlib
import io
import json
import os
import platform
import shutil
import time
import warnings
from importlib import metadata

import joblib
import numpy as np
import pandas as pd
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import ShuffleSplit
from sklearn.utils import Bunch
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from . import _figures, _report
from ._config import StudyError, differing_settings, make_settings
from ._pipeline import (
    default_search_space,
    fitted_network,
    make_identification_pipeline,
)
from ._robustness import MISMATCH, plan_robustness
from ._trials import (
    RecordStore,
    derived_seeds,
    plan_data,
    plan_trials,
    run_task,
    seed_of,
    write_atomic,
)

#: What the study writes into its folder (and ``fresh=True`` removes).
OUTPUTS = (
    "_work",
    "figures",
    "cv_results",
    "config.json",
    "trials.csv",
    "report.md",
    "report.html",
)


def _check_out(out):
    out = os.path.abspath(os.fspath(out))
    if os.path.exists(out) and not os.path.isdir(out):
        raise StudyError(f"out: {out!r} is a file, not a folder.")
    parent = os.path.dirname(out)
    while parent and not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if parent and not os.path.isdir(parent):
        raise StudyError(f"out: {parent!r} is a file, not a folder.")
    return out


def _environment():
    versions = {}
    for dist in (
        "sklearn-qann",
        "scikit-learn",
        "numpy",
        "scipy",
        "pandas",
        "joblib",
        "matplotlib",
    ):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return {
        "versions": versions,
        "python": platform.python_version(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.machine(),
            "cpu_count": os.cpu_count(),
        },
    }


def _claim_folder(out, settings, fresh):
    """Refuse another study's folder unless ``fresh``; write config.json."""
    config = os.path.join(out, "config.json")
    if os.path.exists(config):
        with open(config) as f:
            old = json.load(f).get("settings")
        changed = differing_settings(old, settings)
        if changed and not fresh:
            raise StudyError(
                f"out: {out!r} holds another study (different {', '.join(changed)}); "
                "pass --fresh (fresh=True) to replace it, or choose another --out."
            )
    if fresh:
        for name in OUTPUTS:
            path = os.path.join(out, name)
            if os.path.isdir(path):
                shutil.rmtree(path)
            elif os.path.exists(path):
                os.unlink(path)
    os.makedirs(os.path.join(out, "_work"), exist_ok=True)
    text = json.dumps(
        {
            "settings": settings,
            "seeds": derived_seeds(settings),
            "environment": _environment(),
        },
        indent=2,
    )
    write_atomic(config, text + "\n")


def _search(settings, data, protocol, network, store, work, n_jobs, progress):
    key = f"search_{protocol}_{network}"
    if store.has(key):
        return store.load(key)
    seed = settings["seed"]
    checkpoint = os.path.join(work, f"{key}.ckpt")
    search = {
        "n_particles": settings["n_particles"],
        "n_iterations": settings["n_iterations"],
        # The same swarm and hold-out split for both networks: paired too.
        "random_state": seed_of(seed, "swarm", protocol),
        "cv": ShuffleSplit(1, test_size=0.2, random_state=seed_of(seed, "search-cv")),
        "n_jobs": n_jobs,
        "verbose": int(progress),
        "checkpoint_path": checkpoint,
    }
    pipe = make_identification_pipeline(
        network,
        protocol,
        search=search,
        random_state=seed_of(seed, "search-net"),
        max_iter=settings["epochs"],
    )
    start = time.perf_counter()
    P = data["tuning"]
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        # The per-step "Fitting ..." lines and unconverged fits are expected.
        warnings.simplefilter("ignore", ConvergenceWarning)
        with threadpool_limits(1):
            pipe.fit(P, P)
    fitted = fitted_network(pipe)
    (param,) = fitted.param_space
    results = fitted.cv_results_
    cv = pd.DataFrame(results).drop(columns="params")
    cv.insert(0, "params", [json.dumps(p) for p in results["params"]])
    record = {
        "key": key,
        "protocol": protocol,
        "network": network,
        "param": param,
        "best_value": float(fitted.best_params_[param]),
        "best_score": float(fitted.best_score_),
        "convergence_curve": fitted.convergence_curve_.tolist(),
        "values": [float(p[param]) for p in results["params"]],
        "scores": np.asarray(results["mean_test_score"], dtype=float).tolist(),
        "n_diverged": int(np.sum(results["diverged"])),
        "n_collapsed": int(np.sum(results["collapsed"])),
        "cv_results": json.loads(cv.to_json(orient="split", double_precision=15)),
        "seconds": time.perf_counter() - start,
    }
    store.save(key, record)
    if os.path.exists(checkpoint):
        os.unlink(checkpoint)
    return record


def _run_trials(tasks, store, n_jobs, progress):
    pending = [t for t in tasks if not store.has(t["key"])]
    # The longest tasks start first, so that none trails alone at the end;
    # the records are read back in the order of ``tasks``.
    pending.sort(key=lambda t: -t.get("priority", 0))
    if pending:
        results = joblib.Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
            joblib.delayed(run_task)(t) for t in pending
        )
        bar = tqdm(
            results, total=len(pending), desc="trials", unit="fit", disable=not progress
        )
        for record in bar:
            store.save(record["key"], record)
    return [store.load(t["key"]) for t in tasks]


def _searches_done(settings, data, store, work, n_jobs, progress, echo):
    searches = {}
    for protocol in settings["protocols"]:
        for network in ("QANN", "CANN"):
            solver = "gd" if protocol == "paper" else "lbfgs"
            (param,) = default_search_space(solver, protocol)
            if progress and not store.has(f"search_{protocol}_{network}"):
                echo(
                    f"Tuning {param} of {network}, {protocol} protocol, by PSO "
                    f"({settings['n_particles']} particles x "
                    f"{settings['n_iterations']} steps)"
                )
            searches[(protocol, network)] = _search(
                settings, data, protocol, network, store, work, n_jobs, progress
            )
    return searches


def run_study(
    preset="quick",
    *,
    out="sklearn-qann-study",
    n_trials=None,
    n_train=None,
    n_val=None,
    epochs=None,
    n_particles=None,
    n_iterations=None,
    noise_mm=None,
    noise_trials=None,
    robustness_robots=None,
    robustness_trials=None,
    protocols=None,
    seed=None,
    n_jobs=None,
    scheduler=None,
    fresh=False,
    progress=True,
    echo=print,
):
    """Run the paper's study, beyond it, and write its report into ``out``.

    Each network's learning rate (L2 penalty for L-BFGS) is tuned by
    :class:`~sklearn_qann.PSOSearchCV` on robots of its own; then both
    networks are trained in paired trials, each with its own seed and its own
    randomised train/validation split, under both protocols; then on the
    paper's 50/21 grid split; then in a sensor-noise sweep beside least
    squares; then, on robots whose tyres and damping are not the nominal
    ones, trained on nominal robots against trained with randomised
    constants (the robustness section). The report compares QANN with CANN
    over the trials.

    Every finished search and trial is saved when it ends: rerunning the same
    study into the same folder skips them and writes identical
    ``trials.csv``, ``config.json`` and ``cv_results``; a killed study loses
    only the fits in flight.

    Parameters
    ----------
    preset : {"quick", "paper"}, default="quick"
        ``"quick"``: 200/100 robots, 10 trials, 1000 epochs, a 6 x 4 swarm,
        a few minutes. ``"paper"``: 1000/100 robots, 100 trials, 5000
        epochs, the paper's 50 x 100 swarm.
    out : str or path-like, default="sklearn-qann-study"
        The output folder.
    n_trials, n_train, n_val, epochs, n_particles, n_iterations : int, default=None
        Override the preset (None keeps it).
    noise_mm : float or list of float, default=None
        The noise sweep's position-noise levels in mm (preset: 0, 0.1, 1, 5).
    noise_trials : int, default=None
        Trials per noise level (at most ``n_trials``).
    robustness_robots : (int, int), default=None
        The robustness section's training and test robots per trial
        (preset: 200, 100; paper: 1000, 200).
    robustness_trials : int, default=None
        The robustness section's trials (preset: 3; paper: 5); 0 leaves the
        section out.
    protocols : {"both", "paper", "standardised"} or list, default=None
        Which protocols (preset: both).
    seed : int, default=None
        The study's seed (preset: 0); every other seed derives from it.
    n_jobs : int, default=None
        Parallel fits (joblib); -1 uses every core.
    scheduler : str, default=None
        Address of a dask.distributed scheduler: the fits then run on its
        cluster through joblib's dask backend.
    fresh : bool, default=False
        Replace a study of another configuration in ``out`` (and start this
        one over) instead of refusing.
    progress : bool, default=True
        Progress bars (tqdm, on stderr) and the summary.
    echo : callable, default=print
        Where the summary lines go.

    Returns
    -------
    result : Bunch
        ``trials`` (the DataFrame of ``trials.csv``), ``searches``,
        ``comparisons`` (one dict per split, protocol and target),
        ``verdicts`` (their sentences), ``robustness`` (the robustness
        section's sentences), ``settings``, ``report`` (the path of
        report.md), ``figures`` (paths) and ``seconds``.

    Raises
    ------
    StudyError
        A bad setting, an ``out`` that is a file, or a folder holding
        another study; nothing has been written then.
    """
    start = time.perf_counter()
    settings = make_settings(
        preset,
        n_trials=n_trials,
        n_train=n_train,
        n_val=n_val,
        epochs=epochs,
        n_particles=n_particles,
        n_iterations=n_iterations,
        noise_mm=noise_mm,
        noise_trials=noise_trials,
        robustness_robots=robustness_robots,
        robustness_trials=robustness_trials,
        protocols=protocols,
        seed=seed,
    )
    out = _check_out(out)
    client = None
    if scheduler is not None:
        try:
            from dask.distributed import Client
        except ImportError:  # pragma: no cover - depends on the install
            raise StudyError(
                "scheduler: dask.distributed is not installed "
                "(pip install 'sklearn-qann[dask]')."
            ) from None
        client = Client(scheduler)
    _claim_folder(out, settings, fresh)
    work = os.path.join(out, "_work")
    store = RecordStore(os.path.join(work, "records"))
    backend = (
        joblib.parallel_config(backend="dask") if client else contextlib.nullcontext()
    )
    try:
        with backend:
            data = plan_data(settings, n_jobs=n_jobs)
            searches = _searches_done(
                settings, data, store, work, n_jobs, progress, echo
            )
            tuned = {k: {s["param"]: s["best_value"]} for k, s in searches.items()}
            tasks = plan_trials(settings, data, tuned)
            tasks += plan_robustness(settings, tuned)
            records = _run_trials(tasks, store, n_jobs, progress)
    finally:
        if client is not None:
            client.close()
    return _write_outputs(
        out, settings, searches, tasks, records, start, echo, progress
    )


def _write_outputs(out, settings, searches, tasks, records, start, echo, progress):
    trials = pd.DataFrame([row for r in records for row in r["rows"]])
    write_atomic(os.path.join(out, "trials.csv"), trials.to_csv(index=False))
    os.makedirs(os.path.join(out, "cv_results"), exist_ok=True)
    for (protocol, network), s in searches.items():
        cv = pd.DataFrame(**s["cv_results"])
        path = os.path.join(out, "cv_results", f"{protocol}_{network}.csv")
        write_atomic(path, cv.to_csv(index=False))

    details = {}
    for task, rec in zip(tasks, records):
        if rec["details"] is not None:
            details.setdefault(task["protocol"], {})[task["network"]] = rec["details"]
    figures = _draw(out, settings, searches, trials, details)
    comps = _report.comparisons(trials, settings)
    blocks = _blocks(settings, searches, trials, comps, figures, records)
    write_atomic(os.path.join(out, "report.md"), _report.to_markdown(blocks))
    write_atomic(
        os.path.join(out, "report.html"),
        _report.to_html(blocks, out, "sklearn-qann study"),
    )
    verdicts = [c["verdict"] for c in comps]
    findings = _report.robustness_findings(trials)
    seconds = time.perf_counter() - start
    if progress:
        echo("")
        for line in verdicts:
            echo(line)
        if findings:
            echo("\nRobustness to constants the identifier does not know:")
            for line in findings:
                echo(line)
        echo(
            f"\nReport: {os.path.join(out, 'report.md')} (and report.html); "
            f"{len(records)} trial fits, {seconds:.0f} s."
        )
    return Bunch(
        trials=trials,
        searches=searches,
        comparisons=comps,
        verdicts=verdicts,
        robustness=findings,
        settings=settings,
        report=os.path.join(out, "report.md"),
        figures=figures,
        seconds=seconds,
    )


def _draw(out, settings, searches, trials, details):
    folder = os.path.join(out, "figures")
    os.makedirs(folder, exist_ok=True)

    def path(name):
        return os.path.join(folder, name)

    figures = {
        "activations": _figures.activations(path("activations.png")),
        "trajectories": _figures.trajectories(path("trajectories.png")),
    }
    for protocol, d in details.items():
        figures[f"cost_{protocol}"] = _figures.cost_curves(
            d, protocol, path(f"cost_curves_{protocol}.png")
        )
        figures[f"predictions_{protocol}"] = _figures.predictions(
            d, protocol, path(f"predictions_{protocol}.png")
        )
    figures["swarm"] = _figures.swarm(searches, path("swarm.png"))
    figures["trials"] = _figures.trial_distributions(trials, path("trials.png"))
    figures["noise"] = _figures.noise_sweep(trials, path("noise_sweep.png"))
    if not _report.robustness_rows(trials).empty:
        figures["robustness"] = _figures.robustness(trials, path("robustness.png"))
    return figures


def _blocks(settings, searches, trials, comps, figures, records):
    s = settings
    rel = {k: os.path.join("figures", os.path.basename(v)) for k, v in figures.items()}
    blocks = [
        ("h", 1, "QANN vs CANN: identifying robot mass and inertia"),
        (
            "p",
            (
                f"Preset {s['preset']!r}, seed {s['seed']}: {s['n_trials']} paired trials "
                f"per protocol on randomised {s['n_train']}/{s['n_val']} splits of "
                f"{s['n_train'] + s['n_val']} simulated robots (mass U[5, 20] kg, yaw "
                f"inertia U[0.1, 0.25] kg m^2), {s['epochs']} epochs, learning rates "
                f"tuned by a {s['n_particles']} x {s['n_iterations']} particle swarm. "
                "Reproduction of Numbi, Fazilat & Zioui, Mathematics 2025, 13, 2856."
            ),
        ),
        ("h", 2, "Verdict"),
        (
            "p",
            (
                "QANN - CANN paired differences of validation RMSE (lower is better). "
                "Over randomised splits the verdict rests on Nadeau & Bengio's corrected "
                "resampled t-test (training sets overlap between trials); on the fixed "
                "50/21 split on the Wilcoxon signed-rank test. Significance at 5 %."
            ),
        ),
        ("list", [c["verdict"] for c in comps]),
        ("h", 2, "Table 3 analogue: architecture and tuned learning rates"),
        (
            "p",
            (
                "The swarm tunes on its own robots (not the trials'), scoring one 80/20 "
                "hold-out split by RMSE (the paper's fitness): in the targets' units "
                "under the paper protocol, in standardised units under the standardised "
                "one. L-BFGS has no learning rate: under the standardised protocol the "
                "swarm tunes its L2 penalty alpha."
            ),
        ),
        ("table", _report.table3(searches)),
        (
            "fig",
            rel["swarm"],
            "The swarm's best hold-out RMSE per step, and every particle",
        ),
    ]
    for protocol in s["protocols"]:
        blocks += [
            ("h", 2, f"Table 4 analogue: {protocol} protocol"),
            (
                "p",
                (
                    f"Training RMSE at the epochs of Table 4 (scaled to {s['epochs']} "
                    f"epochs), mean over the {s['n_trials']} trials, and validation RMSE, "
                    "beside the paper's published numbers (they are for 5000 epochs on "
                    "1000/100 robots and unnormalised data). The mean predictor's "
                    "validation RMSE is the floor: a model at or above it learned nothing."
                ),
            ),
            ("table", _report.table4(trials, protocol, s["epochs"])),
            (
                "fig",
                rel[f"cost_{protocol}"],
                f"Cost per epoch, trial 0, {protocol} protocol (paper Fig. 7)",
            ),
            (
                "fig",
                rel[f"predictions_{protocol}"],
                f"Predicted against actual, trial 0, {protocol} protocol (Figs. 8-10)",
            ),
        ]
    blocks += [
        ("h", 2, "QANN against CANN over the trials"),
        ("table", _report.comparison_table(comps)),
        ("fig", rel["trials"], "Validation RMSE over the trials"),
        ("h", 3, "Convergence: epochs to a training R^2 of 0.99"),
        ("table", _report.convergence_table(trials)),
        ("h", 2, "Sensor noise: networks and least squares on the same robots"),
        (
            "p",
            (
                "Position noise of the given sd on every sample. Networks: trained and "
                "validated on noisy features. Least squares (identify_least_squares, "
                "Savitzky-Golay window tuned to the noise) on the validation robots' "
                "logs with the very same noise, twice: 'least squares (true forces: "
                "oracle)' is given the simulation's generalised forces, tyre forces "
                "included, computed from the true state; no robot measures them, so "
                "it is an oracle no robot can run. 'least squares (logged commands)' "
                "rebuilds the forces from the logged drive force and steering angle "
                "through the tyre model at the measured velocities, as a robot's log "
                "allows; with the tyres known exactly here, its extra error is the "
                "measurement noise in those velocities."
            ),
        ),
        ("table", _report.noise_table(trials)),
        ("fig", rel["noise"], "Validation RMSE against sensor noise"),
        *_robustness_blocks(settings, trials, rel),
        ("h", 2, "Fit health"),
        (
            "p",
            (
                "Diverged: the loss stopped being finite or grew a million-fold; "
                "collapsed: an output's predictions were constant or no better than the "
                "mean. Such fits stay in the statistics with their honest errors."
            ),
        ),
        ("table", _report.health_table(trials)),
        ("h", 2, "The robots and the activations"),
        ("fig", rel["trajectories"], "Desired and actual paths (paper Fig. 6)"),
        ("fig", rel["activations"], "Activations and derivatives (paper Figs. 3-5)"),
        ("h", 2, "Files and compute"),
        (
            "list",
            [
                "trials.csv: one row per trial, network and protocol, every metric",
                "config.json: the settings, package versions and machine",
                "cv_results/: each search's cv_results_",
                "figures/: the PNG figures",
                f"fit time of the searches: {sum(x['seconds'] for x in searches.values()):.0f} s; "
                f"of the {len(records)} trial fits: {sum(r['seconds'] for r in records):.0f} s "
                f"(CPU-seconds over the workers), {_robustness_seconds(records)}",
            ],
        ),
    ]
    return blocks


def _robustness_seconds(records):
    """The robustness section's share of the trial fits' time, in words."""
    own = [r for r in records if r["key"].startswith("robustness_")]
    return (
        f"of which the robustness section's {len(own)} tasks, simulations "
        f"included: {sum(r['seconds'] for r in own):.0f} s"
    )


def _count(n, noun):
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _factor_ranges():
    """:data:`MISMATCH` in words, grouped by range."""
    groups = {}
    for name, span in MISMATCH.items():
        groups.setdefault(span, []).append(name)
    return "; ".join(
        f"{', '.join(names)} each x U[{low:g}, {high:g}]"
        for (low, high), names in groups.items()
    )


def _robustness_blocks(settings, trials, rel):
    """The robustness section: its text, table, sentences and figure."""
    if _report.robustness_rows(trials).empty:
        return []
    n_train, n_test = settings["robustness_robots"]
    tuned = "standardised" in settings["protocols"]
    return [
        ("h", 2, "Robustness: constants the identifier does not know"),
        (
            "p",
            (
                "Every robot above has the nominal constants except mass and inertia; "
                "a real robot's tyres and damping are not known that well. Here the "
                "test robots are mismatched: each constant drawn apart, as a factor "
                f"of its nominal value ({_factor_ranges()}). Each network, under the "
                "standardised protocol (StandardScaler on features and targets, "
                "L-BFGS, "
                + (
                    "the L2 penalty the swarm tuned for that protocol"
                    if tuned
                    else "its default L2 penalty"
                )
                + f"), is trained on {n_train} robots with the nominal constants, or "
                "on the same robots with constants drawn like the test robots' "
                f"(randomised training), and tested on {n_test} mismatched robots; "
                "the nominal-trained network on the same test robots with nominal "
                "constants is the reference. Paper features: the 20-window position "
                "RMSE; rich: along-track, cross-track and heading error, the mean "
                "and the RMS of each per window. All features are noise-free: the "
                "point is the mismatch, not the noise. "
                f"{_count(settings['robustness_trials'], 'trial')}, each with "
                "robots and a seed of its own, shared by its conditions; mean ± sd "
                "over the trials, bias = mean of predicted - true."
            ),
        ),
        ("table", _report.robustness_table(trials)),
        ("list", _report.robustness_findings(trials)),
        (
            "fig",
            rel["robustness"],
            "Validation RMSE per condition: nominal against randomised training",
        ),
    ]
