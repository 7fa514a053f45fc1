"""A study's settings, validated once, and the names its results share.

:class:`StudySettings` is what every part of the study reads; it is made
and checked by :func:`~sklearn_qann.study._config.make_settings` and stored
in ``config.json`` by :meth:`StudySettings.to_dict`. The labels of
``trials.csv``'s ``split`` column are made here too, so that the trials
that write them and the tables that read them agree.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..robot import param_units

#: The networks compared; QANN is ``a`` of every paired difference ``a - b``.
NETWORKS = ("QANN", "CANN")
#: The identified constants, in the order of every (n, 2) parameter table.
TARGETS = ("mass", "inertia")
#: Each target's unit, as the robot's parameters define it.
UNITS = {name: param_units()[name] for name in TARGETS}
#: The label of the trials at the paper's own learning rates.
TABLE3 = "Table 3 rates"
#: The paper's robots: mass and inertia uniform on these ranges.
ROBOT_RANGES = {"mass": (5.0, 20.0), "inertia": (0.1, 0.25)}


@dataclass(frozen=True)
class StudySettings:
    """Every setting of a study (see :data:`~sklearn_qann.study.PRESETS`).

    Lists are tuples here, so that the settings cannot change once
    checked; :meth:`to_dict` gives them back as ``config.json`` holds them.

    Attributes
    ----------
    preset : str
        The preset the settings start from.
    n_train, n_val, n_trials, epochs, n_particles, n_iterations : int
        Robots per randomised split, trials, epochs and the swarm's size.
    noise_mm : tuple of float
        The noise sweep's levels (mm), sorted.
    noise_trials : int
        Trials per noise level, at most ``n_trials``.
    robustness_robots : tuple of (int, int)
        The robustness section's training and test robots per trial.
    robustness_trials : int
        The robustness section's trials (0: left out).
    learning_sizes : tuple of int
        The learning curve's training sizes, sorted.
    learning_trials : int
        The learning curve's trials per size (0: left out).
    swarm_patience : int or None
        Steps without improvement after which our swarms stop.
    swarm_tol : float
        The improvement that counts (standard deviations of the targets).
    search_splits : int
        0, or the splits of the paper protocol's second fitness.
    search_seeds : int
        The network seeds that second fitness averages over as well (1:
        the search's one seed).
    search_dtype : {"float32", "float64"}
        The precision of the paper protocol's swarm candidates.
    swarm_seeds : int
        How many times each swarm search is repeated, each with a seed of
        its own (swarm, hold-out split, network); the randomised trials run
        at every repeat's value.
    protocols : tuple of str
        The protocols run, in :data:`~sklearn_qann.study._pipeline.PROTOCOLS`
        order.
    seed : int
        The study's seed.
    """

    preset: str
    n_train: int
    n_val: int
    n_trials: int
    epochs: int
    n_particles: int
    n_iterations: int
    noise_mm: tuple
    noise_trials: int
    robustness_robots: tuple
    robustness_trials: int
    learning_sizes: tuple
    learning_trials: int
    swarm_patience: int | None
    swarm_tol: float
    search_splits: int
    search_seeds: int
    search_dtype: str
    swarm_seeds: int
    protocols: tuple
    seed: int

    def to_dict(self):
        """The settings as ``config.json`` stores them (tuples as lists)."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = list(value) if isinstance(value, tuple) else value
        return out

    def random_split(
        self, fitness_splits=0, *, fitness_seeds=1, swarm_seed=0, table3=False
    ):
        """The label of the randomised splits' trials in ``trials.csv``.

        Parameters
        ----------
        fitness_splits : int, default=0
            0 or 1: the trials at the swarm's paper fitness (one split);
            K >= 2: those at the K-split fitness's value.
        fitness_seeds : int, default=1
            The network seeds that fitness averages over.
        swarm_seed : int, default=0
            The repeat of the swarm whose values they train at.
        table3 : bool, default=False
            The trials at the paper's own Table 3 learning rates.

        Returns
        -------
        label : str
            ``"200/100 random"``, ``"200/100 random, 3-split fitness"``,
            ``"200/100 random, swarm seed 1"`` or
            ``"200/100 random, Table 3 rates"``.
        """
        label = f"{self.n_train}/{self.n_val} random"
        if fitness_splits > 1:
            label += f", {fitness_splits}-split fitness"
        if fitness_seeds > 1:
            label += f" over {fitness_seeds} seeds"
        if swarm_seed:
            label += f", swarm seed {swarm_seed}"
        if table3:
            label += f", {TABLE3}"
        return label

    @property
    def noise_protocol(self):
        """The protocol of the noise sweep: the standardised one when it runs."""
        return "standardised" if "standardised" in self.protocols else "paper"


#: The names of the settings, in their order (``run_study``'s keywords).
SETTING_NAMES = tuple(f.name for f in fields(StudySettings))


def is_randomised(split):
    """Whether trials of ``split`` (a trials.csv label) draw their own split."""
    return " random" in split


def is_main_random(split):
    """The randomised split at the swarm's paper fitness (Table 4's rows)."""
    return split.endswith(" random")
