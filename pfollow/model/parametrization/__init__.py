"""Partial parametrisations of the dynamics: tau = tau_known + Y1 a (paper eq. 3).

A parametrisation splits the controller's model of
``M(q) a_ref + C(q, v) v_ref + D(q)`` into a known part ``M0 a_ref + C0 v_ref + D0`` and
``Y1(q, v, v_ref, a_ref) a`` with ``a`` the unknown parameters. The known part is always
``model.reference_torque - Y1 a_model`` where ``a_model`` are the parameter values in the
controller's model, so the split is exact by construction and ``a_model`` never enters the
control law.
"""

from __future__ import annotations

from collections.abc import Sequence

from ...exceptions import InvalidParameter
from ..consistency import Consistency
from ..robot import Robot
from .base import Parametrization
from .combinations import BaseParametrization
from .friction import FrictionParameters
from .log_cholesky import LogCholeskyParameters
from .paper_rtr import PaperRTRParameters
from .standard import StandardParameters

PARAMETRIZATIONS = {
    "standard": StandardParameters,
    "base": BaseParametrization,
    "log_cholesky": LogCholeskyParameters,
    "paper_rtr": PaperRTRParameters,
}
"""``controller.dynamic.parametrization``: the class of each choice."""


def make_parametrization(
    kind: str, model: Robot, unknown: Sequence[str], scales: Sequence[float] | None = None
) -> Parametrization:
    """The parametrisation ``kind`` (:data:`PARAMETRIZATIONS`) of ``unknown`` on ``model``."""
    if kind not in PARAMETRIZATIONS:
        raise InvalidParameter(
            f"{kind!r} is not one of {list(PARAMETRIZATIONS)}", name="parametrization"
        )
    if kind != "standard" and scales is not None:
        raise InvalidParameter("only for the standard parametrization", name="scales")
    if kind == "paper_rtr":
        return PaperRTRParameters(model, unknown)
    if kind == "base":
        return BaseParametrization(model, unknown)
    if kind == "log_cholesky":
        return LogCholeskyParameters(model, unknown)
    return StandardParameters(model, unknown, scales=scales)


__all__ = [
    "PARAMETRIZATIONS",
    "BaseParametrization",
    "Consistency",
    "FrictionParameters",
    "LogCholeskyParameters",
    "PaperRTRParameters",
    "Parametrization",
    "StandardParameters",
    "make_parametrization",
]
