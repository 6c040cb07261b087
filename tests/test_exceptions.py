"""The exceptions carry their data: InvalidParameter its parameters' names, which the
configuration layer maps to its keys without reading the message."""

import pytest
from conftest import paper_config_dict

import pfollow as pf
from pfollow.io.config import ConfigError, parse_config
from pfollow.io.experiment import build_experiment, config_keys


def test_invalid_parameter_carries_the_names_of_its_parameters():
    with pytest.raises(pf.InvalidParameter) as caught:
        pf.Helix(radius=-1.0)
    exc = caught.value
    assert exc.names == ("radius",) and str(exc) == f"radius: {exc.message}"
    assert exc.renamed(["path.radius"]) == f"path.radius: {exc.message}"
    both = pf.InvalidParameter("10 steps are too many", name=("duration", "dt"))
    assert str(both) == "duration, dt: 10 steps are too many"
    assert str(pf.InvalidParameter("about no one parameter: x")) == "about no one parameter: x"


def test_the_configuration_names_its_keys_from_the_names_not_the_text():
    data = paper_config_dict()
    data["path"]["radius"] = 1e12  # the schema takes it, the curve refuses it (too long)
    with pytest.raises(ConfigError, match=r"^path\.radius: "):
        build_experiment(parse_config(data))
    # a message that merely looks like "name: ..." but carries no names is left as it is
    with pytest.raises(ConfigError, match=r"^radius: looks like a name$"), config_keys("path"):
        raise pf.InvalidParameter("radius: looks like a name")
    renamed = config_keys("controller.dynamic", names="controller.dynamic.unknown")
    with pytest.raises(ConfigError, match=r"^controller\.dynamic\.unknown: "), renamed:
        raise pf.InvalidParameter("['a9'] are not parameters", name="names")


def test_a_mentioned_parameter_is_the_librarys_name_or_the_configs_key():
    """A message that points to another parameter names it as the library does, and as the
    configuration does through its mentions (no text parsing): a brace in the rest of the
    message survives both."""
    from pfollow.io.keys import PARAMETER_KEYS

    exc = pf.InvalidParameter(
        pf.exceptions.literal("{'a': 1} is odd") + "; lock joints ({locked_joints})",
        name="radius",
        mentions=("locked_joints",),
    )
    assert str(exc) == "radius: {'a': 1} is odd; lock joints (locked_joints)"
    assert exc.renamed(["path.radius"], PARAMETER_KEYS) == (
        "path.radius: {'a': 1} is odd; lock joints (robot.locked_joints)"
    )
    expected = r"path.radius: \{'a': 1\} is odd; lock joints \(robot.locked_joints\)"
    with pytest.raises(ConfigError, match=expected), config_keys("path"):
        raise exc
    plain = pf.InvalidParameter("{not a mention}", name="x")
    assert str(plain) == "x: {not a mention}" and plain.render(PARAMETER_KEYS) == str(plain)


def test_a_three_joint_arm_with_an_orientation_names_the_key_to_change():
    """The UR5 with its wrist locked given a tool orientation (a 6-D task): the library's
    error is about its ``orientation`` parameter, the configuration's names the key. (A
    6-joint arm on a position path is redundant, no longer an error: docs/redundancy.md.)"""
    config = paper_config_dict()
    config["robot"] = {"example": "ur5", "frame": "tool0", "locked_joints": {
        "wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0}}  # fmt: skip
    config["controller"]["kinematic"]["orientation"] = {"mode": "path_frame"}
    config["simulation"]["q0"] = [0.0, -1.0, 1.5]
    with pytest.raises(ConfigError) as info:
        build_experiment(parse_config(config, "t"), ".")
    text = str(info.value)
    expected = ("controller.kinematic.orientation: ur5 has 3 joints but a path with a tool "
                "orientation is a 6-D task: it needs at least 6")  # fmt: skip
    assert text.startswith(expected), text
