"""Standard inertial parameters: names, and the physical validity checks of a model.

Pinocchio orders the ten standard parameters of a body, expressed in its joint frame, as
``(m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`` where ``c`` is the centre of mass
[m] and ``I`` the rotational inertia about the joint frame origin [kg m^2]
(``Inertia.toDynamicParameters``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInertia, ModelError

PARAMETER_SUFFIXES = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
"""Names of the ten standard parameters of one body, in Pinocchio's order."""


def body_names(model: pin.Model) -> list[str]:
    """Name of the link carried by each joint 1..njoints-1 (the first BODY frame on it)."""
    names = []
    for j in range(1, model.njoints):
        name = model.names[j]
        for frame in model.frames:
            if frame.parentJoint == j and frame.type == pin.FrameType.BODY:
                name = frame.name
                break
        names.append(name)
    return names


def parameter_names(model: pin.Model) -> list[str]:
    """``"<link>.<suffix>"`` for every standard parameter, in the regressor's column order."""
    return [f"{b}.{p}" for b in body_names(model) for p in PARAMETER_SUFFIXES]


def standard_parameters(model: pin.Model) -> np.ndarray:
    """The stacked standard parameter vector pi (10 per body) such that Y pi = rnea."""
    return np.concatenate(
        [model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)]
    )


MAX_MASS = 1e6
"""The heaviest body pfollow simulates [kg] (a large industrial arm's link is about 1e3 kg);
beyond it the mass matrix's round-off swamps the lighter links."""
MAX_EXTENT = 1e3
"""The farthest centre of mass from its joint [m]."""


def check_inertia(name: str, inertia: pin.Inertia, rtol: float = 1e-9) -> None:
    """Raise :class:`InvalidInertia` unless ``inertia`` is physically realisable.

    Checks: finite values; mass >= 0, and a body of zero mass carries no inertia (a massless
    link such as the RTR's link 1); rotational inertia about the centre of mass positive
    semi-definite and satisfying the triangle inequality on its principal moments
    (I_1 + I_2 >= I_3; equality holds for a thin rod, whose axial moment is zero).
    """
    mass = float(inertia.mass)
    com = np.asarray(inertia.lever, dtype=float)
    rot = np.asarray(inertia.inertia, dtype=float)
    if not (np.isfinite(mass) and np.all(np.isfinite(com)) and np.all(np.isfinite(rot))):
        raise InvalidInertia(f"body {name!r}: inertial values are not finite")
    if mass < 0.0:
        raise InvalidInertia(f"body {name!r}: mass {mass:g} kg is negative; it must be >= 0")
    if mass > MAX_MASS or np.abs(rot).max() > MAX_MASS * MAX_EXTENT**2:
        raise InvalidInertia(
            f"body {name!r}: mass {mass:g} kg (rotational inertia up to {np.abs(rot).max():g} "
            f"kg m^2) is beyond what pfollow simulates (at most {MAX_MASS:g} kg and "
            f"{MAX_MASS * MAX_EXTENT**2:g} kg m^2): check the URDF's units"
        )
    if np.abs(com).max() > MAX_EXTENT:
        raise InvalidInertia(
            f"body {name!r}: centre of mass {com.tolist()} m is more than {MAX_EXTENT:g} m from "
            "its joint: check the URDF's units"
        )
    scale = max(np.abs(rot).max(), 1e-12)
    if mass == 0.0:
        if np.abs(rot).max() > 0.0:
            raise InvalidInertia(f"body {name!r}: zero mass but non-zero rotational inertia")
        return
    eig = np.linalg.eigvalsh(0.5 * (rot + rot.T))
    if eig[0] < -rtol * scale:
        raise InvalidInertia(
            f"body {name!r}: rotational inertia is not positive semi-definite "
            f"(principal moments {eig.tolist()} kg m^2)"
        )
    if eig[0] + eig[1] < eig[2] - rtol * scale:
        raise InvalidInertia(
            f"body {name!r}: principal moments {eig.tolist()} kg m^2 violate the triangle "
            "inequality I_1 + I_2 >= I_3"
        )


def check_model_inertias(model: pin.Model) -> None:
    """Check every body of ``model`` with :func:`check_inertia`; the total mass must be > 0."""
    names = body_names(model)
    for j, name in zip(range(1, model.njoints), names, strict=True):
        check_inertia(name, model.inertias[j])
    if sum(model.inertias[j].mass for j in range(1, model.njoints)) <= 0.0:
        raise InvalidInertia("the model has no mass: at least one moving body needs mass > 0")


def check_urdf_inertials(path: str | Path) -> None:
    """Raise unless every ``<inertial>`` of the URDF at ``path`` has finite numeric values.

    Pinocchio's URDF parser reports an unparsable mass or inertia (e.g. ``nan``) on stderr and
    then drops the whole ``<inertial>`` element, silently making the link massless; this check
    turns that into an error naming the link and the value.
    """
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: not a valid URDF ({exc})") from exc
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        fields = [("mass", "value")] + [
            ("inertia", k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ]
        for tag, attr in fields:
            elem = inertial.find(tag)
            text = None if elem is None else elem.get(attr)
            try:
                value = math.nan if text is None else float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise InvalidInertia(
                    f"{path}: link {link.get('name')!r}: <{tag} {attr}={text!r}> "
                    "must be a finite number"
                )
