"""Bodies as URDF links (pfollow.model.urdf_inertials): the split of each body into its
joint's child link and the links kept, the URDF rewritten with given inertias and loaded back
by Pinocchio, everything else of the file kept, and the refusals."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT

from pfollow import Robot
from pfollow.exceptions import ModelError
from pfollow.model.pseudo_inertia import consistency_margin
from pfollow.model.urdf_inertials import body_parts, link_inertias, urdf_with_inertials

PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"


@pytest.fixture(scope="module")
def ur5_locked():
    """The UR5 of the payload example (wrist locked: its links join the forearm's body) and
    its plant (a 2 kg payload on the tool)."""
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_plant, load_robot

    config = load_config(PAYLOAD)
    model = load_robot(config, PAYLOAD.parent)
    return model, build_plant(config, model).robot


def _reload(model: Robot, data: bytes, tmp_path) -> Robot:
    path = tmp_path / "identified.urdf"
    path.write_bytes(data)
    return Robot.from_urdf(path, model.frame, model.package_dirs,
                           locked_joints=model.locked_joints)  # fmt: skip


def test_the_links_add_up_to_the_bodies(ur5_locked):
    """Each body's part (its joint's child link, in its own frame) plus the links kept is the
    model's body; the locked wrist's links, ee_link and tool0 are kept on the elbow's body."""
    model, _ = ur5_locked
    parts = body_parts(model)
    assert [p.link for p in parts] == ["shoulder_link", "upper_arm_link", "forearm_link"]
    assert parts[2].others == ("wrist_1_link", "wrist_2_link", "wrist_3_link", "ee_link", "tool0")
    links = link_inertias(model.urdf_path)
    for j, part in enumerate(parts, start=1):
        whole = part.placement.act(links[part.link]).toDynamicParameters() + part.known
        np.testing.assert_allclose(whole, model.model.inertias[j].toDynamicParameters(),
                                   atol=1e-12)  # fmt: skip
    assert parts[0].others == () and not np.any(parts[0].known)


def test_a_rewritten_urdf_loads_back_with_its_inertias(ur5_locked, tmp_path, rng):
    """The plant's parameters (the payload included) written into the URDF: Pinocchio's model
    of the new file has exactly those bodies, its rnea equals the old regressor times them,
    and every element but the three rewritten <inertial>s is the same as before."""
    model, plant = ur5_locked
    data = urdf_with_inertials(model, plant.standard_parameters)
    new = _reload(model, data, tmp_path)
    np.testing.assert_allclose(new.standard_parameters, plant.standard_parameters, atol=1e-10)
    for _ in range(5):
        q, v, a = rng.uniform(-1, 1, (3, model.nv))
        tau = pin.rnea(new.model, new.model.createData(), q, v, a)
        np.testing.assert_allclose(tau, model.regressor(q, v, v, a) @ plant.standard_parameters,
                                   rtol=1e-10, atol=1e-10)  # fmt: skip
    old, written = ET.parse(model.urdf_path).getroot(), ET.fromstring(data)
    rewritten = {"shoulder_link", "upper_arm_link", "forearm_link"}

    def without_inertials(root):
        for link in root.iter("link"):
            if link.get("name") in rewritten:
                link.remove(link.find("inertial"))
        return ET.tostring(root)

    assert without_inertials(old) == without_inertials(written)
    forearm = ET.fromstring(data).find("link[@name='forearm_link']/inertial")
    urdf_mass = link_inertias(model.urdf_path)["forearm_link"].mass  # 2.275 kg
    assert float(forearm.find("mass").get("value")) == pytest.approx(urdf_mass + 2.0)  # payload
    assert forearm.find("origin").get("rpy") == "0 0 0"


def test_a_child_link_without_inertial_is_refused(ur5_locked, tmp_path):
    model, _ = ur5_locked
    root = ET.parse(model.urdf_path).getroot()
    link = root.find("link[@name='upper_arm_link']")
    link.remove(link.find("inertial"))
    bare = tmp_path / "bare.urdf"
    ET.ElementTree(root).write(bare)
    robot = Robot.from_urdf(bare, model.frame, model.package_dirs,
                            locked_joints=model.locked_joints)  # fmt: skip
    with pytest.raises(ModelError, match="'upper_arm_link'.*no <inertial>.*add one"):
        body_parts(robot)


def test_a_part_without_mass_is_refused(ur5_locked):
    """Parameters whose forearm part (the body less the kept wrist links) has no mass are not
    written (a URDF link needs a positive mass)."""
    model, _ = ur5_locked
    parts = body_parts(model)
    pi = model.standard_parameters.copy()
    pi[20:30] = parts[2].known  # the forearm's part: zero
    assert consistency_margin(pi[20:30] - parts[2].known) == 0.0
    with pytest.raises(ModelError, match="forearm_link.*mass"):
        urdf_with_inertials(model, pi)
