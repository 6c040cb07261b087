"""An arm's joints as its expressions see them: dq/dt and q (+) dq for revolute, prismatic
and continuous joints (whose q is a (cos, sin) pair, nq = 2, nv = 1), written once for both
arms (:mod:`.arm`, :mod:`.measured`) and the integrators."""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import pinocchio as pin


class JointSlot(NamedTuple):
    """Where a joint sits in q and v."""

    idx_q: int
    idx_v: int
    continuous: bool


def joint_slots(model: pin.Model) -> list[JointSlot]:
    """Every moving joint of ``model``, in order."""
    return [JointSlot(jm.idx_q, jm.idx_v, jm.nq == 2) for jm in list(model.joints)[1:] if jm.nv]


def configuration_rate(joints: list[JointSlot], q, v) -> ca.SX:
    """dq/dt for joint velocities v: v itself but for continuous joints, whose (cos, sin)
    move as (-sin, cos) omega."""
    parts = []
    for iq, iv, continuous in joints:
        parts += [-q[iq + 1] * v[iv], q[iq] * v[iv]] if continuous else [v[iv]]
    return ca.vertcat(*parts)


def integrate(joints: list[JointSlot], q, dq) -> ca.SX:
    """q (+) dq: q + dq, a rotation of the (cos, sin) pair for continuous joints (as
    ``pin.integrate``)."""
    parts = []
    for iq, iv, continuous in joints:
        if continuous:
            c, s = q[iq], q[iq + 1]
            cd, sd = ca.cos(dq[iv]), ca.sin(dq[iv])
            parts += [c * cd - s * sd, s * cd + c * sd]
        else:
            parts.append(q[iq] + dq[iv])
    return ca.vertcat(*parts)
