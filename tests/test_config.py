"""Configuration: schema validation, overrides, safe loading; each bad input, one clear error."""

from pathlib import Path

import pytest
from conftest import PAPER_CONFIGS, paper_config_dict, write_config

from pfollow.io.config import ConfigError, apply_overrides, load_config, parse_config, read_yaml
from pfollow.io.experiment import build_experiment


def _build(data, tmp_path):
    path = write_config(tmp_path, data)
    return build_experiment(load_config(path), tmp_path)


@pytest.mark.parametrize("path", sorted(PAPER_CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_configs_build(path):
    exp = build_experiment(load_config(path), path.parent)
    assert exp.name == path.stem
    assert exp.config.simulation.duration == 100.0


def test_a_loaded_config_resolves_its_files_against_its_own_folder(tmp_path):
    """``build_experiment(load_config(path))`` reads the files the config names relative to
    the config's folder, not the working folder (the example names ../../urdf/rtr.urdf,
    which from the repository's root is /urdf/rtr.urdf); an explicit folder still wins, and
    a config made in Python resolves against the working folder."""
    from conftest import ROOT

    path = ROOT / "configs" / "examples" / "rtr_time_optimal.yaml"
    config = load_config(path, ["simulation.duration=0.5"])
    assert config.folder == path.parent and config.folder.is_absolute()
    assert config.model_copy(deep=True).folder == path.parent
    exp = build_experiment(config)
    assert Path(exp.model.urdf_path).resolve() == (ROOT / "urdf" / "rtr.urdf").resolve()
    with pytest.raises(ConfigError, match="robot.urdf: file .*rtr.urdf' not found"):
        build_experiment(load_config(path), tmp_path)
    assert parse_config(read_yaml(path)).folder is None


def test_paper_values(tmp_path):
    exp = _build(paper_config_dict("linear_two_params"), tmp_path)
    assert exp.estimate_names == ("a4", "a5")
    assert exp.a_true == pytest.approx([40.0, 98.1])
    assert exp.controller.kinematic.Kp[0, 0] == 0.05
    assert exp.controller.dynamic.Gamma[1, 1] == 800.0


def test_unknown_key_lists_valid_keys():
    data = paper_config_dict()
    data["controller"]["dynamic"]["Gama"] = 1.0
    with pytest.raises(ConfigError, match="unknown key 'controller.dynamic.Gama'.*Gamma.*Kd"):
        parse_config(data)
    data = paper_config_dict()
    data["simulaton"] = {}
    with pytest.raises(ConfigError, match="unknown key 'simulaton'.*simulation"):
        parse_config(data)


def test_wrong_type():
    data = paper_config_dict()
    data["simulation"]["duration"] = "long"
    with pytest.raises(ConfigError, match="simulation.duration.*'long'"):
        parse_config(data)
    data = paper_config_dict()
    data["controller"]["dynamic"]["Kd"] = "strong"
    with pytest.raises(ConfigError, match="controller.dynamic.Kd: expected a number"):
        parse_config(data)


def test_missing_key_and_bad_choice():
    data = paper_config_dict()
    del data["simulation"]["duration"]
    with pytest.raises(ConfigError, match="simulation.duration: required"):
        parse_config(data)
    data = paper_config_dict()
    del data["simulation"]["q0"]  # optional: pfollow finds one (tests/test_start.py)
    assert parse_config(data).simulation.q0 is None
    data = paper_config_dict()
    data["simulation"]["integrator"] = "rk45"
    with pytest.raises(ConfigError, match="simulation.integrator.*'rk4' or 'euler'"):
        parse_config(data)
    data = paper_config_dict()
    data["controller"]["dynamic"]["kind"] = "magic"
    with pytest.raises(ConfigError, match="controller.dynamic.*non_adaptive"):
        parse_config(data)


def test_missing_config_and_urdf(tmp_path):
    with pytest.raises(ConfigError, match="nowhere.yaml: configuration file not found"):
        load_config(tmp_path / "nowhere.yaml")
    data = paper_config_dict()
    data["robot"]["urdf"] = "missing.urdf"
    with pytest.raises(ConfigError, match="robot.urdf: file .*missing.urdf.* not found"):
        _build(data, tmp_path)


def test_unknown_frame_lists_frames(tmp_path):
    data = paper_config_dict()
    data["robot"]["frame"] = "gripper"
    with pytest.raises(ConfigError, match="robot.frame.*'gripper'.*'tool'"):
        _build(data, tmp_path)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        (("controller", "dynamic", "Kd"), -100.0, "controller.dynamic.Kd: -100 must be > 0"),
        (("controller", "kinematic", "Kp"), 0.0, "controller.kinematic.Kp: 0 must be > 0"),
        (("controller", "dynamic", "Gamma"), -800.0, "controller.dynamic.Gamma: -800 must be > 0"),
        (("simulation", "dt"), 0.0, "simulation.dt: Input should be greater than 0"),
    ],
)
def test_non_positive_gains(tmp_path, key, value, message):
    data = paper_config_dict()
    node = data
    for k in key[:-1]:
        node = node[k]
    node[key[-1]] = value
    with pytest.raises(ConfigError, match=message):
        _build(data, tmp_path)


def test_gamma_not_spd(tmp_path):
    data = paper_config_dict("linear_two_params")
    data["controller"]["dynamic"]["Gamma"] = [[800.0, 900.0], [900.0, 800.0]]
    with pytest.raises(ConfigError, match="controller.dynamic.Gamma.*not positive definite"):
        _build(data, tmp_path)
    data["controller"]["dynamic"]["Gamma"] = [[800.0, 1.0], [0.0, 800.0]]
    with pytest.raises(ConfigError, match="controller.dynamic.Gamma.*not symmetric"):
        _build(data, tmp_path)


def test_q0_wrong_length(tmp_path):
    data = paper_config_dict()
    data["simulation"]["q0"] = [0.0, -0.9]
    with pytest.raises(
        ConfigError, match=r"simulation.q0: expected 3 joint values for joints .*joint1.*got 2"
    ):
        _build(data, tmp_path)


def test_unknown_parameter_name(tmp_path):
    data = paper_config_dict()
    data["controller"]["dynamic"]["unknown"] = ["a7"]
    with pytest.raises(ConfigError, match="'a7'.*'a4', 'a5'"):
        _build(data, tmp_path)


def test_overrides():
    data = apply_overrides(
        paper_config_dict(),
        ["simulation.duration=20", "simulation.q0=[0, -0.9, 1.45]", "plant.payload.mass=2.5"],
    )
    assert data["simulation"]["duration"] == 20
    assert data["simulation"]["q0"] == [0, -0.9, 1.45]
    assert data["plant"]["payload"] == {"mass": 2.5}
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        apply_overrides({}, ["simulation.duration"])


def test_overrides_name_list_items():
    """``key[k]`` sets an item of a list; an item past the end, or a key inside a number, is
    one line naming the key; a key inside a list replaces it by a section (which the schema
    then refuses), as a key inside a number's place always did."""
    data = apply_overrides(paper_config_dict(), ["simulation.q0[1]=0.1"])
    assert data["simulation"]["q0"] == [0.0, 0.1, 1.5]
    with pytest.raises(ConfigError, match=r"simulation.q0 has 3 items; \[5\] is not one"):
        apply_overrides(paper_config_dict(), ["simulation.q0[5]=0.1"])
    with pytest.raises(ConfigError, match=r"description has 0 items; \[0\]"):
        apply_overrides(paper_config_dict(), ["description[0]=1"])
    with pytest.raises(ConfigError, match=r"simulation.q0\[1\] is -0.9, not a section"):
        apply_overrides(paper_config_dict(), ["simulation.q0[1].x=1"])
    assert apply_overrides(paper_config_dict(), ["simulation.q0.x=1"])["simulation"]["q0"] == {
        "x": 1
    }


def test_yaml_is_loaded_safely(tmp_path):
    path = tmp_path / "evil.yaml"
    path.write_text("robot: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        read_yaml(path)


def _bomb(levels: int = 9) -> str:
    """A "billion laughs": 10 ** levels values from a few hundred bytes of aliases."""
    lines = ["l0: &l0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, levels + 1):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "text, message",
    [
        (b"# caf\xe9\nname: x\n", "not UTF-8 text: byte 0xe9 at offset 5"),
        (_bomb().encode(), "expands to more than 100000 values"),
        (b"a: &a [*a]\n", "refers to itself"),
        (b"x: " + b"[" * 20000 + b"]" * 20000 + b"\n", "nested too deeply"),
        (b"x: [1, 2\n", "not valid YAML"),
        (b"- 1\n", "expected a mapping of keys"),
    ],
    ids=["latin-1", "alias-bomb", "self-reference", "deep", "syntax", "list"],
)
def test_unreadable_yaml_is_one_short_line(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(text)
    with pytest.raises(ConfigError, match="bad.yaml") as err:
        read_yaml(path)
    assert message in str(err.value) and len(str(err.value)) < 300


def test_an_alias_bomb_in_an_override_is_refused():
    with pytest.raises(ConfigError, match="expands to more than"):
        apply_overrides({}, ["x=" + _bomb().replace("\n", "\n")])


def test_messages_cut_long_values():
    data = paper_config_dict()
    data["simulation"]["q0"] = [*range(10_000), "x"]
    with pytest.raises(ConfigError) as err:
        parse_config(data)
    assert len(str(err.value)) < 400


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("path.rotation", [[1, 0], [0, 1, 0], [0, 0, 1]], "path.rotation: expected 3 roll-pitch"),
        ("path.rotation", [1, 2], "path.rotation: expected 3 roll-pitch-yaw angles"),
        ("plant.payload", {"mass": 1, "inertia": [[1, 0], [0, 1]]}, "inertia: expected a 3x3"),
        ("plant.external_torque", {"amplitude": []}, "amplitude: expected a number (every"),
        ("plant.external_torque", {"amplitude": [1, 2]}, "amplitude: expected a number or 3"),
        ("plant.torque_limits", [], "torque_limits: expected 'urdf', 'none' or a list"),
        ("controller.dynamic.Kd", [[1, 2], [3]], "Kd: [[1.0, 2.0], [3.0]] is not a number"),
        ("simulation.s0", float("nan"), "simulation.s0: Input should be a finite number"),
    ],
)
def test_wrong_shapes_name_their_key(tmp_path, key, value, message):
    data = paper_config_dict()
    *sections, name = key.split(".")
    node = data
    for section in sections:
        node = node.setdefault(section, {})
    node[name] = value
    with pytest.raises(ConfigError) as err:
        _build(data, tmp_path)
    assert message in str(err.value)


def test_the_library_names_its_parameters_and_the_config_its_keys(tmp_path):
    """Helix(radius=-1) says radius; the same value from a config says path.radius."""
    from pfollow import Helix, InvalidParameter
    from pfollow.model.disturbances import ViscousFriction

    with pytest.raises(InvalidParameter, match="^radius: -1 must be"):
        Helix(radius=-1)
    with pytest.raises(InvalidParameter, match="^v_max: "):  # no such config key: its name
        ViscousFriction(1.0, 3, v_max=-1.0)
    cases = {
        ("timing", "coefficients"): ([], "timing.coefficients: "),
        ("plant", "friction"): ({"viscous": [1, 2]}, "plant.friction.viscous: expected"),
        ("plant", "torque_limits"): ([1.0, 2.0], "plant.torque_limits: expected 3 numbers"),
        ("controller", "kinematic"): ({"form": "paper", "Kp": -1}, "controller.kinematic.Kp: "),
        ("simulation", "dt"): (1e-300, "simulation.duration, simulation.dt: 100 s / 1e-300"),
    }
    for (section, key), (value, message) in cases.items():
        data = paper_config_dict()
        data.setdefault(section, {})[key] = value
        with pytest.raises(ConfigError) as err:
            _build(data, tmp_path)
        assert message in str(err.value), str(err.value)
