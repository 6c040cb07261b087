"""Rotations as CasADi expressions (numbers too: a ``DM`` or an array in, a ``DM`` out): the
skew matrix of a vector and its inverse (:func:`skew`, :func:`vee`), the exponential map
(:func:`exp3`, and :func:`axis_rotation` for a joint's rotation given by its angle's cosine
and sine) and its inverse on rotation matrices (:func:`log3`). Conventions are Pinocchio's:
``skew(a) @ b = a x b``, ``exp3(theta n)`` rotates by theta [rad] about the unit axis n, and
``log3(R)`` is the rotation vector theta n with theta in [0, pi]."""

from __future__ import annotations

from typing import Any

import casadi as ca

__all__ = ["axis_rotation", "exp3", "log3", "skew", "vee"]

SMALL = 1e-4
"""Below this 1 - cos(theta) (:func:`log3`; theta below about 0.014 rad) or theta^2
(:func:`exp3`; theta below 0.01 rad) the two use their series, whose error there is below
1e-13, so that values and derivatives stay exact where the closed forms are 0 / 0."""


def skew(x) -> Any:
    """The 3 x 3 matrix [x]_x with [x]_x y = x x y."""
    return ca.vertcat(
        ca.horzcat(0, -x[2], x[1]), ca.horzcat(x[2], 0, -x[0]), ca.horzcat(-x[1], x[0], 0)
    )


def vee(S) -> Any:
    """The vector of a skew matrix (the inverse of :func:`skew`); of any 3 x 3 matrix, the
    vector of its skew part (S - S^T) / 2."""
    return 0.5 * ca.vertcat(S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1])


def axis_rotation(axis, cos, sin) -> Any:
    """Rodrigues' rotation about a unit ``axis`` by the angle whose cosine and sine are
    ``cos`` and ``sin``: I + sin K + (1 - cos) K^2, K = skew(axis)."""
    K = skew(ca.DM(axis))
    return ca.DM.eye(3) + sin * K + (1 - cos) * (K @ K)


def exp3(w) -> Any:
    """The rotation exp([w]_x) of the rotation vector w = theta n [rad]: Rodrigues'
    I + sin(theta)/theta K + (1 - cos(theta))/theta^2 K^2 with K = skew(w), the two factors
    by their series 1 - t/6 + t^2/120 and 1/2 - t/24 + t^2/720 (t = theta^2) near 0."""
    t = ca.dot(w, w)
    theta = ca.sqrt(ca.if_else(t < SMALL, 1.0, t))
    small = t < SMALL
    a = ca.if_else(small, 1.0 - t / 6.0 + t * t / 120.0, ca.sin(theta) / theta)
    b = ca.if_else(small, 0.5 - t / 24.0 + t * t / 720.0, (1.0 - ca.cos(theta)) / (theta * theta))
    K = skew(w)
    return ca.DM.eye(3) + a * K + b * (K @ K)


def log3(R) -> Any:
    """log3 of a rotation matrix: theta n, the rotation vector [rad].

    theta / sin(theta) times the axial vector of (R - R^T) / 2 (:func:`vee`); near the
    identity, where theta / sin(theta) is 0 / 0, its series 1 + x/3 + 2 x^2/15 in
    x = 1 - cos(theta) (error O(x^3), below 1e-13 for x < :data:`SMALL`), so that the value
    and its derivatives are exact there too. (At theta = pi the axis is undefined, as for any
    log3.)
    """
    c = ca.fmin(ca.fmax(0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0), -1.0), 1.0)
    x = 1.0 - c
    small = x < SMALL
    # acos's derivative is infinite at c = 1: near the identity its branch is not taken, but
    # CasADi's if_else adds both branches' derivatives (0 * inf = NaN), so it gets c = 0 there
    theta = ca.acos(ca.if_else(small, 0.0, c))
    safe = ca.if_else(small, 1.0, theta / ca.sin(ca.if_else(small, 1.0, theta)))
    factor = ca.if_else(small, 1.0 + x / 3.0 + 2.0 * x**2 / 15.0, safe)
    return factor * vee(R)
