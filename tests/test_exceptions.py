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
