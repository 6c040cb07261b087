"""Controller gains: stored read-only, with a revision count (their validation is in
:mod:`pfollow.validation`, below the layers that take numbers)."""

from __future__ import annotations

import numpy as np

from ..validation import gain_matrix, nonnegative_vector, per_joint_vector

__all__ = ["Gain", "gain_matrix", "nonnegative_vector", "per_joint_vector", "revision"]


class Gain:
    """A controller's gain attribute, stored read-only.

    Reading the attribute gives the array; assigning it (``ctl.Kd = 2 * ctl.Kd``) stores a
    read-only float copy and advances the owner's :func:`revision`, so that functions built
    from the old value are built again. The array is read-only because an in-place change
    (``ctl.Kd[0, 0] = 5``, ``ctl.Kd *= 2``) would go unseen: it raises instead. Validation
    stays in the constructors.
    """

    def __set_name__(self, owner, name: str) -> None:
        self.name = "_" + name

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        return obj.__dict__[self.name]

    def __set__(self, obj, value) -> None:
        arr = np.array(value, dtype=float)
        arr.flags.writeable = False
        obj.__dict__[self.name] = arr
        obj.__dict__[_REVISION] = revision(obj) + 1


_REVISION = "_gain_revision"


def revision(obj) -> int:
    """How many times a :class:`Gain` of ``obj`` has been assigned."""
    return obj.__dict__.get(_REVISION, 0)
