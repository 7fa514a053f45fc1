"""The study's units of work: seeds, searches and trial tasks, and their keys.

Every search and every trial task is saved as one record under its key
(:class:`~sklearn_qann.study._store.RecordStore`), so the keys are made
here, once: a rerun finds a finished record under the same key and skips
its work.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from ._settings import NETWORKS, StudySettings


def seed_of(seed, *keys):
    """A reproducible 32-bit seed for one use (``keys``) of the study's seed.

    Parameters
    ----------
    seed : int
        The study's seed.
    *keys : object
        What the seed is for, e.g. ``("trial", 3)``; each by its ``str``.

    Returns
    -------
    seed : int
    """
    words = [seed] + [zlib.crc32(str(k).encode()) for k in keys]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def derived_seeds(settings: StudySettings):
    """Every seed the study derives from ``settings.seed`` (for config.json)."""
    seed = settings.seed
    return {
        "pool": seed_of(seed, "pool"),
        "splits": seed_of(seed, "splits"),
        "tuning": seed_of(seed, "tuning"),
        "search_cv": seed_of(seed, "search-cv"),
        "search_network": seed_of(seed, "search-net"),
        "swarm": {p: seed_of(seed, "swarm", p) for p in settings.protocols},
        "swarm_repeats": [
            {
                "swarm": {p: seed_of(seed, "swarm", p, k) for p in settings.protocols},
                "search_cv": seed_of(seed, "search-cv", k),
                "search_network": seed_of(seed, "search-net", k),
            }
            for k in range(1, settings.swarm_seeds)
        ],
        "trials": [seed_of(seed, "trial", j) for j in range(settings.n_trials)],
        "robustness": [
            seed_of(seed, "robustness", j) for j in range(settings.robustness_trials)
        ],
    }


@dataclass(frozen=True)
class SearchKey:
    """One swarm search: a protocol, a network, its fitness and its robots.

    Attributes
    ----------
    protocol : {"paper", "standardised"}
    network : {"QANN", "CANN"}
    splits : int, default=1
        The hold-out splits the fitness averages over: 1 is the paper's.
    seed : int, default=0
        Which repeat of the search (``swarm_seeds``): each has its own
        swarm, hold-out split and network seed.
    seeds : int, default=1
        The network seeds the fitness averages over as well (with
        ``splits`` > 1).
    size : int, default=0
        0: the search tunes on all the tuning robots. n > 0: on the first n
        of them, with the fitness averaged over :data:`SIZE_SPLITS` splits
        (the penalty of the learning curve and of the 50/21 split at that
        training size).
    """

    protocol: str
    network: str
    splits: int = 1
    seed: int = 0
    size: int = 0
    seeds: int = 1

    @property
    def name(self):
        """``paper_QANN`` (``_splits3``, ``_seed1``, ``_n50`` added): the
        cv_results file's stem."""
        name = f"{self.protocol}_{self.network}"
        if self.splits > 1:
            name += f"_splits{self.splits}"
        if self.seeds > 1:
            name += f"_seeds{self.seeds}"
        if self.seed:
            name += f"_seed{self.seed}"
        if self.size:
            name += f"_n{self.size}"
        return name

    @property
    def record_key(self):
        """The key of the search's record."""
        return f"search_{self.name}"

    @property
    def label(self):
        """The search in words, as the compute log names its phase."""
        label = f"search {self.protocol} {self.network}"
        if self.splits > 1:
            label += f", {self.splits}-split fitness"
        if self.seeds > 1:
            label += f" over {self.seeds} network seeds"
        if self.seed:
            label += f", swarm seed {self.seed}"
        if self.size:
            label += f", {self.size} robots"
        return label


#: Hold-out splits of the fitness of a search on a few robots (``size``).
SIZE_SPLITS = 5
#: Particles of a search on a few robots: its fits are many and noisy.
SIZE_PARTICLES = 10
#: The 50/21 trials' training robots (a 10 x 5 grid).
GRID_TRAIN = 50


def tuned_sizes(settings: StudySettings):
    """The training sizes whose standardised penalty is tuned on its own.

    The learning curve's sizes up to a quarter of ``n_train`` and the 50/21
    trials' :data:`GRID_TRAIN` training robots (when there are that many
    tuning robots); larger sets use the penalty tuned on the ``n_train``
    tuning robots (their fitness trains on 80 % of them).
    """
    if "standardised" not in settings.protocols:
        return []
    sizes = set()
    if settings.learning_trials:
        sizes = {n for n in settings.learning_sizes if n <= settings.n_train // 4}
    if GRID_TRAIN <= settings.n_train:
        sizes.add(GRID_TRAIN)
    return sorted(sizes)


def search_keys(settings: StudySettings):
    """Every search of the study, in the order they run.

    One per protocol and network at the paper's fitness, for each of the
    ``swarm_seeds`` repeats; then, with ``search_splits`` and the paper
    protocol, one per network at the ``search_splits``-split fitness; then
    one per network and size of :func:`tuned_sizes` (standardised).
    """
    keys = [
        SearchKey(p, n, seed=k)
        for k in range(settings.swarm_seeds)
        for p in settings.protocols
        for n in NETWORKS
    ]
    if settings.search_splits and "paper" in settings.protocols:
        keys += [
            SearchKey("paper", n, settings.search_splits, seeds=settings.search_seeds)
            for n in NETWORKS
        ]
    keys += [
        SearchKey("standardised", n, size=size)
        for size in tuned_sizes(settings)
        for n in NETWORKS
    ]
    return keys


def one_split(searches):
    """The main searches: the paper's one-split fitness on all the tuning
    robots, first repeat, in their order."""
    return {
        key: s
        for key, s in searches.items()
        if key.splits == 1 and key.seed == 0 and key.size == 0
    }


@dataclass(frozen=True, eq=False)
class Task:
    """One trial task: what a runner needs to fit and score it.

    Attributes
    ----------
    kind : str
        Which runner fits it (:data:`~sklearn_qann.study._execute.RUNNERS`).
    split : str
        Its rows' ``split`` in ``trials.csv``.
    protocol : str
        The protocol of its fits.
    network : str
        The network, or the networks its rows hold joined by ``+``.
    trial : int
        The trial number.
    seed : int
        The networks' seed (``seed_of(seed, "trial", trial)``).
    noise_mm : float
        The sensor noise of its robots' simulation.
    epochs : int
        The networks' ``max_iter``.
    params : dict
        The tuned parameters of its network, or per network.
    data : dict
        Its robots and features, as its runner reads them.
    variant : str, default=""
        What sets it apart from the kind's other tasks in its key: a
        feature set, a fitness or a training size.
    details : bool, default=False
        Whether its record keeps the fit's curves and predictions.
    priority : int, default=0
        Higher starts first.
    swarm_seed : int or None, default=0
        The repeat of the swarm search whose values it trains at (None:
        values no swarm tuned).
    """

    kind: str
    split: str
    protocol: str
    network: str
    trial: int
    seed: int
    noise_mm: float
    epochs: int
    params: dict
    data: dict = field(repr=False)
    variant: str = ""
    details: bool = False
    priority: int = 0
    swarm_seed: int | None = 0

    @property
    def key(self):
        """The key of the task's record."""
        kind = self.kind.replace("/", "-") + self.variant
        return (
            f"{kind}_{self.protocol}_{self.network}"
            f"_noise{self.noise_mm:g}_trial{self.trial:03d}"
        )

    def row(self, network, protocol, n_train, n_val):
        """The columns every row of this task starts with.

        Parameters
        ----------
        network, protocol : str
            The row's method and protocol (``"-"`` for least squares).
        n_train, n_val : int
            The robots it was fitted on and scored on.

        Returns
        -------
        row : dict
        """
        return {
            "split": self.split,
            "protocol": protocol,
            "network": network,
            "trial": self.trial,
            "seed": self.seed,
            "noise_mm": self.noise_mm,
            "swarm_seed": np.nan if self.swarm_seed is None else self.swarm_seed,
            "n_train": n_train,
            "n_val": n_val,
        }
