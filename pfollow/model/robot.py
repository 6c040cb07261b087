"""A fixed-base arm over Pinocchio: kinematics of a tool frame and the dynamic model.

Conventions: joint coordinates ``q`` (size ``nq``), velocities ``v`` (size ``nv``) as in
Pinocchio; the paper's theta is ``q`` and theta_dot is ``v``. Tool quantities are in the world
frame: the position Jacobian is the linear part of the frame Jacobian in
``LOCAL_WORLD_ALIGNED`` (origin at the tool, axes of the world), so ``p_dot = J v``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..exceptions import (
    FrameNotFound,
    ModelError,
    RobotNotFound,
    UnsupportedRobot,
)
from ..validation import nonnegative_vector
from .inertia import (
    check_model_inertias,
    check_urdf_inertials,
    parameter_names,
    standard_parameters,
)
from .meshes import warn_missing_meshes
from .urdf_files import example_urdf, reduced_model
from .urdf_native import native_call

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

SUPPORTED_JOINTS = {
    "JointModelRX": "revolute",
    "JointModelRY": "revolute",
    "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}
"""Pinocchio joint models pfollow handles, with the URDF kind each comes from."""

TASK_DIMENSIONS = (3, 6)
"""Dimensions of the path-following tasks: the tool's position (3), or position and tool
orientation (6). An arm with more joints than its task is redundant
(:mod:`pfollow.control.redundancy`); one with fewer, the stage refuses."""


class ToolKinematics(NamedTuple):
    """Position of the tool and its Jacobian, from one pass of Pinocchio."""

    position: np.ndarray
    """p = k(q), the tool position in the world frame [m] (eq. 23)."""
    jacobian: np.ndarray
    """J(q), 3 x nv, world-aligned: p_dot = J v (eq. 24)."""
    jacobian_dot: np.ndarray
    """dJ/dt along the velocity v, 3 x nv: p_ddot = J a + J_dot v."""


def check_arm(model: pin.Model, name: str) -> None:
    """Raise unless ``model`` is an arm pfollow can control: revolute, continuous and
    prismatic joints only (a fixed base), physically valid inertias with some mass, finite
    gravity and a mass matrix that is positive definite. :class:`Robot` and ``pfollow
    inspect`` give the same verdict."""
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind not in SUPPORTED_JOINTS:
            raise UnsupportedRobot(
                f"{name}: joint {model.names[j]!r} is a {kind}; pfollow supports "
                "fixed-base arms with revolute, continuous and prismatic joints"
            )
    if model.nv < min(TASK_DIMENSIONS):
        raise UnsupportedRobot(
            f"{name}: the arm has {model.nv} degrees of freedom; the smallest task "
            f"(the tool's position on a path) needs {min(TASK_DIMENSIONS)}"
        )
    check_model_inertias(model)
    if not np.all(np.isfinite(model.gravity.linear)):
        raise ModelError(f"{name}: gravity {model.gravity.linear} is not finite")
    data = model.createData()
    M = pin.crba(model, data, pin.neutral(model))
    M = np.triu(M) + np.triu(M, 1).T
    if np.linalg.eigvalsh(M)[0] <= 0.0:
        raise ModelError(f"{name}: the mass matrix is singular (a joint moves no mass)")


def polarised(v, v_ref) -> tuple:
    """((v + v_ref)/2, (v - v_ref)/2), on numbers or CasADi expressions. C(q, .) is symmetric
    bilinear in its velocity arguments, so C(x) x - C(y) y = C(x + y)(x - y) = C(v) v_ref at
    these x, y: two Newton-Euler passes (or two of Pinocchio's regressors, the second without
    gravity and acceleration) give the Slotine-Li term C(q, v) v_ref (eqs. 32, 36)."""
    return 0.5 * (v + v_ref), 0.5 * (v - v_ref)


class Robot:
    """A fixed-base arm with a named end-effector (tool) frame.

    The model is validated at construction: finite and physically valid inertias
    (:func:`pfollow.model.inertia.check_inertia`), supported joint kinds, the frame exists. How
    many joints a task needs (3 for the tool's position, 6 for its pose; more make the arm
    redundant), the kinematic stage says.

    Args:
        model: a Pinocchio model (it is copied).
        frame: name of the end-effector frame.
        name: a label for messages and recordings.
        urdf_path: the URDF the model came from, if any (used by the viewer).
        package_dirs: directories where the URDF's ``package://`` meshes resolve.
        locked_joints: joints of the URDF fixed at a value to obtain ``model`` (see
            :meth:`from_urdf`); kept so the viewer can reduce the visual geometry alike.
    """

    def __init__(
        self,
        model: pin.Model,
        frame: str,
        *,
        name: str | None = None,
        urdf_path: str | os.PathLike | None = None,
        package_dirs: Sequence[str | os.PathLike] = (),
        locked_joints: Mapping[str, float] | None = None,
    ):
        self.model = pin.Model(model)
        self.name = name or model.name
        self.urdf_path = None if urdf_path is None else str(urdf_path)
        self.package_dirs = [str(d) for d in package_dirs]
        self.locked_joints = dict(locked_joints or {})
        check_arm(self.model, self.name)
        if not self.model.existFrame(frame):
            raise FrameNotFound(frame, [f.name for f in self.model.frames])
        self.frame = frame
        self.frame_id = self.model.getFrameId(frame)
        self.data = self.model.createData()
        self.model_no_gravity = pin.Model(self.model)
        """A copy of :attr:`model` without gravity: its rnea and regressor give only the
        velocity-quadratic terms (the second half of :meth:`regressor`)."""
        self.model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self.model_no_gravity.createData()
        self.euclidean = self.model.nq == self.model.nv
        """Whether q (+) dq = q + dq: no continuous joint (whose q is a (cos, sin) pair)."""

    # ------------------------------------------------------------------ loading
    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        frame: str,
        package_dirs: Sequence[str | os.PathLike] = (),
        name: str | None = None,
        locked_joints: Mapping[str, float] | None = None,
    ) -> Robot:
        """Load a fixed-base arm from a URDF file.

        Args:
            locked_joints: joint name -> value [rad or m]: those joints are fixed
                (``pin.buildReducedModel``), e.g. the wrist of a 6-joint arm, so that the
                remaining joints match the 3-D position task.
        """
        path = Path(path)
        if not path.is_file():
            raise RobotNotFound(str(path))
        check_urdf_inertials(path)
        model = native_call(f"{path}: not a valid URDF", lambda: pin.buildModelFromUrdf(str(path)))
        warn_missing_meshes(path, [str(d) for d in package_dirs])
        locked = dict(locked_joints or {})
        if locked:
            model = reduced_model(model, locked)
        return cls(
            model,
            frame,
            name=name or path.stem,
            urdf_path=path,
            package_dirs=package_dirs,
            locked_joints=locked,
        )

    @classmethod
    def from_example(
        cls, name: str, frame: str, locked_joints: Mapping[str, float] | None = None
    ) -> Robot:
        """Load an arm shipped by example-robot-data (e.g. ``"ur5"``), with a fixed base."""
        path, package_dirs = example_urdf(name)
        return cls.from_urdf(
            path, frame, package_dirs=package_dirs, name=name, locked_joints=locked_joints
        )

    @classmethod
    def load(cls, robot: str | os.PathLike, frame: str, package_dirs=()) -> Robot:
        """Load ``robot``: a URDF path if such a file exists, else an example-robot-data name."""
        if Path(robot).suffix.lower() == ".urdf" or Path(robot).is_file():
            return cls.from_urdf(robot, frame, package_dirs)
        return cls.from_example(str(robot), frame)

    # ---------------------------------------------------------------- variants
    def with_parameters(self, parameters: np.ndarray) -> Robot:
        """A copy whose bodies have the standard parameters ``parameters`` (10 per body)."""
        parameters = np.asarray(parameters, dtype=float)
        if parameters.shape != (self.n_parameters,):
            raise ModelError(f"expected {self.n_parameters} parameters, got {parameters.shape}")
        model = pin.Model(self.model)
        for j in range(1, model.njoints):
            body = parameters[10 * (j - 1) : 10 * j]
            # FromDynamicParameters divides by the mass: a massless body is Inertia.Zero()
            model.inertias[j] = (
                pin.Inertia.Zero() if not np.any(body) else pin.Inertia.FromDynamicParameters(body)
            )
        return self._variant(model)

    def with_payload(
        self,
        mass: float,
        com: Sequence[float] = (0.0, 0.0, 0.0),
        inertia: np.ndarray | None = None,
        frame: str | None = None,
    ) -> Robot:
        """A copy carrying a rigid payload fixed to ``frame`` (default: the tool frame).

        Args:
            mass: payload mass [kg], >= 0.
            com: payload centre of mass in ``frame`` [m].
            inertia: 3x3 rotational inertia about the payload's centre of mass [kg m^2]
                (default zero: a point mass).
            frame: frame the payload is attached to.
        """
        frame = frame or self.frame
        if not self.model.existFrame(frame):
            raise FrameNotFound(frame, [f.name for f in self.model.frames])
        f = self.model.frames[self.model.getFrameId(frame)]
        rot = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
        payload = pin.Inertia(float(mass), np.asarray(com, dtype=float), rot)
        model = pin.Model(self.model)
        model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + f.placement.act(payload)
        return self._variant(model)

    def with_armature(self, armature) -> Robot:
        """A copy whose joints have the rotor inertia ``armature`` added (a number or one
        per joint [kg m^2, kg], >= 0): M(q) + diag(armature), in Pinocchio's ``crba``,
        ``aba`` and ``rnea`` as in MuJoCo's ``armature``."""
        values = nonnegative_vector(armature, self.nv, "armature")
        model = pin.Model(self.model)
        model.armature = model.armature + values
        return self._variant(model)

    def _variant(self, model: pin.Model) -> Robot:
        return Robot(
            model,
            self.frame,
            name=self.name,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            locked_joints=self.locked_joints,
        )

    def visual_model(self) -> pin.GeometryModel:
        """The URDF's visual geometry, reduced like the model (meshes resolved through
        ``package_dirs``). Raises :class:`ModelError` if the model has no URDF."""
        if self.urdf_path is None:
            raise ModelError(f"{self.name}: no URDF file to read the visual geometry from")
        full = native_call(
            f"{self.urdf_path}: not a valid URDF", lambda: pin.buildModelFromUrdf(self.urdf_path)
        )
        try:
            geom = pin.buildGeomFromUrdf(
                full, self.urdf_path, pin.GeometryType.VISUAL, package_dirs=self.package_dirs
            )
        except (ValueError, RuntimeError) as exc:
            raise ModelError(f"{self.urdf_path}: cannot load the visual geometry ({exc})") from exc
        if self.locked_joints:
            _, geom = reduced_model(full, self.locked_joints, geom)
        return geom

    # ------------------------------------------------------------- properties
    @property
    def nq(self) -> int:
        """Size of the configuration vector q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (size of v and of the torque u)."""
        return self.model.nv

    @property
    def gravity(self) -> np.ndarray:
        """Gravity acceleration in the world frame [m/s^2]."""
        return self.model.gravity.linear.copy()

    @property
    def n_parameters(self) -> int:
        """Number of standard inertial parameters, 10 per body."""
        return 10 * (self.model.njoints - 1)

    @property
    def parameter_names(self) -> list[str]:
        """``"<link>.<name>"`` for each standard parameter, e.g. ``"link3.mc_x"``."""
        return parameter_names(self.model)

    @property
    def standard_parameters(self) -> np.ndarray:
        """Stacked standard inertial parameters pi (Pinocchio's order, about joint frames)."""
        return standard_parameters(self.model)

    @property
    def velocity_names(self) -> list[str]:
        """The joint of each velocity coordinate (nv names)."""
        model = self.model
        return [model.names[j] for j in range(1, model.njoints) for _ in range(model.joints[j].nv)]

    @property
    def velocity_units(self) -> list[str]:
        """The unit of each joint coordinate's displacement: "m" (prismatic) or "rad" (nv)."""
        model = self.model
        return [
            "m" if "JointModelP" in model.joints[j].shortname() else "rad"
            for j in range(1, model.njoints)
            for _ in range(model.joints[j].nv)
        ]

    def neutral(self) -> np.ndarray:
        """The neutral configuration (zeros for revolute and prismatic joints)."""
        return pin.neutral(self.model)

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q (+) dq on the configuration manifold (``pin.integrate``)."""
        return pin.integrate(self.model, q, dq)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """The tangent vector dq with q0 (+) dq = q1 (``pin.difference``)."""
        return pin.difference(self.model, q0, q1)

    # --------------------------------------------------------------- kinematics
    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """p = k(q), position of the tool in the world frame [m] (eq. 23)."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id).translation.copy()

    def jacobian_position_world_aligned(self, q: np.ndarray) -> np.ndarray:
        """J(q) with p_dot = J v, 3 x nv (eq. 24)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, LWA)[:3].copy()

    def tool_kinematics(self, q: np.ndarray, v: np.ndarray) -> ToolKinematics:
        """p, J and dJ/dt at (q, v) from one kinematic pass."""
        model, data, fid = self.model, self.data, self.frame_id
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        p = pin.updateFramePlacement(model, data, fid).translation.copy()
        J = pin.getFrameJacobian(model, data, fid, LWA)[:3].copy()
        Jdot = pin.getFrameJacobianTimeVariation(model, data, fid, LWA)[:3].copy()
        return ToolKinematics(p, J, Jdot)

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, R, J): tool position [m], rotation (tool to world) and the 6 x nv Jacobian in
        LOCAL_WORLD_ALIGNED: (p_dot, omega) = J v, omega the world-frame angular velocity."""
        model, data, fid = self.model, self.data, self.frame_id
        J = pin.computeFrameJacobian(model, data, q, fid, LWA).copy()  # also places the frame
        oMf = data.oMf[fid]
        return oMf.translation.copy(), oMf.rotation.copy(), J

    # ----------------------------------------------------------------- dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), symmetric positive definite [kg, kg m, kg m^2] (eq. 1)."""
        return pin.crba(self.model, self.data, q).copy()

    def coriolis_matrix(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v), the Christoffel Coriolis matrix: M_dot = C + C^T (eq. 1)."""
        return pin.computeCoriolisMatrix(self.model, self.data, q, v).copy()

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """D(q), the generalized gravity [N, N m] (eq. 1)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """M a + C(q, v) v + D [N, N m] (``pin.rnea``)."""
        return pin.rnea(self.model, self.data, q, v, a).copy()

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The acceleration solving M a + C v + D = tau (``pin.aba``)."""
        return pin.aba(self.model, self.data, q, v, tau).copy()

    def reference_torque(
        self, q: np.ndarray, v: np.ndarray, v_ref: np.ndarray, a_ref: np.ndarray
    ) -> np.ndarray:
        """M(q) a_ref + C(q, v) v_ref + D(q) [N m, N], the model part of eq. (32).

        ``rnea(q, 0, a_ref)`` gives M a_ref + D; Pinocchio's Christoffel-consistent
        ``computeCoriolisMatrix`` gives C(q, v).
        """
        zero = np.zeros(self.model.nv)
        tau = pin.rnea(self.model, self.data, q, zero, np.asarray(a_ref, float)).copy()
        return tau + self.coriolis_matrix(q, v) @ np.asarray(v_ref, float)

    def regressor(
        self, q: np.ndarray, v: np.ndarray, v_ref: np.ndarray, a_ref: np.ndarray
    ) -> np.ndarray:
        """The Slotine-Li regressor Y, nv x n_parameters, on standard parameters.

        Y(q, v, v_ref, a_ref) pi = M(q) a_ref + C(q, v) v_ref + D(q) (eqs. 2, 36). Pinocchio's
        ``computeJointTorqueRegressor(q, x, a)`` gives M a + c(x, x) + D; polarising as in
        :meth:`reference_torque` gives the mixed term in two calls.
        """
        wp, wm = polarised(v, v_ref)
        return pin.computeJointTorqueRegressor(
            self.model, self.data, q, wp, a_ref
        ) - pin.computeJointTorqueRegressor(
            self.model_no_gravity, self._data_no_gravity, q, wm, np.zeros(self.model.nv)
        )

    def inverse_dynamics_regressor(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Y(q, v, a), nv x n_parameters, with Y pi = rnea(q, v, a) = M a + C v + D: the
        Slotine-Li regressor at v_ref = v, a_ref = a (:meth:`regressor`), in one call, since
        its second polarised term vanishes there."""
        return pin.computeJointTorqueRegressor(self.model, self.data, q, v, a)

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, frame={self.frame!r}, nq={self.nq}, nv={self.nv})"
