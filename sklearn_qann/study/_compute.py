"""What a study ran on and how long it took: config.json's environment and
compute.json's log of every invocation's phases."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from importlib import metadata

from ._store import write_atomic

#: The distributions whose versions config.json records.
DISTRIBUTIONS = (
    "sklearn-qann",
    "scikit-learn",
    "numpy",
    "scipy",
    "pandas",
    "joblib",
    "matplotlib",
)


def commit():
    """The package's git commit (with ``+dirty`` for local changes), or None."""
    here = os.path.dirname(os.path.abspath(__file__))

    def git(*args):
        return subprocess.run(
            ["git", *args],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()

    try:
        head = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None  # an installed copy, or no git
    return head + ("+dirty" if dirty else "") if head else None


def environment():
    """Package versions, the commit, Python and the machine (config.json)."""
    versions = {}
    for dist in DISTRIBUTIONS:
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return {
        "versions": versions,
        "commit": commit(),
        "python": platform.python_version(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.machine(),
            "cpu_count": os.cpu_count(),
        },
    }


class ComputeLog:
    """This invocation's wall time and phases, kept in compute.json as it goes.

    The entry is written when the first work is timed and rewritten after
    every phase (and during the trials, at most every ``every`` seconds), so
    a killed invocation keeps the time of the phases it finished and of its
    trials up to the last update. An invocation that finds
    everything done adds nothing: the file holds the time the folder's work
    took, however many times it was resumed.

    Parameters
    ----------
    out : str
        The study's folder.
    settings : StudySettings
        Its ``search_splits`` is recorded with the entry.
    n_jobs : int or None
        Recorded with the entry.
    every : float, default=30.0
        Seconds between the updates of a running phase.
    """

    def __init__(self, out, settings, n_jobs, every=30.0):
        self.path = os.path.join(out, "compute.json")
        self.start = time.perf_counter()
        self.every = every
        self.phases = {}
        self.entry = {
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "commit": commit(),
            "search_splits": settings.search_splits,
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
        """Write compute.json with this invocation's entry as it is now."""
        self.entry["wall_seconds"] = time.perf_counter() - self.start
        if self._written is None:
            self.invocations.append(self.entry)
        self._written = time.perf_counter()
        write_atomic(
            self.path, json.dumps({"invocations": self.invocations}, indent=2) + "\n"
        )
