"""The robot description: defaults, TOML round trip, clear errors."""

import numpy as np
import pytest

from sklearn_qann.identify import ConfigError, RobotConfig, config_to_toml, load_config
from sklearn_qann.identify._config import (
    ACTUATOR_RANGES,
    NOMINAL_RANGES,
    NUISANCE_RANGES,
    config_from_dict,
)
from sklearn_qann.robot import Arc, Line, PDController, RobotParams, default_path


def test_defaults_are_the_packages():
    config = RobotConfig()
    assert config.params == RobotParams()
    assert config.controller == PDController()
    ranges = dict(config.ranges)
    assert ranges["mass"] == (5.0, 20.0) and ranges["inertia"] == (0.1, 0.25)
    assert (config.sample_rate, config.noise_mm, config.dt) == (50.0, 1.0, 0.01)
    assert config.make_path() == default_path()
    assert config.targets == ("mass", "inertia")
    assert config.features == "rich"


def test_defaults_randomise_what_nobody_knows():
    config = RobotConfig()
    drawn = NUISANCE_RANGES + ACTUATOR_RANGES
    assert config.nuisances == tuple(name for name, _ in drawn)
    # Real actuators lag, real tyres saturate: both are drawn per robot.
    assert dict(ACTUATOR_RANGES) == {
        "drive_lag": (0.0, 0.05),
        "steer_lag": (0.0, 0.05),
        "tyre_friction": (0.5, 2.0),
    }
    nominal = RobotParams()
    for name, (low, high) in NUISANCE_RANGES:
        value = getattr(nominal, name)
        spread = 0.2 if name.startswith("cornering") else 0.3
        assert (low, high) == pytest.approx(
            (value * (1 - spread), value * (1 + spread))
        )
    assert RobotConfig(ranges=NOMINAL_RANGES).nuisances == ()


def test_targets_and_features():
    ranges = NOMINAL_RANGES + (("cornering_front", (80.0, 120.0)),)
    config = RobotConfig(ranges=ranges, targets=("mass", "inertia", "cornering_front"))
    assert config.nuisances == ()
    assert RobotConfig(ranges=ranges).nuisances == ("cornering_front",)
    with pytest.raises(ConfigError, match=r"targets must be distinct constants"):
        RobotConfig(targets=("mass", "mass"))
    with pytest.raises(ConfigError, match=r"\['lf'\] not in ranges"):
        RobotConfig(targets=("mass", "lf"))
    with pytest.raises(
        ConfigError, match=r"features must be one of \['paper', 'rich'\]"
    ):
        RobotConfig(features="fancy")


def test_toml_round_trip(tmp_path):
    config = RobotConfig(
        params=RobotParams(lf=0.25, cornering_rear=90.0),
        controller=PDController(kp_along=40.0),
        segments=(Line(2.0, speed=1.5), Arc(1.5, -np.pi / 3)),
        path_options=(("speed", 1.2), ("start", (1.0, 2.0, 0.5))),
        ranges=(("mass", (6.0, 18.0)), ("inertia", (0.12, 0.2)), ("lr", (0.15, 0.25))),
        targets=("inertia", "mass", "lr"),
        features="paper",
        sample_rate=100.0,
        noise_mm=0.5,
    )
    file = tmp_path / "robot.toml"
    file.write_text(config_to_toml(config))
    loaded = load_config(file)
    assert loaded == config
    assert loaded.make_path() == config.make_path()


def test_default_file_is_commented_and_loads(tmp_path):
    text = config_to_toml(RobotConfig())
    assert text.count("#") > 30  # every constant says its unit
    for section in (
        "[robot]",
        "[controller]",
        "[path]",
        "[[path.segments]]",
        "[ranges]",
        "[log]",
        "[simulation]",
    ):
        assert section in text
    file = tmp_path / "robot.toml"
    file.write_text(text)
    assert load_config(file) == RobotConfig()
    assert load_config(None) == RobotConfig()


def test_a_partial_file_keeps_the_other_defaults(tmp_path):
    file = tmp_path / "robot.toml"
    file.write_text("[robot]\nmass = 9.0\n[log]\nnoise_mm = 2.0\n")
    config = load_config(file)
    assert config.params == RobotParams(mass=9.0)
    assert config.noise_mm == 2.0
    assert config.make_path() == default_path()


@pytest.mark.parametrize(
    "text, match",
    [
        ("[robot]\nmas = 9.0\n", r"robot.toml: \[robot\]: unknown key\(s\) \['mas'\]"),
        (
            "[robot]\nmass = -1.0\n",
            r"robot.toml: \[robot\] RobotParams.mass must be > 0",
        ),
        ("[controller]\nk_cross = 'a'\n", r"\[controller\] PDController.k_cross"),
        (
            "[ranges]\nmass = [20.0, 5.0]\ninertia = [0.1, 0.2]\n",
            r"ranges: mass must satisfy 0 < low < high",
        ),
        ("[ranges]\nmass = [5.0, 20.0]\n", r"ranges must give inertia"),
        (
            "[ranges]\nmass = [5.0, 20.0]\ninertia = [0.1, 0.2]\nwheels = [1, 2]\n",
            r"ranges: unknown constant 'wheels'",
        ),
        ("[log]\nsample_rate = 0.0\n", r"sample_rate must be > 0"),
        ("[log]\nsample_rate = 30.0\n", r"sample_rate=30.0 Hz must divide"),
        ("[log]\nsample_rate = 200.0\n", r"samples faster than the simulation step"),
        ("[log]\nnoise_mm = -1.0\n", r"noise_mm must be >= 0, got -1.0"),
        ("[log]\nrate = 50.0\n", r"\[log\]: unknown key\(s\) \['rate'\]"),
        ("[simulation]\nn_checkpoints = 0\n", r"n_checkpoints must be >= 1, got 0"),
        ("[[path.segments]]\ntype = 'spiral'\n", r"unknown type 'spiral'"),
        (
            "[[path.segments]]\ntype = 'line'\nlength = -2.0\n",
            r"segments\]\] number 1: Line.length must be a finite number > 0",
        ),
        ("[path]\nspeed = 0.0\n", r"path: Path.speed must be a finite number > 0"),
        ("[weather]\nrain = true\n", r"the file: unknown key\(s\) \['weather'\]"),
        ("[identify]\ntargets = ['mass', 'wheels']\n", r"\['wheels'\] not in ranges"),
        ("[identify]\nfeatures = 'all'\n", r"features must be one of"),
        ("[identify]\ntarget = ['mass']\n", r"\[identify\]: unknown key"),
        ("[robot\nmass = 1\n", r"robot.toml: not valid TOML"),
    ],
)
def test_bad_files_name_the_key(tmp_path, text, match):
    file = tmp_path / "robot.toml"
    file.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_config(file)


def test_ranges_start_at_zero_only_where_the_field_may_be_zero():
    # The viscous coefficients and the actuator lags may be 0 (none).
    extra = (("drive_lag", (0.0, 0.05)), ("viscous_yaw", (0.0, 0.1)))
    config = RobotConfig(ranges=NOMINAL_RANGES + extra)
    assert dict(config.ranges)["drive_lag"] == (0.0, 0.05)
    assert dict(config.ranges)["viscous_yaw"] == (0.0, 0.1)
    for name, value, match in (
        ("cornering_front", (0.0, 120.0), r"cornering_front must satisfy 0 < low"),
        ("steer_lag", (-0.01, 0.05), r"steer_lag must satisfy 0 <= low < high"),
        ("drive_lag", (0.0, 0.0), r"drive_lag must satisfy 0 <= low < high"),
    ):
        with pytest.raises(
            ConfigError, match=rf"ranges: {match}.*got \[{value[0]}, {value[1]}\]"
        ):
            RobotConfig(ranges=NOMINAL_RANGES + ((name, value),))
    with pytest.raises(ConfigError, match=r"ranges: mass must satisfy 0 < low < high"):
        RobotConfig(ranges=(("mass", (0.0, 20.0)), ("inertia", (0.1, 0.25))))


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match=r"nothing.toml: no such file"):
        load_config(tmp_path / "nothing.toml")


def test_replace_and_unknown_fields():
    assert RobotConfig().replace(noise_mm=3.0).noise_mm == 3.0
    with pytest.raises(ConfigError, match=r"RobotConfig has no field\(s\) \['noise'\]"):
        RobotConfig().replace(noise=3.0)
    with pytest.raises(ConfigError, match=r"params must be a RobotParams"):
        RobotConfig(params={"mass": 1.0})
    with pytest.raises(ConfigError, match=r"path_options: unknown key"):
        config_from_dict({}).replace(path_options=(("sped", 1.0),))


def test_heading_noise_in_the_log_section(tmp_path):
    default = RobotConfig()
    # Unset: two markers on the axles, sqrt(2) * 1 mm / 0.4 m.
    assert default.heading_noise_std == pytest.approx(np.sqrt(2) * 0.001 / 0.4)
    assert "# heading_noise_mrad = 3.536" in config_to_toml(default)
    config = RobotConfig(heading_noise_mrad=2.0)
    assert config.heading_noise_std == 0.002
    file = tmp_path / "robot.toml"
    file.write_text(config_to_toml(config))
    assert load_config(file) == config
    with pytest.raises(ConfigError, match=r"heading_noise_mrad must be >= 0, got -1.0"):
        RobotConfig(heading_noise_mrad=-1.0)
