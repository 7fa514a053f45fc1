"""``run_study``: the paper's study end to end, resumable, with its report."""

from __future__ import annotations

import contextlib
import io
import json
import os
import platform
import shutil
import subprocess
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

from . import _figures, _findings, _report, _sections
from ._config import StudyError, differing_settings, make_settings
from ._pipeline import (
    default_search_space,
    fitted_network,
    make_identification_pipeline,
)
from ._robustness import plan_robustness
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
    "compute.json",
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


def _commit():
    """The package's git commit (with ``+dirty`` for local changes), or None."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None  # an installed copy, or no git
    return head + ("+dirty" if dirty else "") if head else None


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
        "commit": _commit(),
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


def _search(settings, data, protocol, network, store, work, n_jobs, progress, splits=1):
    """One swarm search, resumed from its record or checkpoint.

    ``splits`` > 1: the fitness is the mean hold-out RMSE over that many
    80/20 splits of the tuning robots (the first is the paper fitness's
    split), and the swarm stops like the standardised protocol's.
    """
    key = f"search_{protocol}_{network}" + (f"_splits{splits}" if splits > 1 else "")
    if store.has(key):
        return store.load(key)
    seed = settings["seed"]
    checkpoint = os.path.join(work, f"{key}.ckpt")
    P = data["tuning"]
    search = {
        "n_particles": settings["n_particles"],
        "n_iterations": settings["n_iterations"],
        # The same swarm and hold-out split for both networks: paired too.
        "random_state": seed_of(seed, "swarm", protocol),
        "cv": ShuffleSplit(
            splits, test_size=0.2, random_state=seed_of(seed, "search-cv")
        ),
        "n_jobs": n_jobs,
        "verbose": int(progress),
        "checkpoint_path": checkpoint,
    }
    if protocol == "standardised" or splits > 1:
        # Our protocols stop a converged swarm; the paper's runs all its steps.
        tol = settings["swarm_tol"]
        if protocol == "paper":  # scores in the targets' units, not sds
            tol *= float(np.mean(P.std(axis=0)))
        search.update(patience=settings["swarm_patience"], tol=tol)
    # Full-batch gd for 5000 epochs is the paper protocol's cost: its swarm
    # trains in search_dtype; L-BFGS's line searches keep float64.
    dtype = settings["search_dtype"] if protocol == "paper" else None
    pipe = make_identification_pipeline(
        network,
        protocol,
        search=search,
        random_state=seed_of(seed, "search-net"),
        max_iter=settings["epochs"],
        dtype=dtype,
    )
    start = time.perf_counter()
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
        "splits": splits,
        "dtype": dtype or "float64",
        "param": param,
        "best_value": float(fitted.best_params_[param]),
        "best_score": float(fitted.best_score_),
        "convergence_curve": fitted.convergence_curve_.tolist(),
        "n_steps": len(fitted.convergence_curve_),
        "stopped_early": bool(fitted.stopped_early_),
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


def _run_trials(tasks, store, n_jobs, progress, log=None, name="trials"):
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
        started = time.perf_counter()
        for record in bar:
            store.save(record["key"], record)
            if log is not None:
                log.tick(name, started)
        if log is not None:
            log.phase(name, time.perf_counter() - started)
    return [store.load(t["key"]) for t in tasks]


def _searches_done(settings, data, store, work, n_jobs, progress, echo, log):
    """Every search of the study: ``{(protocol, network): record}``, and the
    paper protocol's ``search_splits``-split ones, ``{network: record}``."""
    plan = [(p, n, 1) for p in settings["protocols"] for n in ("QANN", "CANN")]
    if settings["search_splits"] and "paper" in settings["protocols"]:
        plan += [("paper", n, settings["search_splits"]) for n in ("QANN", "CANN")]
    searches, split_searches = {}, {}
    for protocol, network, splits in plan:
        solver = "gd" if protocol == "paper" else "lbfgs"
        (param,) = default_search_space(solver, protocol)
        key = f"search_{protocol}_{network}" + (
            f"_splits{splits}" if splits > 1 else ""
        )
        done = store.has(key)
        if progress and not done:
            fitness = f", fitness over {splits} splits" if splits > 1 else ""
            echo(
                f"Tuning {param} of {network}, {protocol} protocol{fitness}, by PSO "
                f"({settings['n_particles']} particles x "
                f"{settings['n_iterations']} steps)"
            )
        start = time.perf_counter()
        record = _search(
            settings, data, protocol, network, store, work, n_jobs, progress, splits
        )
        if not done:
            name = f"search {protocol} {network}" + (
                f", {splits}-split fitness" if splits > 1 else ""
            )
            log.phase(name, time.perf_counter() - start)
        if splits > 1:
            split_searches[network] = record
        else:
            searches[(protocol, network)] = record
    return searches, split_searches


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
    learning_sizes=None,
    learning_trials=None,
    swarm_patience=None,
    swarm_tol=None,
    search_splits=None,
    search_dtype=None,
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
    learning_sizes : list of int, default=None
        The learning curve's training sizes, each at most ``n_train``
        (preset: 25, 50, 100, 200; paper: 25, 50, 100, 200, 500, 1000).
    learning_trials : int, default=None
        The learning curve's paired trials per size (preset: 3; paper: 20;
        at most ``n_trials``); 0 leaves it out.
    swarm_patience : int or None, default=None
        The standardised protocol's swarm stops after this many steps
        without an improvement of ``swarm_tol`` (preset: 5); the paper
        protocol's swarm runs all its steps, as published.
    swarm_tol : float, default=None
        The improvement that counts, in standard deviations of the targets
        (preset: 1e-4).
    search_splits : int, default=None
        0 (preset) or K >= 2: also tune the paper protocol's learning rates
        with a fitness that is the mean hold-out RMSE over K random 80/20
        splits (stopped like the standardised swarm), and run the randomised
        trials at those values. Its work adds to a folder without
        replacing any.
    search_dtype : {"float32", "float64"}, default=None
        The precision the paper protocol's swarms train their candidates in
        (preset: float32); the trials train in float64.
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
        learning_sizes=learning_sizes,
        learning_trials=learning_trials,
        swarm_patience=swarm_patience,
        swarm_tol=swarm_tol,
        search_splits=search_splits,
        search_dtype=search_dtype,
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
    log = ComputeLog(out, settings, n_jobs)
    try:
        with backend:
            t0 = time.perf_counter()
            data = plan_data(settings, n_jobs=n_jobs)
            log.phase("simulate the robots", time.perf_counter() - t0, work=False)
            searches, split_searches = _searches_done(
                settings, data, store, work, n_jobs, progress, echo, log
            )
            tuned = {k: {s["param"]: s["best_value"]} for k, s in searches.items()}
            tuned_splits = {
                n: {s["param"]: s["best_value"]} for n, s in split_searches.items()
            }
            tasks = plan_trials(settings, data, tuned, tuned_splits)
            tasks += plan_robustness(settings, tuned)
            n_new = sum(not store.has(t["key"]) for t in tasks)
            records = _run_trials(
                tasks, store, n_jobs, progress, log, f"trials ({n_new} tasks)"
            )
    finally:
        if client is not None:
            client.close()
    return _write_outputs(
        out,
        settings,
        searches,
        split_searches,
        tasks,
        records,
        start,
        echo,
        progress,
        log.invocations,
    )


class ComputeLog:
    """This invocation's wall time and phases, kept in compute.json as it goes.

    The entry is written when the first work is timed and rewritten after
    every phase (and during the trials, at most every ``every`` seconds), so
    a killed invocation keeps the time of the phases it finished and of its
    trials up to the last update. An invocation that finds
    everything done adds nothing: the file holds the time the folder's work
    took, however many times it was resumed.
    """

    def __init__(self, out, settings, n_jobs, every=30.0):
        self.path = os.path.join(out, "compute.json")
        self.start = time.perf_counter()
        self.every = every
        self.phases = {}
        self.entry = {
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "commit": _commit(),
            "search_splits": settings["search_splits"],
            "n_jobs": n_jobs,
            "cpu_count": os.cpu_count(),
            "wall_seconds": 0.0,
            "phases": self.phases,
        }
        self.invocations = []
        if os.path.exists(self.path):
            with open(self.path) as f:
                self.invocations = json.load(f)["invocations"]
        self._written = None

    def phase(self, name, seconds, *, work=True):
        """Record ``seconds`` of phase ``name``; ``work=False``: only if others."""
        self.phases[name] = seconds
        if work or self._written is not None:
            self.write()

    def tick(self, name, started):
        """Update a running phase, at most every ``every`` seconds."""
        if self._written is None or time.perf_counter() - self._written >= self.every:
            self.phase(name, time.perf_counter() - started)

    def write(self):
        self.entry["wall_seconds"] = time.perf_counter() - self.start
        if self._written is None:
            self.invocations.append(self.entry)
        self._written = time.perf_counter()
        write_atomic(
            self.path, json.dumps({"invocations": self.invocations}, indent=2) + "\n"
        )


def _write_outputs(
    out,
    settings,
    searches,
    split_searches,
    tasks,
    records,
    start,
    echo,
    progress,
    invocations,
):
    trials = pd.DataFrame([row for r in records for row in r["rows"]])
    write_atomic(os.path.join(out, "trials.csv"), trials.to_csv(index=False))
    os.makedirs(os.path.join(out, "cv_results"), exist_ok=True)
    every = {
        **searches,
        **{("paper", n, s["splits"]): s for n, s in split_searches.items()},
    }
    for key, s in every.items():
        name = f"{key[0]}_{key[1]}" + (f"_splits{key[2]}" if len(key) > 2 else "")
        cv = pd.DataFrame(**s["cv_results"])
        path = os.path.join(out, "cv_results", f"{name}.csv")
        write_atomic(path, cv.to_csv(index=False))

    details = {}
    for task, rec in zip(tasks, records):
        if rec["details"] is not None:
            details.setdefault(task["protocol"], {})[task["network"]] = rec["details"]
    figures = _draw(out, settings, searches, trials, details)
    comps = _report.comparisons(trials, settings)
    blocks = _sections.report_blocks(
        settings, searches, split_searches, trials, comps, figures, records, invocations
    )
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
        learning = _findings.learning_findings(trials, settings)
        if learning:
            echo("\nWhere the two networks cross (the learning curve):")
            for line in learning:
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
        split_searches=split_searches,
        comparisons=comps,
        verdicts=verdicts,
        robustness=findings,
        learning=_findings.learning_findings(trials, settings),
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
        figures[f"residuals_{protocol}"] = _figures.residuals(
            d, protocol, path(f"residuals_{protocol}.png")
        )
    figures["swarm"] = _figures.swarm(searches, path("swarm.png"))
    figures["trials"] = _figures.trial_distributions(trials, path("trials.png"))
    figures["noise"] = _figures.noise_sweep(trials, path("noise_sweep.png"))
    learning = _findings.learning_rows(trials, settings)
    if not learning.empty:
        figures["learning"] = _figures.learning_curve(
            learning, path("learning_curve.png")
        )
    if not _report.robustness_rows(trials).empty:
        figures["robustness"] = _figures.robustness(trials, path("robustness.png"))
    return figures
