"""pfollow inspect, and yourdfpy's forward kinematics as an independent check of Pinocchio's."""

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from conftest import RTR_URDF

from pfollow.io.inspection import inspect_robot
from pfollow.model.urdf_files import locate_urdf

ROBOTS = ["ur5", "finger_edu", "kinova", "panda", str(RTR_URDF)]


@pytest.mark.parametrize("name", ROBOTS, ids=lambda n: n.split("/")[-1])
def test_yourdfpy_and_pinocchio_agree_on_forward_kinematics(name):
    import yourdfpy

    urdf, _ = locate_urdf(name)
    desc = yourdfpy.URDF.load(str(urdf), build_scene_graph=True, load_meshes=False)
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    rng = np.random.default_rng(7)
    links = [link.name for link in desc.robot.links if model.existFrame(link.name)]
    for _ in range(5):
        angles = {}
        q = pin.neutral(model)
        for j in range(1, model.njoints):
            jn, joint = model.names[j], model.joints[j]
            value = rng.uniform(-1.0, 1.0)
            angles[jn] = value
            if joint.nq == 2:
                q[joint.idx_q : joint.idx_q + 2] = (np.cos(value), np.sin(value))
            else:
                q[joint.idx_q] = value
        for joint in desc.robot.joints:  # a mimic joint follows its source, in both parsers
            if joint.mimic is not None and joint.name in angles:
                value = joint.mimic.multiplier * angles[joint.mimic.joint] + joint.mimic.offset
                angles[joint.name] = value
                jid = model.getJointId(joint.name)
                q[model.joints[jid].idx_q] = value
        cfg = [angles.get(jn, 0.0) for jn in desc.actuated_joint_names]
        desc.update_cfg(cfg)
        pin.framesForwardKinematics(model, data, q)
        root = desc.base_link
        for link in links:
            expected = desc.get_transform(link, root)
            oMf = data.oMf[model.getFrameId(link)]
            base = (
                data.oMf[model.getFrameId(root)] if model.existFrame(root) else pin.SE3.Identity()
            )
            got = (base.inverse() * oMf).homogeneous
            np.testing.assert_allclose(got, expected, atol=1e-9, err_msg=f"{name}: {link}")


def test_inspect_reports_a_sound_robot():
    report = inspect_robot("ur5")
    assert report.nv == 6 and not report.problems
    assert {j.name for j in report.joints} >= {"shoulder_pan_joint", "elbow_joint"}
    assert len(report.meshes) == 14 and all(f for _, f in report.meshes)
    text = report.format()
    assert "effort 150.0" in text and "tool0" in text and "np.float64" not in text


def test_inspect_finds_problems(tmp_path):
    text = RTR_URDF.read_text()
    text = text.replace('effort="500" ', "", 1)
    text = text.replace(
        '<geometry><sphere radius="0.06"/></geometry>',
        '<geometry><mesh filename="package://nowhere/tool.stl"/></geometry>',
    )
    bad = tmp_path / "bad.urdf"
    bad.write_text(text)
    report = inspect_robot(str(bad))
    kinds = " | ".join(report.problems)
    assert "no effort limit" in kinds and "nowhere/tool.stl" in kinds
    assert "Pinocchio cannot build a model" in kinds  # urdfdom requires the effort attribute
    out = subprocess.run(
        [sys.executable, "-m", "pfollow.cli", "inspect", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 1 and "3 problem(s)" in out.stdout
    heavy = tmp_path / "negative.urdf"
    heavy.write_text(RTR_URDF.read_text().replace('<mass value="20"/>', '<mass value="-20"/>', 1))
    assert any("negative" in p for p in inspect_robot(str(heavy)).problems)


def test_inspect_bad_input_exit_2(tmp_path):
    for arg in ("no_such_robot", str(tmp_path / "missing.urdf")):
        out = subprocess.run(
            [sys.executable, "-m", "pfollow.cli", "inspect", arg],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert out.returncode == 2 and out.stderr.startswith("pfollow: error: ")


def _floating(tmp_path):
    text = RTR_URDF.read_text()
    first = text.index("<joint")
    floating = (
        '<link name="world"/><joint name="float" type="floating"><parent link="world"/>'
        '<child link="base_link"/></joint>'
    )
    path = tmp_path / "floating.urdf"
    path.write_text(text[:first] + floating + text[first:])
    return path


def _massless(tmp_path):
    import re

    path = tmp_path / "massless.urdf"
    path.write_text(re.sub(r"<inertial>.*?</inertial>", "", RTR_URDF.read_text(), flags=re.S))
    return path


@pytest.mark.parametrize(
    "make, verdict",
    [
        (lambda tmp: "double_pendulum", "2 degrees of freedom"),
        (_floating, "is a JointModelFreeFlyer"),
        (_massless, "the model has no mass"),
    ],
    ids=["2-joints", "floating-base", "massless"],
)
def test_inspect_and_check_give_the_same_verdict(tmp_path, make, verdict):
    from pfollow import ModelError, Robot

    robot = make(tmp_path)
    report = inspect_robot(str(robot))
    assert any(verdict in p for p in report.problems), report.problems
    with pytest.raises(ModelError, match=verdict):
        Robot.load(robot, "base_link" if not isinstance(robot, str) else "universe")


def test_identifiable_prints_the_base_parameters():
    out = subprocess.run(
        [sys.executable, "-m", "pfollow.cli", "inspect", str(RTR_URDF), "--identifiable"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "identifiable: 9 combinations of the 30 standard parameters" in out.stdout
    assert "beta_0 = link3.m + link2.m" in out.stdout
    assert sum(line.strip().startswith("beta_") for line in out.stdout.splitlines()) == 9


def test_urdfdom_messages_are_captured_into_the_one_line(tmp_path):
    """urdfdom prints its reason to the process's stderr (with its own source lines); the
    user sees it once, inside pfollow's line, and nothing from urdfdom around it."""
    from conftest import pfollow as run_cli

    urdf = tmp_path / "two_roots.urdf"
    urdf.write_text('<robot name="x"><link name="a"/><link name="b"/></robot>')
    done = run_cli("inspect", urdf)
    assert done.returncode == 1
    assert "Two root links found" in done.stdout and "at line" not in done.stderr + done.stdout
    assert "urdfdom" not in done.stderr and "Error:" not in done.stderr
    config = tmp_path / "c.yaml"
    config.write_text(
        f"robot: {{urdf: {urdf}, frame: tool}}\npath: {{kind: helix}}\n"
        "timing: {kind: constant_speed, speed: 0.1}\ncontroller: {dynamic: {kind: non_adaptive}}\n"
        "simulation: {duration: 1, q0: [0, 0, 0]}\n"
    )
    done = run_cli("check", config)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "Two root links found" in lines[0]


def test_a_urdf_past_libxml2s_size_limit_is_inspected_without_lxmls_complaints(tmp_path):
    """A 12 MB comment (past libxml2's 10 MB limit on one text node; a 50 MB one took four
    times as long to say the same) makes lxml refuse the file, and yourdfpy logs that before
    it parses the file another way; the inspection is sound, and stderr stays empty."""
    text = RTR_URDF.read_text()
    end = text.rindex("</robot>")
    path = tmp_path / "big.urdf"
    path.write_text(text[:end] + "<!--" + "x" * 12_000_000 + "-->" + text[end:])
    out = subprocess.run(
        [sys.executable, "-m", "pfollow.cli", "inspect", str(path)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0 and out.stderr == "", out.stderr
    assert "joint2: prismatic" in out.stdout and "total mass: 40 kg" in out.stdout
