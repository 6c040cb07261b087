"""The robot as a MuJoCo model: an independent physics engine for the plant
(:mod:`pfollow.model.mujoco_plant` steps it).

:func:`mujoco_model` writes the kinematic tree of a :class:`~pfollow.model.Robot`'s Pinocchio
model (so its locked joints and any payload are already in it) into an ``MjSpec`` body by
body: each joint's placement in its parent, its axis, its body's mass, centre of mass and
inertia, and the URDF's joint damping, Coulomb friction and rotor inertia (``<dynamics>``,
Pinocchio's ``damping``, ``friction`` and ``armature``). No geometry is written: no contacts,
and no meshes to resolve. MuJoCo refuses what the paper's RTR has (a massless column, rods
with I_xx = 0: "mass and inertia of moving bodies must be larger than mjMINVAL", "inertia
must have positive eigenvalues"), so the masses and inertias are bounded below by
:data:`MASS_BOUND` and :data:`INERTIA_BOUND` (MuJoCo's ``boundmass``, ``boundinertia``), far
below what the comparison with Pinocchio can see (tests/test_mujoco_model.py: inverse
dynamics to 1e-9 relative on the RTR, the UR5 and the Panda).

Needs the ``mujoco`` extra (``pip install "pfollow[mujoco]"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import MissingExtra, UnsupportedRobot
from .robot import SUPPORTED_JOINTS, Robot

__all__ = [
    "INERTIA_BOUND",
    "MASS_BOUND",
    "mujoco_configuration",
    "mujoco_library",
    "mujoco_model",
    "pinocchio_configuration",
]

MASS_BOUND = 1e-9
"""The least body mass MuJoCo is given [kg] (``compiler.boundmass``)."""
INERTIA_BOUND = 1e-12
"""The least principal inertia MuJoCo is given [kg m^2] (``compiler.boundinertia``)."""


def load_mujoco() -> Any:
    try:
        import mujoco  # deferred, start-up: and the mujoco extra may be missing
    except ImportError:
        raise MissingExtra("a MuJoCo plant", "mujoco", ["mujoco"]) from None
    return mujoco


def mujoco_library() -> tuple[Path, Path]:
    """(the folder that holds ``mujoco/mujoco.h``, the shared library ``libmujoco.so.*``) of
    the installed wheel, which ships both: what a C program that calls MuJoCo compiles and
    links with."""
    folder = Path(load_mujoco().__file__).parent
    libraries = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    header = folder / "include" / "mujoco" / "mujoco.h"
    if not libraries or not header.is_file():
        raise MissingExtra("MuJoCo's C library and header (the wheel ships them)", "mujoco",
                           ["mujoco"])  # fmt: skip
    return header.parent.parent, libraries[0]


def _joint_kind(model, i: int) -> tuple[str, np.ndarray]:
    """("hinge" or "slide", the unit axis in the joint's frame) of joint i of a Pinocchio
    model, from its motion subspace S (as :class:`~pfollow.engines.arm.SymbolicArm`)."""
    joint = model.joints[i]
    kind = SUPPORTED_JOINTS.get(joint.shortname())
    if kind is None:
        raise UnsupportedRobot(
            f"joint {model.names[i]!r} is a {joint.shortname()}: a MuJoCo plant takes "
            f"revolute, continuous and prismatic joints ({', '.join(sorted(SUPPORTED_JOINTS))})"
        )
    jd = joint.createData()
    joint.calc(jd, pin.neutral(model)[joint.idx_q : joint.idx_q + joint.nq])
    S = np.asarray(jd.S, dtype=float).reshape(6)
    axis = S[:3] if kind == "prismatic" else S[3:]
    return ("slide" if kind == "prismatic" else "hinge"), axis / np.linalg.norm(axis)


def mujoco_model(robot: Robot, timestep: float = 0.001) -> Any:
    """The ``mujoco.MjModel`` of ``robot`` (its Pinocchio model: locked joints and payload
    included), gravity as Pinocchio's, ``timestep`` [s] as MuJoCo's step; no geometry, no
    contacts. Joints, bodies and degrees of freedom in Pinocchio's order."""
    mujoco = load_mujoco()
    model = robot.model
    spec = mujoco.MjSpec()
    spec.compiler.boundmass = MASS_BOUND
    spec.compiler.boundinertia = INERTIA_BOUND
    spec.compiler.balanceinertia = False
    spec.option.timestep = float(timestep)
    spec.option.gravity = np.asarray(model.gravity.linear, float)
    bodies: dict[int, Any] = {0: spec.worldbody}
    for i in range(1, model.njoints):
        placement = model.jointPlacements[i]
        quat = pin.Quaternion(placement.rotation)  # (x, y, z, w); MuJoCo's is (w, x, y, z)
        body = bodies[model.parents[i]].add_body(
            name=model.names[i],
            pos=np.asarray(placement.translation, float),
            quat=[quat.w, quat.x, quat.y, quat.z],
        )
        inertia = model.inertias[i]
        I = np.asarray(inertia.inertia, float)  # about the centre of mass, in the body frame
        body.mass = float(inertia.mass)
        body.ipos = np.asarray(inertia.lever, float)
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        body.explicitinertial = True
        kind, axis = _joint_kind(model, i)
        idx = model.joints[i].idx_v
        body.add_joint(
            name=model.names[i],
            type=mujoco.mjtJoint.mjJNT_HINGE if kind == "hinge" else mujoco.mjtJoint.mjJNT_SLIDE,
            axis=list(axis),
            damping=float(model.damping[idx]),
            frictionloss=float(model.friction[idx]),
            armature=float(model.armature[idx]),
        )
        bodies[i] = body
    return spec.compile()


def mujoco_configuration(robot: Robot, q: np.ndarray) -> np.ndarray:
    """MuJoCo's ``qpos`` of Pinocchio's configuration q: an angle for a continuous joint's
    (cos, sin), the value itself for the others."""
    model, q = robot.model, np.asarray(q, float)
    if model.nq == model.nv:  # no continuous joint: q is already one value per joint
        return q.copy()
    out = np.empty(model.nv)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        a, b = joint.idx_q, joint.idx_v
        out[b] = np.arctan2(q[a + 1], q[a]) if joint.nq == 2 else q[a]
    return out


def pinocchio_configuration(robot: Robot, qpos: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration q of MuJoCo's ``qpos`` (:func:`mujoco_configuration`
    inverted): (cos, sin) of a continuous joint's angle, the value itself for the others."""
    model, qpos = robot.model, np.asarray(qpos, float)
    if model.nq == model.nv:
        return qpos.copy()
    out = np.empty(model.nq)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        a, b = joint.idx_q, joint.idx_v
        if joint.nq == 2:
            out[a], out[a + 1] = np.cos(qpos[b]), np.sin(qpos[b])
        else:
            out[a] = qpos[b]
    return out
