"""``pfollow identify``: the base parameters of a robot from recordings of its motion and
torques (:mod:`pfollow.model.identification`), against the URDF's values and, for a simulated
plant, the true ones."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import InvalidParameter, ModelError

if TYPE_CHECKING:  # the command line's start-up imports this module: nothing heavy at the top
    from ..model.consistent import ConsistentIdentification
    from ..model.identification import Identification
    from .recording import Recording

__all__ = [
    "IdentificationReport",
    "identify_recordings",
    "write_identified_urdf",
]

DEFAULT_CUTOFF = 10.0
"""As :data:`pfollow.model.identification.DEFAULT_CUTOFF` (the parser's default) [Hz]."""
ACCELERATIONS = ("forward", "midpoint", "central")
"""As :data:`pfollow.model.identification.ACCELERATIONS` (the parser's choices)."""


def recorded_acceleration(config: dict) -> str:
    """The acceleration scheme under which a recording's torques acted
    (:data:`pfollow.model.identification.ACCELERATIONS`), from its ``simulation`` section:
    ``forward`` under the Euler integrator (its own step), ``midpoint`` for RK4 with a
    sampled (held) torque, ``central`` for RK4 under continuous control; a recording that
    names neither (a log of a real arm) is taken as held torques: ``midpoint``."""
    simulation = config.get("simulation") or {}
    if simulation.get("integrator") == "euler":
        return "forward"
    return "central" if simulation.get("control") == "continuous" else "midpoint"


@dataclass(frozen=True)
class IdentificationReport:
    """What :func:`identify_recordings` found."""

    result: Identification
    truth: Any
    """beta of the simulated plant (model plus payload) when it differs from the model, or
    None."""
    validation: Any
    """Per joint, RMS(u - W beta) / RMS(u) on the validation recording."""
    joint_names: list[str]
    sources: list[str]
    consistent: ConsistentIdentification | None = None
    """The physically consistent estimate (``--consistent``), or None."""
    consistent_base: Any = None
    """beta of the consistent estimate (then the friction coefficients)."""
    bodies: tuple[str, ...] = ()
    """The link each body's parameters belong to (its joint's child link)."""
    urdf_standard: Any = None
    """The URDF's standard parameters (10 per body)."""
    true_standard: Any = None
    """The simulated plant's, when they differ from the URDF's, or None."""
    model: Any = None
    """The :class:`~pfollow.model.Robot` identified (the recordings' model)."""

    def table(self) -> str:
        """A Markdown table: each base parameter, its estimate and standard deviation, the
        consistent estimate's value (``--consistent``), the URDF's value and, where known,
        the truth; with ``--consistent`` a second table of each body's mass and centre of
        mass."""
        r, known, both = self.result, self.truth is not None, self.consistent is not None
        head = "| base parameter | estimate | std |" + (" consistent |" if both else "")
        head += " URDF |" + (" true |" if known else "")
        rows = [head, "|" + "---|" * head.count(" |")]
        for k, name in enumerate(r.names):
            cells = [name, f"{r.estimate[k]:.6g}", f"{r.std[k]:.3g}"]
            if both:
                cells.append(f"{self.consistent_base[k]:.6g}")
            cells.append(f"{r.model_values[k]:.6g}")
            if self.truth is not None:
                cells.append(f"{self.truth[k]:.6g}")
            rows.append("| " + " | ".join(cells) + " |")
        return "\n".join(rows) + ("\n\n" + self.body_table() if both else "")

    def body_table(self) -> str:
        """Each body's mass [kg] and centre of mass [m] (its joint's frame) of the consistent
        estimate, the URDF's and, where known, the truth; and lambda_min of its pseudo-inertia."""
        import numpy as np  # deferred, start-up: numpy only when used

        def mass_com(pi):
            body = np.asarray(pi).reshape(-1, 10)
            return body[:, 0], body[:, 1:4] / np.where(body[:, :1] > 0, body[:, :1], np.inf)

        consistent = self.consistent
        if consistent is None:
            return ""
        columns = [("consistent", consistent.standard), ("URDF", self.urdf_standard)]
        if self.true_standard is not None:
            columns.append(("true", self.true_standard))
        head = "| body | " + " | ".join(f"{n} m [kg] | {n} c [m]" for n, _ in columns)
        rows = [head + " | lambda_min(J) |", "|---|" + "---|---|" * len(columns) + "---|"]
        parts = [mass_com(pi) for _, pi in columns]
        for b, name in enumerate(self.bodies):
            cells = [name]
            for m, c in parts:
                cells += [f"{m[b]:.6g}", "(" + ", ".join(f"{x:.4g}" for x in c[b]) + ")"]
            cells.append(f"{consistent.margins[b]:.3g}")
            rows.append("| " + " | ".join(cells) + " |")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        r = self.result
        out: dict[str, Any] = {
            "sources": self.sources,
            "condition_number": r.condition_number,
            "samples": r.rows,
            "residual_rms": dict(zip(self.joint_names, r.residual_rms.tolist(), strict=True)),
            "base_parameters": [
                {"name": n, "estimate": float(e), "std": float(s), "urdf": float(m)}
                | ({} if self.truth is None else {"true": float(self.truth[k])})
                for k, (n, e, s, m) in enumerate(
                    zip(r.names, r.estimate, r.std, r.model_values, strict=True)
                )
            ],
        }
        if self.validation is not None:
            out["validation_relative_rms"] = dict(
                zip(self.joint_names, self.validation.tolist(), strict=True)
            )
        if self.consistent is not None:
            c = self.consistent
            for row, value in zip(out["base_parameters"], self.consistent_base, strict=True):
                row["consistent"] = float(value)
            out["consistent"] = {
                "standard_parameters": [
                    {"body": name, "parameters": c.standard[10 * b : 10 * b + 10].tolist(),
                     "urdf": self.urdf_standard[10 * b : 10 * b + 10].tolist(),
                     "lambda_min": float(c.margins[b])}
                    | ({} if self.true_standard is None
                       else {"true": self.true_standard[10 * b : 10 * b + 10].tolist()})
                    for b, name in enumerate(self.bodies)
                ],
                "parameter_order": ["m", "mc_x", "mc_y", "mc_z",
                                    "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz"],
                "friction": dict(zip(r.names[r.base.rank :], c.friction.tolist(), strict=True)),
                "residual_rms": dict(zip(self.joint_names, c.residual_rms.tolist(), strict=True)),
                "residual_against_least_squares": c.fit_ratio,
                "residual_slack": c.slack,
                "solver_status": c.status,
            }  # fmt: skip
        return out


def _robots(rec: Recording, source: str):
    """(model, plant robot) that a recording names (its resolved configuration)."""
    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .config import ConfigError

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .experiment import build_plant, load_robot

    # deferred, start-up: the configuration's schema only when used
    from .recorded_files import recorded_config

    # deferred, start-up: casadi, h5py, numpy ... only when used
    from .recording import RecordingError

    try:
        config = recorded_config(rec.config, rec.files, source)
        model = load_robot(config, "/")
        return model, build_plant(config, model).robot
    except ConfigError as exc:
        raise RecordingError(f"{source}: cannot rebuild the robot it names: {exc}") from exc


def identify_recordings(
    recordings: Sequence[str | Path | Recording],
    validation: str | Path | Recording | None = None,
    cutoff: float = DEFAULT_CUTOFF,
    stride: int = 5,
    friction: Sequence[str] = (),
    smoothing: float | None = None,
    consistent: bool = False,
    acceleration: str | None = None,
) -> IdentificationReport:
    """The base parameters of the robot that ``recordings`` name, by least squares on their
    filtered motion and torques, with the ``friction`` coefficients of every joint
    (``viscous``, ``coulomb``; Coulomb as tanh(v / ``smoothing``), by default the smoothing
    of the recorded plant's friction, else sign(v)); ``validation`` (a recording not used)
    gives the relative torque prediction error per joint; ``consistent``: also every body's
    standard parameters, physically consistent (:func:`pfollow.model.identify_consistent`).
    ``acceleration``: the scheme (:data:`ACCELERATIONS`), by default each recording's own
    (:func:`recorded_acceleration`). Recordings of different robots, without samples or
    unevenly spaced are refused, naming the file."""
    import numpy as np  # deferred, start-up: numpy only when used

    # deferred, start-up: numpy, pinocchio, scipy only when used
    from ..model.identifiability import base_parameters

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..model.identification import filtered_motion, identify_base

    # deferred, start-up: casadi, h5py, numpy ... only when used
    from .recording import Recording, RecordingError, load_recording

    if not recordings:
        raise InvalidParameter("give at least one recording", name="recordings")
    given = [*recordings, *([] if validation is None else [validation])]
    loaded = [(r if isinstance(r, Recording) else load_recording(r)) for r in given]
    sources = [str(r.path or f"recording {k}") for k, r in enumerate(loaded)]
    for rec, source in zip(loaded[1:], sources[1:], strict=True):  # all read before any work
        if rec.config.get("robot") != loaded[0].config.get("robot"):
            raise RecordingError(
                f"{source}: a run of another robot than {sources[0]} (robot sections differ); "
                "identify one robot at a time"
            )
    model, plant = _robots(loaded[0], sources[0])
    motions = [  # the validation's too, before any work: its refusal comes at once
        filtered_motion(
            r.t,
            r.q,
            r.v,
            r.u,
            cutoff,
            source=s,
            robot=model,
            acceleration=acceleration or recorded_acceleration(r.config),
        )
        for r, s in zip(loaded, sources, strict=True)
    ]
    held_out = motions.pop() if validation is not None else None
    base = base_parameters(model)
    recorded = (loaded[0].config.get("plant") or {}).get("friction") or {}
    if smoothing is None:
        smoothing = float(recorded.get("smoothing") or 0.0)
    result = identify_base(model, motions, base, stride, friction, smoothing)
    truth = None
    plant_friction = [
        np.broadcast_to(np.asarray(recorded.get(kind) or 0.0, float), (model.nv,))
        for kind in friction
    ]
    simulated = not np.allclose(plant.standard_parameters, model.standard_parameters)
    if simulated or any(np.any(f) for f in plant_friction):
        truth = np.concatenate([base.values(plant.standard_parameters), *plant_friction])
    checked = None if held_out is None else result.relative_rms(model, held_out)
    used = sources[: len(motions)]
    report = IdentificationReport(
        result, truth, checked, list(loaded[0].joint_names), used, model=model
    )
    if not consistent:
        return report

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..model.consistent import identify_consistent
    from ..model.inertia import body_names  # deferred, start-up: numpy, pinocchio only when used

    # deferred, start-up: numpy, pinocchio only when used
    from ..model.urdf_inertials import body_parts

    try:
        parts = body_parts(model)
    except ModelError:  # no URDF to split: whole bodies are kept physical
        parts = None
    known = None if parts is None else np.array([p.known for p in parts])
    found = identify_consistent(model, motions, stride, friction, smoothing, known)
    bodies = tuple(body_names(model.model)) if parts is None else tuple(p.link for p in parts)
    return replace(
        report, consistent=found, bodies=bodies,
        consistent_base=np.r_[base.values(found.standard), found.friction],
        urdf_standard=model.standard_parameters,
        true_standard=plant.standard_parameters if simulated else None,
    )  # fmt: skip


def write_identified_urdf(report: IdentificationReport) -> bytes:
    """The URDF of the report's robot with the consistent estimate's inertias
    (:func:`pfollow.model.urdf_inertials.urdf_with_inertials`), as bytes."""
    # deferred, start-up: numpy, pinocchio only when used
    from ..model.urdf_inertials import urdf_with_inertials

    if report.consistent is None:
        raise InvalidParameter("the URDF is written from a consistent estimate", name="consistent")
    return urdf_with_inertials(report.model, report.consistent.standard)
