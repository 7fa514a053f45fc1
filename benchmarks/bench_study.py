"""Estimate the paper preset's wall time from a scaled-down run of it.

Runs ``run_study("paper", ...)`` with the paper's data sizes and epochs but
few trials and a small swarm, serially (``n_jobs=1``) so that each record's
seconds are one core's, then extrapolates every phase to the full preset
(100 trials, 50 x 100 swarm, 4 noise levels x 10 trials) and divides by the
cores. Two search figures are printed: from the mean cost of the candidates
this small swarm happened to draw (many stop early when they diverge or
stall), and the worst case where every candidate runs all 5000 epochs on
80 % of the data (at the trial fits' cost per epoch).

    python benchmarks/bench_study.py [--trials 2] [--particles 4] [--iterations 2]
"""

import argparse
import json
import os
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from sklearn_qann.study import PRESETS, run_study


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--particles", type=int, default=4)
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--cores", type=int, default=os.cpu_count())
    args = parser.parse_args()
    paper = PRESETS["paper"]
    out = Path(tempfile.mkdtemp()) / "study"
    start = time.perf_counter()
    run_study(
        "paper",
        out=out,
        n_trials=args.trials,
        n_particles=args.particles,
        n_iterations=args.iterations,
        noise_mm=[0.0, 1.0],
        noise_trials=1,
        n_jobs=1,
        progress=False,
    )
    wall = time.perf_counter() - start
    records = [
        json.loads(p.read_text()) for p in (out / "_work" / "records").glob("*.json")
    ]
    searches = {r["key"]: r for r in records if r["key"].startswith("search_")}
    trials = defaultdict(list)
    per_epoch = defaultdict(list)  # seconds per epoch of the random trials' fits
    for r in records:
        if r["key"].startswith("search_"):
            continue
        head, protocol, network = r["key"].split("_")[:3]
        kind = head.split("-")[0].rstrip("0123456789")  # random-seed1 -> random
        trials[(kind, protocol, network)].append(r["seconds"])
        rows = r.get("rows") or [{}]
        n_iter = rows[0].get("n_iter")
        if kind == "random" and n_iter:
            per_epoch[(protocol, network)].append(r["seconds"] / n_iter)

    n_cand = args.particles * args.iterations + 1  # + the refit
    full_cand = paper["n_particles"] * paper["n_iterations"] + 1
    print(
        f"scaled run: {wall:.0f} s wall, n_jobs=1, {args.trials} trials, "
        f"{args.particles} x {args.iterations} swarm\n"
    )
    print(
        f"{'phase':<38} {'measured s':>10} {'per unit s':>10} {'paper x':>8} {'CPU s':>9}"
    )
    total_mean = total_worst = 0.0
    for key, s in sorted(searches.items()):
        _, protocol, network = key.split("_")[:3]
        per = s["seconds"] / n_cand
        # Every swarm may run all its steps: the upper end of its cost.
        full = per * full_cand
        epoch = max(per_epoch.get((protocol, network), [0.0]))
        worst = 0.8 * epoch * paper["epochs"] * full_cand
        total_mean += full
        total_worst += max(full, worst)
        print(
            f"{key.removeprefix('search_'):<38} {s['seconds']:>10.1f} "
            f"{per:>10.2f} {full_cand:>8} {full:>9.0f}  (worst case {worst:.0f})"
        )
    # Each kind's tasks at the paper's scale, per task of the scaled run.
    scale = {
        "random": paper["n_trials"] / args.trials,
        "50-21": paper["n_trials"] / args.trials,
        "learning": paper["learning_trials"]
        / min(paper["learning_trials"], args.trials),
        "noise": len(paper["noise_mm"]) * paper["noise_trials"] / 2,
    }
    for (kind, protocol, network), secs in sorted(trials.items()):
        factor = scale.get(kind, 1.0)
        full = sum(secs) * factor
        total_mean += full
        total_worst += full
        print(
            f"{kind + ' ' + protocol + ' ' + network:<38} {sum(secs):>10.1f} "
            f"{sum(secs) / len(secs):>10.2f} {factor:>8.0f} {full:>9.0f}"
        )
    print(
        f"\npaper preset, {args.cores} cores: about {total_mean / args.cores / 3600:.1f} h "
        f"from the drawn candidates, at most {total_worst / args.cores / 3600:.1f} h "
        "if every candidate runs all epochs"
    )


if __name__ == "__main__":
    main()
