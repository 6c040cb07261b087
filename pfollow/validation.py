"""Validation of numbers the library receives: gains (a scalar, a per-axis vector or a
symmetric matrix) and per-joint vectors. Below every layer that takes such numbers (the
controllers, the plant's disturbances)."""

from __future__ import annotations

import numpy as np

from .exceptions import InvalidParameter

__all__ = ["gain_matrix", "nonnegative_vector", "per_joint_vector"]


def gain_matrix(value, n: int, name: str) -> np.ndarray:
    """Return ``value`` as an ``n x n`` symmetric positive definite matrix.

    ``value`` may be a positive scalar (times identity), a vector of ``n`` positive numbers
    (a diagonal) or an ``n x n`` symmetric positive definite matrix. Anything else raises
    :class:`InvalidParameter` naming ``name``.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(
            f"{value!r} is not a number, a vector or a matrix", name=name
        ) from exc
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{value!r} has non-finite entries", name=name)
    if arr.ndim == 0:
        if arr <= 0.0:
            raise InvalidParameter(f"{float(arr):g} must be > 0", name=name)
        return float(arr) * np.eye(n)
    if arr.ndim == 1:
        if arr.shape != (n,):
            raise InvalidParameter(f"expected {n} values, got {arr.shape[0]}", name=name)
        if np.any(arr <= 0.0):
            raise InvalidParameter(f"all entries of {arr.tolist()} must be > 0", name=name)
        return np.diag(arr)
    if arr.shape != (n, n):
        raise InvalidParameter(f"expected a {n}x{n} matrix, got shape {arr.shape}", name=name)
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=1e-12 * np.abs(arr).max()):
        raise InvalidParameter("the matrix is not symmetric", name=name)
    eig = np.linalg.eigvalsh(arr)
    if eig[0] <= 0.0:
        raise InvalidParameter(
            f"the matrix is not positive definite (eigenvalues {eig.tolist()})", name=name
        )
    return arr.copy()


def nonnegative_vector(value, n: int, name: str) -> np.ndarray:
    """Return ``value`` (scalar or ``n`` values) as a vector of ``n`` numbers >= 0."""
    arr = per_joint_vector(value, n, name, "a number >= 0")
    if np.any(arr < 0.0):
        raise InvalidParameter(f"expected a number >= 0 or {n} of them, got {value!r}", name=name)
    return arr


def per_joint_vector(value, n: int, name: str, what: str = "a number") -> np.ndarray:
    """Return ``value`` (one number for every joint, or ``n`` values) as ``n`` finite numbers;
    anything else raises :class:`InvalidParameter` naming ``name``."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.full(0, np.nan)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"expected {what} or {n} of them, got {value!r}", name=name)
    return arr
