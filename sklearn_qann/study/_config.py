"""The study's presets and the validation of its settings."""

from __future__ import annotations

import math
import numbers

from ._pipeline import PROTOCOLS
from ._settings import SETTING_NAMES, StudySettings

#: Every setting of a study; a preset fills them all. The 50/21 split runs
#: ``n_trials`` trials too; the noise sweep ``min(noise_trials, n_trials)``;
#: the robustness section ``robustness_trials`` (0: left out), each on
#: ``robustness_robots`` = [training robots, test robots] of its own; the
#: learning curve ``min(learning_trials, n_trials)`` trials (0: left out) at
#: each of ``learning_sizes`` training robots (at most ``n_train``). Every
#: swarm stops once its best hold-out RMSE (in standard deviations of the
#: targets) has not improved by ``swarm_tol`` in ``swarm_patience`` steps
#: (0 or None: all ``n_iterations`` steps, as the paper ran them; at 5000 full
#: epochs a step of the paper protocol's swarm costs 7-20 s on 2 cores).
#: Each search runs ``swarm_seeds`` times, with seeds of its own.
#: ``search_splits`` >= 2 adds a search of the paper protocol whose fitness
#: is the mean over that many hold-out splits (0: left out), and with
#: ``search_seeds`` >= 2 over that many network seeds too.
#: The paper protocol's swarms train their candidates in ``search_dtype``
#: (float32: the same picks as float64 at a third of the time); every trial
#: trains in float64.
PRESETS = {
    "quick": {
        "n_train": 200,
        "n_val": 100,
        "n_trials": 10,
        "epochs": 1000,
        "n_particles": 6,
        "n_iterations": 4,
        "noise_mm": [0.0, 0.1, 1.0, 5.0],
        "noise_trials": 3,
        "robustness_robots": [200, 100],
        "robustness_trials": 3,
        "learning_sizes": [25, 50, 100, 200],
        "learning_trials": 3,
        "swarm_patience": 5,
        "swarm_tol": 1e-4,
        "search_splits": 0,
        "search_seeds": 1,
        "search_dtype": "float32",
        "swarm_seeds": 2,
        "protocols": list(PROTOCOLS),
        "seed": 0,
    },
    "paper": {
        "n_train": 1000,
        "n_val": 100,
        "n_trials": 100,
        "epochs": 5000,
        "n_particles": 50,
        "n_iterations": 100,
        "noise_mm": [0.0, 0.1, 1.0, 5.0],
        "noise_trials": 10,
        "robustness_robots": [1000, 200],
        "robustness_trials": 5,
        "learning_sizes": [25, 50, 100, 200, 500, 1000],
        "learning_trials": 20,
        "swarm_patience": 5,
        "swarm_tol": 1e-4,
        "search_splits": 0,
        "search_seeds": 1,
        "search_dtype": "float32",
        "swarm_seeds": 3,
        "protocols": list(PROTOCOLS),
        "seed": 0,
    },
}

_COUNTS = (
    "n_train",
    "n_val",
    "n_trials",
    "epochs",
    "n_particles",
    "n_iterations",
    "noise_trials",
    "swarm_seeds",
)
#: Settings that only add work of their own: a folder written before they
#: existed holds none of it, so it resumes (the section is then computed).
ADDED_SETTINGS = (
    "robustness_robots",
    "robustness_trials",
    "learning_sizes",
    "learning_trials",
)
#: Settings whose work is stored under their value: changing them adds work
#: to a folder and keeps what it holds.
ADDITIVE_SETTINGS = ("search_splits", "search_seeds")


class StudyError(ValueError):
    """A bad study setting, or an output folder holding another study.

    Parameters
    ----------
    message : str
        What is wrong, naming the setting and the value.
    setting : str or None, default=None
        The setting at fault: a :class:`StudySettings` field, ``"out"``,
        ``"scheduler"``, or the unknown name given; None when no one
        setting is.

    Attributes
    ----------
    setting : str or None
        As given.
    """

    def __init__(self, message, setting=None):
        super().__init__(message)
        self.setting = setting

    def __reduce__(self):
        # Keep the setting across pickling (joblib workers, dask).
        return type(self), (str(self), self.setting)


def _positive_int(name, value, low=1):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise StudyError(f"{name} must be an integer >= {low}, got {value!r}.", name)
    if value < low:
        raise StudyError(f"{name} must be >= {low}, got {value}.", name)
    return int(value)


def make_settings(preset="quick", overrides=None):
    """The full settings of a study: ``preset`` with ``overrides``.

    Parameters
    ----------
    preset : {"quick", "paper"}, default="quick"
        The preset to start from.
    overrides : dict or None, default=None
        Setting name -> value; a value of None keeps the preset's.

    Returns
    -------
    settings : StudySettings

    Raises
    ------
    StudyError
        Naming the setting (its ``setting`` attribute too) and the bad value.
    """
    if preset not in PRESETS:
        raise StudyError(
            f"preset must be one of {sorted(PRESETS)}, got {preset!r}.", "preset"
        )
    overrides = dict(overrides or {})
    settings = {"preset": preset, **PRESETS[preset]}
    for name, value in overrides.items():
        if name not in settings or name == "preset":
            raise StudyError(f"unknown study setting {name!r}.", name)
        if value is not None:
            settings[name] = value
    for name in _COUNTS:
        settings[name] = _positive_int(name, settings[name])
    settings["noise_trials"] = min(settings["noise_trials"], settings["n_trials"])
    settings["noise_mm"] = _noise_levels(settings["noise_mm"])
    settings["robustness_robots"] = _robot_counts(settings["robustness_robots"])
    settings["robustness_trials"] = _positive_int(
        "robustness_trials", settings["robustness_trials"], low=0
    )
    settings["learning_trials"] = min(
        _positive_int("learning_trials", settings["learning_trials"], low=0),
        settings["n_trials"],
    )
    sizes = settings["learning_sizes"]
    if overrides.get("learning_sizes") is None:
        # The preset's sizes, cut to a smaller n_train (which then ends it).
        sizes = [n for n in sizes if n < settings["n_train"]]
        sizes = [n for n in sizes if n >= 2] + [settings["n_train"]]
    settings["learning_sizes"] = _learning_sizes(sizes, settings["n_train"])
    settings.update(_swarm_settings(settings))
    settings["protocols"] = _protocols(settings["protocols"])
    seed = settings["seed"]
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise StudyError(f"seed must be an integer >= 0, got {seed!r}.", "seed")
    settings["seed"] = int(seed)
    return StudySettings(
        **{
            name: tuple(settings[name])
            if isinstance(settings[name], list)
            else settings[name]
            for name in SETTING_NAMES
        }
    )


def _swarm_settings(settings):
    """The checked ``swarm_patience``, ``swarm_tol``, ``search_*`` settings."""
    out = {}
    patience = settings["swarm_patience"]
    if patience is not None:
        # 0: no patience, every step runs (None in a preset says the same).
        patience = _positive_int("swarm_patience", patience, low=0) or None
    out["swarm_patience"] = patience
    tol = settings["swarm_tol"]
    if (
        isinstance(tol, bool)
        or not isinstance(tol, numbers.Real)
        or not math.isfinite(tol)
        or tol < 0
    ):
        raise StudyError(
            f"swarm_tol must be a finite number >= 0, got {tol!r}.", "swarm_tol"
        )
    out["swarm_tol"] = float(tol)
    splits = _positive_int("search_splits", settings["search_splits"], low=0)
    if splits == 1:
        raise StudyError(
            "search_splits must be 0 (left out) or >= 2: one split is the "
            "paper's fitness, which every study runs.",
            "search_splits",
        )
    out["search_splits"] = splits
    seeds = _positive_int("search_seeds", settings["search_seeds"])
    if seeds > 1 and not splits:
        raise StudyError(
            f"search_seeds={seeds} needs search_splits >= 2: the seeds average "
            "the multi-split fitness.",
            "search_seeds",
        )
    out["search_seeds"] = seeds
    if settings["search_dtype"] not in ("float32", "float64"):
        raise StudyError(
            "search_dtype must be 'float32' or 'float64', "
            f"got {settings['search_dtype']!r}.",
            "search_dtype",
        )
    out["search_dtype"] = settings["search_dtype"]
    return out


def _protocols(given):
    """The protocols in :data:`PROTOCOLS` order; "both" is every one."""
    protocols = given
    if isinstance(protocols, str):
        protocols = list(PROTOCOLS) if protocols == "both" else [protocols]
    protocols = list(protocols)
    bad = [p for p in protocols if p not in PROTOCOLS]
    if bad or not protocols:
        raise StudyError(
            f"protocol must be one of {[*PROTOCOLS, 'both']}, got {given!r}.",
            "protocols",
        )
    return [p for p in PROTOCOLS if p in protocols]


def _noise_levels(levels):
    if isinstance(levels, numbers.Real):
        levels = [levels]
    out = []
    for level in levels:
        if isinstance(level, bool) or not isinstance(level, numbers.Real):
            raise StudyError(f"noise must be numbers in mm, got {level!r}.", "noise_mm")
        if not math.isfinite(level) or level < 0:
            raise StudyError(
                f"noise must be finite and >= 0 (mm), got {level!r}.", "noise_mm"
            )
        out.append(float(level))
    if not out:
        raise StudyError("noise needs at least one level (mm).", "noise_mm")
    return sorted(set(out))


def _robot_counts(counts):
    """``[training robots, test robots]``, each an integer >= 1."""
    message = (
        "robustness_robots must be two integers >= 1 (training and test robots), "
        f"got {counts!r}."
    )
    if isinstance(counts, (str, bytes)) or not hasattr(counts, "__len__"):
        raise StudyError(message, "robustness_robots")
    if len(counts) != 2:
        raise StudyError(message, "robustness_robots")
    for n in counts:
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise StudyError(message, "robustness_robots")
    return [int(n) for n in counts]


def _learning_sizes(sizes, n_train):
    """Sorted distinct training sizes, each in [2, n_train]."""
    if isinstance(sizes, (str, bytes)) or not hasattr(sizes, "__iter__"):
        raise StudyError(
            f"learning_sizes must be a list of integers >= 2, got {sizes!r}.",
            "learning_sizes",
        )
    out = []
    for n in sizes:
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 2:
            raise StudyError(
                f"learning_sizes must be integers >= 2, got {n!r} in {list(sizes)!r}.",
                "learning_sizes",
            )
        if n > n_train:
            raise StudyError(
                f"learning_sizes must be at most n_train ({n_train}), got {n}.",
                "learning_sizes",
            )
        out.append(int(n))
    return sorted(set(out))


def differing_settings(old, settings):
    """The settings in which a folder's ``old`` ones differ from ``settings``.

    A setting of :data:`ADDED_SETTINGS` that ``old`` lacks is no difference:
    the folder was written before it existed and holds none of its work.

    Parameters
    ----------
    old : dict or None
        The folder's settings, as its ``config.json`` holds them.
    settings : StudySettings
        This study's.

    Returns
    -------
    names : list of str
    """
    settings = settings.to_dict()
    if old is None:
        return list(settings)
    changed = [
        k
        for k in settings
        if k not in ADDITIVE_SETTINGS
        and (k in old or k not in ADDED_SETTINGS)
        and old.get(k) != settings[k]
    ]
    return changed + [k for k in old if k not in settings]
