"""A CasADi rigid-body model of an arm, derived from its Pinocchio model.

pip's ``pin`` has no ``pinocchio.casadi``, so the symbolic model is built here from what the
``pin.Model`` holds: the joint placements, each joint's motion subspace (read from Pinocchio's
own ``JointModel.calc``), the frame placements and the inertias. Nothing is parsed twice: the
model is the one the config loaded, with its locked joints and payloads.

Conventions are Pinocchio's: spatial vectors (linear, angular), body-frame recursive Newton-
Euler, standard parameters (m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz) about each joint
frame. The dynamics take the stacked standard parameters ``pi`` as an argument, so the same
expression gives the controller's model (pi = its estimate) and the plant (its true values).
:func:`check_against_pinocchio` compares every quantity with Pinocchio on random states.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ..exceptions import ModelError, UnsupportedRobot, literal
from ..model.robot import SUPPORTED_JOINTS, Robot, polarised
from ..rotation import axis_rotation
from .joints import configuration_rate, integrate, joint_slots
from .signals import Quantity, Sig


@dataclass(frozen=True)
class _Joint:
    kind: str  # revolute, continuous, prismatic
    parent: int  # 0 for the world
    rotation: np.ndarray  # placement in the parent joint's frame
    translation: np.ndarray
    axis: np.ndarray  # unit axis in the joint frame
    idx_q: int
    idx_v: int


class SymbolicArm:
    """Kinematics and dynamics of ``robot`` as CasADi SX expressions.

    Args:
        robot: a loaded :class:`~pfollow.Robot` (its model, tool frame and gravity).

    Raises :class:`UnsupportedRobot` for a joint kind pfollow does not handle.
    """

    def __init__(self, robot: Robot):
        model = robot.model
        self.robot = robot
        self.nq, self.nv = model.nq, model.nv
        self.gravity = np.asarray(model.gravity.linear, dtype=float).copy()
        self.joints: list[_Joint] = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            kind = SUPPORTED_JOINTS.get(jm.shortname())
            if kind is None:
                raise UnsupportedRobot(
                    f"{robot.name}: joint {model.names[j]!r} is a {jm.shortname()}"
                )
            jd = jm.createData()
            jm.calc(jd, pin.neutral(model)[jm.idx_q : jm.idx_q + jm.nq])
            S = np.asarray(jd.S, dtype=float).reshape(6)
            axis = S[:3] if kind == "prismatic" else S[3:]
            placement = model.jointPlacements[j]
            self.joints.append(
                _Joint(
                    kind,
                    int(model.parents[j]),
                    np.asarray(placement.rotation, float).copy(),
                    np.asarray(placement.translation, float).copy(),
                    axis / np.linalg.norm(axis),
                    jm.idx_q,
                    jm.idx_v,
                )
            )
        frame = model.frames[robot.frame_id]
        self.tool_joint = int(frame.parentJoint)
        self.tool_rotation = np.asarray(frame.placement.rotation, float).copy()
        self.tool_translation = np.asarray(frame.placement.translation, float).copy()
        self.parameters = np.asarray(robot.standard_parameters, float).copy()
        self.slots = joint_slots(model)

    # ------------------------------------------------------------- kinematics
    def _joint_motion(self, joint: _Joint, q) -> tuple[Any, Any]:
        """(R, p) of the joint's own motion at its configuration (SX, or DM where constant)."""
        if joint.kind == "prismatic":
            return ca.DM.eye(3), ca.DM(joint.axis) * q[joint.idx_q]
        if joint.kind == "revolute":
            c, s = ca.cos(q[joint.idx_q]), ca.sin(q[joint.idx_q])
        else:  # continuous: q holds (cos, sin)
            c, s = q[joint.idx_q], q[joint.idx_q + 1]
        return axis_rotation(joint.axis, c, s), ca.DM.zeros(3)

    def _local_placements(self, q) -> list[tuple[ca.SX, ca.SX]]:
        """liMi: each joint frame in its parent's, (R, p) with x_parent = R x + p."""
        out = []
        for joint in self.joints:
            Rj, pj = self._joint_motion(joint, q)
            R0, p0 = ca.DM(joint.rotation), ca.DM(joint.translation)
            out.append((R0 @ Rj, R0 @ pj + p0))
        return out

    def placements(self, q) -> list[tuple[ca.SX, ca.SX]]:
        """oMi for every joint, (R, p) in the world frame."""
        world: list[tuple[ca.SX, ca.SX]] = []
        for joint, (R, p) in zip(self.joints, self._local_placements(q), strict=True):
            if joint.parent == 0:
                world.append((R, p))
            else:
                Rp, pp = world[joint.parent - 1]
                world.append((Rp @ R, Rp @ p + pp))
        return world

    def tool_pose(self, q) -> tuple[ca.SX, ca.SX]:
        """(R, p): the tool frame's rotation (tool to world) and position [m]."""
        R, p = self.placements(q)[self.tool_joint - 1]
        return R @ ca.DM(self.tool_rotation), R @ ca.DM(self.tool_translation) + p

    def configuration_rate(self, q, v) -> ca.SX:
        """dq/dt for joint velocities v (:func:`.joints.configuration_rate`)."""
        return configuration_rate(self.slots, q, v)

    def time_derivative(self, expr, t, q, v, s, s_dot) -> ca.SX:
        """d expr / dt for expr of (t, q, s) along the motion: q_dot from v and the foot
        point's rate s_dot (automatic differentiation)."""
        dx = ca.vertcat(1.0, self.configuration_rate(q, v), s_dot)
        return ca.jtimes(expr, ca.vertcat(t, q, s), dx)

    def integrate(self, q, dq) -> ca.SX:
        """q (+) dq (:func:`.joints.integrate`)."""
        return integrate(self.slots, q, dq)

    def tool_jacobian(self, q, v) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(p, J, dJ/dt v): the tool position, its 6 x nv LOCAL_WORLD_ALIGNED Jacobian
        ((p_dot, omega) = J v) and the drift dJ/dt v, by automatic differentiation."""
        R, p = self.tool_pose(q)
        qdot = self.configuration_rate(q, v)
        p_dot = ca.jtimes(p, q, qdot)
        # omega from R_dot R^T; exact, since R_dot = d/dt R along q_dot
        R_dot = ca.reshape(ca.jtimes(ca.reshape(R, 9, 1), q, qdot), 3, 3)
        W = R_dot @ R.T
        omega = ca.vertcat(W[2, 1], W[0, 2], W[1, 0])
        twist = ca.vertcat(p_dot, omega)
        J = ca.jacobian(twist, v)
        drift = ca.jtimes(twist, q, qdot)  # d/dt (J v) at constant v
        return p, J, drift

    # --------------------------------------------------------------- dynamics
    def rnea(self, q, v, a, pi, gravity: bool = True) -> ca.SX:
        """M(q) a + C(q, v) v [+ D(q)] for standard parameters ``pi`` (10 per body), M with
        the joints' armature (rotor inertia) on its diagonal."""
        local = self._local_placements(q)
        n = len(self.joints)
        vel: list[Any] = [None] * n  # (linear, angular) of each body, filled in order
        acc: list[Any] = [None] * n
        force: list[Any] = [None] * n
        a0 = -ca.DM(self.gravity) if gravity else ca.DM.zeros(3)
        for i, joint in enumerate(self.joints):
            R, p = local[i]
            S_lin, S_ang = self._subspace(joint)
            qd, qdd = v[joint.idx_v], a[joint.idx_v]
            if joint.parent == 0:
                vp_lin, vp_ang = ca.DM.zeros(3), ca.DM.zeros(3)
                ap_lin, ap_ang = a0, ca.DM.zeros(3)
            else:
                (vp_lin, vp_ang), (ap_lin, ap_ang) = vel[joint.parent - 1], acc[joint.parent - 1]
            # parent motion expressed in this joint's frame
            v_lin = R.T @ (vp_lin + ca.cross(vp_ang, p))
            v_ang = R.T @ vp_ang
            a_lin = R.T @ (ap_lin + ca.cross(ap_ang, p))
            a_ang = R.T @ ap_ang
            vj_lin, vj_ang = S_lin * qd, S_ang * qd
            # a += v x vj (motion cross product) + S qdd
            a_lin = a_lin + ca.cross(v_ang, vj_lin) + ca.cross(v_lin, vj_ang) + S_lin * qdd
            a_ang = a_ang + ca.cross(v_ang, vj_ang) + S_ang * qdd
            v_lin, v_ang = v_lin + vj_lin, v_ang + vj_ang
            vel[i], acc[i] = (v_lin, v_ang), (a_lin, a_ang)
            m, mc, Ibar = _inertia(pi[10 * i : 10 * i + 10])
            h_lin, h_ang = m * v_lin - ca.cross(mc, v_ang), ca.cross(mc, v_lin) + Ibar @ v_ang
            f_lin = m * a_lin - ca.cross(mc, a_ang) + ca.cross(v_ang, h_lin)
            f_ang = (
                ca.cross(mc, a_lin) + Ibar @ a_ang + ca.cross(v_ang, h_ang) + ca.cross(v_lin, h_lin)
            )
            force[i] = [f_lin, f_ang]
        tau: list[Any] = [None] * self.nv
        for i in reversed(range(n)):
            joint = self.joints[i]
            S_lin, S_ang = self._subspace(joint)
            f_lin, f_ang = force[i]
            tau[joint.idx_v] = ca.dot(S_lin, f_lin) + ca.dot(S_ang, f_ang)
            if joint.parent != 0:
                R, p = local[i]
                fp_lin = R @ f_lin
                parent = force[joint.parent - 1]
                parent[0] = parent[0] + fp_lin
                parent[1] = parent[1] + R @ f_ang + ca.cross(p, fp_lin)
        armature = np.asarray(self.robot.model.armature, float)
        for j in np.flatnonzero(armature):  # the rotors' inertia, as Pinocchio's rnea adds it
            tau[j] = tau[j] + float(armature[j]) * a[int(j)]
        return ca.vertcat(*tau)

    @staticmethod
    def _subspace(joint: _Joint) -> tuple[ca.DM, ca.DM]:
        axis = ca.DM(joint.axis)
        if joint.kind == "prismatic":
            return axis, ca.DM.zeros(3)
        return ca.DM.zeros(3), axis

    def slotine_li_torque(self, q, v, v_ref, a_ref, pi) -> ca.SX:
        """M(q) a_ref + C(q, v) v_ref + D(q) with the Christoffel C (eqs. 32, 36).

        C is symmetric bilinear in its velocity arguments, so C(x) x - C(y) y = C(x + y)(x - y):
        with x = (v + v_ref)/2, y = (v - v_ref)/2 two Newton-Euler passes give the mixed term.
        """
        x, y = polarised(v, v_ref)
        zero = ca.DM.zeros(self.nv)
        return self.rnea(q, x, a_ref, pi) - self.rnea(q, y, zero, pi, gravity=False)

    def mass_matrix(self, q, pi) -> ca.SX:
        """M(q), the Jacobian of M a + D in a (exact: the expression is linear in a)."""

        def of(q, pi):
            a = ca.SX.sym("a", self.nv)
            zero = ca.DM.zeros(self.nv)
            return ca.substitute(ca.jacobian(self.rnea(q, zero, a, pi), a), a, zero)

        return on_leaves(of, q, pi)

    def coriolis_matrix(self, q, v, pi) -> ca.SX:
        """C(q, v), the Christoffel Coriolis matrix: the Jacobian of C(q, v) w in w."""

        def of(q, v, pi):
            w = ca.SX.sym("w", self.nv)
            zero = ca.DM.zeros(self.nv)
            Cw = self.slotine_li_torque(q, v, w, zero, pi) - self.rnea(q, zero, zero, pi)
            return ca.substitute(ca.jacobian(Cw, w), w, zero)

        return on_leaves(of, q, v, pi)

    def energy(self, q, v, pi) -> ca.SX:
        """The kinetic plus potential energy [J] for standard parameters ``pi``: v^T M v / 2
        and -g . (sum of each body's m p + R (m c)), Pinocchio's conventions."""
        zero = ca.DM.zeros(self.nv)
        kinetic = 0.5 * ca.dot(v, self.rnea(q, zero, v, pi) - self.rnea(q, zero, zero, pi))
        moment: Any = ca.DM.zeros(3)
        for i, (R, p) in enumerate(self.placements(q)):
            m, mc, _ = _inertia(pi[10 * i : 10 * i + 10])
            moment = moment + m * p + R @ mc
        return kinetic - ca.dot(ca.DM(self.gravity), moment)

    def forward_dynamics(self, q, v, tau, pi) -> ca.SX:
        """The acceleration with M a + C v + D = tau (a linear solve of the symbolic M)."""
        zero = ca.DM.zeros(self.nv)
        bias = self.rnea(q, v, zero, pi)
        return _spd_solve(self.mass_matrix(q, pi), tau - bias)


def on_leaves(of: Callable[..., ca.SX], *args) -> ca.SX:
    """``of(*args)`` differentiated on fresh symbols for the arguments that are expressions,
    which are then substituted: the automatic differentiation inside ``of`` stops at its
    arguments. Differentiating through an argument's own expression (a plant's RK4 stage
    state, which holds the governor's sqrt at rest) multiplies its infinite partial
    derivatives by structural zeros that CasADi keeps, and 0 * inf is NaN."""
    leaves, values, call = [], [], []
    for x in args:
        if isinstance(x, ca.SX) and not x.is_valid_input():
            leaf = ca.SX.sym("leaf", x.sparsity())
            leaves.append(leaf)
            values.append(x)
            call.append(leaf)
        else:
            call.append(x)
    out = of(*call)
    return ca.substitute([out], leaves, values)[0] if leaves else out


def _inertia(p) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(m, m c, I about the joint origin) from Pinocchio's dynamic parameters."""
    m, mc = p[0], p[1:4]
    Ixx, Ixy, Iyy, Ixz, Iyz, Izz = p[4], p[5], p[6], p[7], p[8], p[9]
    Ibar = ca.vertcat(
        ca.horzcat(Ixx, Ixy, Ixz), ca.horzcat(Ixy, Iyy, Iyz), ca.horzcat(Ixz, Iyz, Izz)
    )
    return m, mc, Ibar


def _spd_solve(M, b):
    """M^-1 b for a symmetric positive definite M, by an unpivoted LDL^T factorisation."""
    n = M.shape[0]
    L: list[list[Any]] = [[None] * n for _ in range(n)]
    d: list[Any] = [None] * n
    for j in range(n):
        dj = M[j, j]
        for k in range(j):
            dj = dj - L[j][k] * L[j][k] * d[k]
        d[j] = dj
        for i in range(j + 1, n):
            lij = M[i, j]
            for k in range(j):
                lij = lij - L[i][k] * L[j][k] * d[k]
            L[i][j] = lij / dj
    y: list[Any] = [None] * n
    for i in range(n):
        yi = b[i]
        for k in range(i):
            yi = yi - L[i][k] * y[k]
        y[i] = yi
    x: list[Any] = [None] * n
    for i in reversed(range(n)):
        xi = y[i] / d[i]
        for k in range(i + 1, n):
            xi = xi - L[k][i] * x[k]
        x[i] = xi
    return ca.vertcat(*x)


# ---------------------------------------------------------------------- verification
CHECK_TOLERANCE = 1e-9
"""Largest relative mismatch with Pinocchio the compiled engine accepts."""


@dataclass(frozen=True)
class ModelCheck:
    """The largest relative mismatch of each quantity with Pinocchio."""

    mismatches: dict[str, float]

    @property
    def worst(self) -> tuple[str, float]:
        return max(self.mismatches.items(), key=lambda kv: kv[1])


_CHECK_FUNCTIONS: dict[bytes, ca.Function] = {}
"""The traced check function by the arm's structure (:func:`_check_function`)."""


def _check_function(arm: SymbolicArm) -> ca.Function:
    """(q, v, w, a, pi) -> p, J, dJ/dt v, M, C, g, forward dynamics, regressor, energy. Every
    quantity takes the inertial parameters as an input, so one trace serves every arm of the
    same kinematic structure (a sweep over payloads traces it once)."""
    parts = [np.array([arm.nq, arm.nv, arm.tool_joint], float), arm.gravity]
    parts += [arm.tool_rotation.ravel(), arm.tool_translation]
    parts += [np.asarray(arm.robot.model.armature, float)]  # baked into rnea
    for j in arm.joints:
        parts += [np.array([j.parent, j.idx_q, j.idx_v], float), j.rotation.ravel()]
        parts += [j.translation, j.axis, np.frombuffer(j.kind.encode(), np.uint8).astype(float)]
    key = np.concatenate(parts).tobytes()
    if key not in _CHECK_FUNCTIONS:
        nq, nv = arm.nq, arm.nv
        q, v, w, a = (ca.SX.sym(n, k) for n, k in ((Sig.Q, nq), (Sig.V, nv), ("w", nv), ("a", nv)))
        pi = ca.SX.sym("pi", len(arm.parameters))
        p, J, drift = arm.tool_jacobian(q, v)
        zero = ca.DM.zeros(nv)
        Y = ca.jacobian(arm.slotine_li_torque(q, v, w, a, pi), pi)
        outputs = [p, J, drift, arm.mass_matrix(q, pi), arm.coriolis_matrix(q, v, pi)]
        outputs += [arm.rnea(q, zero, zero, pi), arm.forward_dynamics(q, v, a, pi), Y]
        outputs += [arm.energy(q, v, pi)]
        if len(_CHECK_FUNCTIONS) > 16:
            _CHECK_FUNCTIONS.clear()
        _CHECK_FUNCTIONS[key] = ca.Function("check", [q, v, w, a, pi], outputs)
    return _CHECK_FUNCTIONS[key]


class CheckedArms:
    """The :class:`SymbolicArm` of each distinct robot among ``robots`` (the same object
    twice is one arm), each checked against Pinocchio (:func:`check_against_pinocchio`,
    which raises :class:`ModelError` beyond its tolerance). Called with a robot, gives its
    arm."""

    def __init__(self, robots):
        self.arms: dict[int, SymbolicArm] = {}
        self.mismatches: dict[str, float] = {}
        """The largest relative mismatch with Pinocchio per quantity, over every arm."""
        for robot in robots:
            if id(robot) in self.arms:
                continue
            arm = self.arms[id(robot)] = SymbolicArm(robot)
            for name, err in check_against_pinocchio(arm).mismatches.items():
                self.mismatches[name] = max(self.mismatches.get(name, 0.0), err)

    def __call__(self, robot: Robot) -> SymbolicArm:
        return self.arms[id(robot)]


def _symmetric(upper: np.ndarray) -> np.ndarray:
    """The symmetric matrix of which ``upper`` holds the upper triangle (``pin.crba``)."""
    return np.triu(upper) + np.triu(upper, 1).T


def check_against_pinocchio(
    arm: SymbolicArm, samples: int = 8, seed: int = 0, tolerance: float = CHECK_TOLERANCE
) -> ModelCheck:
    """Compare p, J, dJ/dt v, M, C, g, forward dynamics, the regressor and the energy with
    Pinocchio on
    random states; raise :class:`ModelError` naming the largest mismatch above ``tolerance``
    (relative to the quantity's size, floored at 1)."""
    robot = arm.robot
    model, data = robot.model, robot.model.createData()
    nq, nv = arm.nq, arm.nv
    f = _check_function(arm)
    rng = np.random.default_rng(seed)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    worst: dict[str, float] = {}
    for _ in range(samples):
        qs = pin.randomConfiguration(model, -np.pi * np.ones(nq), np.pi * np.ones(nq))
        qs = np.where(np.isfinite(qs), qs, 0.0)
        vs, ws, acc = (rng.uniform(-2, 2, nv) for _ in range(3))
        out = [np.asarray(x, float) for x in f(qs, vs, ws, acc, arm.parameters)]
        pin.computeJointJacobiansTimeVariation(model, data, qs, vs)
        pin.updateFramePlacements(model, data)
        ref = {
            Quantity.P: data.oMf[robot.frame_id].translation,
            Quantity.J: pin.getFrameJacobian(model, data, robot.frame_id, lwa),
            "dJ/dt v": pin.getFrameJacobianTimeVariation(model, data, robot.frame_id, lwa) @ vs,
            Quantity.M: pin.crba(model, data, qs),
            Quantity.C: pin.computeCoriolisMatrix(model, data, qs, vs),
            Quantity.G: pin.computeGeneralizedGravity(model, data, qs),
            "forward dynamics": pin.aba(model, data, qs, vs, acc),
            "regressor": robot.regressor(qs, vs, ws, acc),
            # v^T M v / 2 from crba, not computeKineticEnergy: Pinocchio 4.1's leaves out the
            # armature of a JointModelRevoluteUnaligned (the RTR's third joint)
            "energy": 0.5 * float(vs @ _symmetric(pin.crba(model, data, qs)) @ vs)
            + pin.computePotentialEnergy(model, data, qs),
        }
        for (name, expected), got in zip(ref.items(), out, strict=True):
            expected = np.asarray(expected, float)
            got = got.reshape(expected.shape)
            err = float(np.max(np.abs(got - expected), initial=0.0))
            err /= max(1.0, float(np.max(np.abs(expected), initial=0.0)))
            worst[name] = max(worst.get(name, 0.0), err)
    result = ModelCheck(worst)
    name, err = result.worst
    if not err <= tolerance:
        raise ModelError(
            literal(f"{robot.name}: the symbolic model disagrees with Pinocchio on {name} "
                    f"(relative error {err:.3g} > {tolerance:g})")
            + "; use {engine}: pinocchio",
            mentions=("engine",),
        )  # fmt: skip
    return result
