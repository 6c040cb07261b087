"""``pfollow excitation``, ``identify`` and ``excite``: how well a run excites its unknowns,
the base parameters from recordings, and an exciting trajectory designed as a run. Each
command's parser beside its handler; the work is the library's
(:mod:`pfollow.io.identify`, :mod:`pfollow.io.excite`, :mod:`pfollow.simulation.excitation`)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import IO

from ..extras import require_extra
from ..interrupts import interrupts_now
from ..io.excite import CONFIG_SUFFIXES, ExciteError, excitation_config, excitation_text
from ..io.identify import (
    ACCELERATIONS,
    DEFAULT_CUTOFF,
    identify_recordings,
    write_identified_urdf,
)

__all__ = ["add_excitation", "add_excite", "add_identify"]


def add_excitation(sub) -> None:
    excitation = sub.add_parser(
        "excitation",
        help="how well a run excites its unknown parameters (persistent excitation)",
        description="Along the recording REC, evaluate the adaptive law's regressor Y1 and the "
        "information matrix W = integral of Y1^T Y1 over a sliding window and over the run; "
        "print whether the run is persistently exciting and its least excited directions, and "
        "write excitation.png and direction.png.",
        epilog="example: pfollow excitation runs/linear_two_params.h5 --window 30",
    )
    excitation.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    excitation.add_argument("-o", "--output", help="folder for the figures (default: "
                        "next to the recording, <name>_excitation)")  # fmt: skip
    excitation.add_argument("--window", type=float, help="the window T [s] (default: three "
                        "time constants 1/lambda_min(Kp) of the kinematic loop)")  # fmt: skip
    excitation.set_defaults(func=cmd_excitation)


def cmd_excitation(args) -> int:
    from ..io.experiment import excitation  # deferred, start-up: a command loads its own modules
    from ..io.plotting import plot_excitation  # deferred, start-up: a command loads its own modules

    # deferred, start-up: a command loads its own modules
    from ..io.recording import check_output_folder, load_recording

    rec = load_recording(args.recording)
    out = Path(args.output) if args.output else Path(args.recording).with_suffix("")
    out = check_output_folder(out if args.output else out.parent / f"{out.name}_excitation")
    ex = excitation(rec, args.window)
    print(ex.summary())
    for path in plot_excitation(ex, out, f"{rec.name}: excitation"):
        print(f"  figure: {path}")
    return 0


def add_identify(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="identify a robot's base parameters from recordings (least squares)",
        description="Least-squares identification of the base parameters from recordings of "
        "q, v and u (the regressor where each torque acted, then its columns and u through "
        "the same zero-phase low-pass): each estimate with its standard deviation against "
        "the URDF's value, the condition number, the torque prediction error on a validation "
        "recording.",
        epilog="example: pfollow identify runs/a.h5 runs/b.h5 --validate runs/c.h5 -o ident",
    )
    p.add_argument("recording", nargs="+", help="HDF5 recordings written by 'pfollow run'")
    p.add_argument("--validate", help="a recording not used, to check the prediction")
    p.add_argument(
        "--friction",
        nargs="+",
        choices=("viscous", "coulomb"),
        default=[],
        help="also identify each joint's viscous and/or Coulomb friction",
    )
    p.add_argument(
        "--smoothing",
        type=float,
        default=None,
        help="Coulomb friction as tanh(v / EPS) [rad/s, m/s] (default: the "
        "recorded plant's smoothing, else sign(v))",
    )
    p.add_argument(
        "--consistent",
        action="store_true",
        help="also every body's standard parameters, physically consistent (a conic "
        "problem; needs the 'identify' extra)",
    )
    p.add_argument(
        "--urdf-out",
        metavar="FILE",
        help="write the robot's URDF with the consistent estimate's inertias (implies "
        "--consistent)",
    )
    p.add_argument("--cutoff", type=float, default=DEFAULT_CUTOFF,
                   help=f"the low-pass's cutoff [Hz] (default {DEFAULT_CUTOFF:g})")  # fmt: skip
    p.add_argument(
        "--acceleration", choices=ACCELERATIONS,
        help="where the regressor is evaluated: forward (the Euler step), midpoint (a torque "
        "held over each sample), central (a continuous torque); default: from each "
        "recording's simulation section (a log without one: midpoint)",
    )  # fmt: skip
    p.add_argument("-o", "--output", required=True, help="folder for identification.json")
    p.set_defaults(func=cmd_identify)


def cmd_identify(args) -> int:
    # deferred, start-up: casadi, h5py, numpy ... only when used
    from ..io.recording import check_output_folder, check_output_path, write_output

    consistent = args.consistent or args.urdf_out is not None
    if consistent:  # before any work
        require_extra("consistent identification (--consistent, --urdf-out)", "identify")
    out = check_output_folder(Path(args.output))
    urdf_out = None if args.urdf_out is None else check_output_path(args.urdf_out)

    interrupts_now()  # Ctrl-C from here ends the identification at once, nothing written
    report = identify_recordings(
        args.recording, args.validate, args.cutoff, friction=args.friction,
        smoothing=args.smoothing, consistent=consistent, acceleration=args.acceleration,
    )  # fmt: skip
    if urdf_out is not None:
        written = write_identified_urdf(report)
        write_output(urdf_out, lambda f: f.write(written), "the URDF")
    reports = {"identification.json": json.dumps(report.to_dict(), indent=2),
               "identification.md": report.table() + "\n"}  # fmt: skip
    for name, text in reports.items():
        write_output(out / name, _writer(text.encode()), "the identification")
    r = report.result
    print(f"{len(r.names)} base parameters from {r.rows} samples of {len(report.sources)} "
          f"recording(s); condition number {r.condition_number:.4g}")  # fmt: skip
    print(report.table())
    if report.validation is not None:
        shown = ", ".join(
            f"{n} {x:.3g}" for n, x in zip(report.joint_names, report.validation, strict=True)
        )
        print(f"validation: relative RMS torque error per joint: {shown}")
    if report.consistent is not None:
        c = report.consistent
        print(f"consistent: every body physical (lambda_min(J) >= {c.margins.min():.3g}), "
              f"residual {c.fit_ratio:.6g} x the least squares'")  # fmt: skip
    extra = "" if urdf_out is None else f", {urdf_out}"
    print(f"written: {out / 'identification.json'}, {out / 'identification.md'}{extra}")
    return 0


def _writer(data: bytes) -> Callable[[IO[bytes]], object]:
    return lambda f: f.write(data)


def add_excite(sub) -> None:
    p = sub.add_parser(
        "excite",
        help="design an exciting joint trajectory for identification, as a run's config",
        description="Design a periodic joint trajectory (a finite Fourier series) that "
        "minimises the condition number of SOURCE's base regressor within its URDF position, "
        "velocity and effort limits, and write it as a configuration that 'pfollow run' "
        "executes (the dynamic law tracking the trajectory) and whose recording 'pfollow "
        "identify' reads. SOURCE is an experiment configuration (its robot and plant are "
        "kept), a URDF file or an example-robot-data name (with --frame).",
        epilog="example: pfollow excite configs/examples/ur5_payload.yaml -o excite.yaml",
    )
    p.add_argument("source", help="an experiment config, a URDF file or an example robot")
    p.add_argument("-o", "--output", required=True, help="the configuration to write (.yaml)")
    p.add_argument("--frame", help="the tool frame (for a robot SOURCE)")
    p.add_argument(
        "--lock",
        action="append",
        default=[],
        metavar="JOINT=VALUE",
        help="lock a joint at a value [rad, m] (for a robot SOURCE; repeatable)",
    )
    p.add_argument("--package-dir", action="append", default=[],
                   help="where package:// mesh URIs resolve (repeatable)")  # fmt: skip
    p.add_argument("--period", type=float, default=10.0, help="the period [s] (default 10)")
    p.add_argument("--harmonics", type=int, default=5, help="harmonics (default 5)")
    p.add_argument("--periods", type=int, default=3, help="periods run (default 3)")
    p.add_argument("--margin", type=float, default=0.9,
                   help="fraction of each limit used at most (default 0.9)")  # fmt: skip
    p.add_argument("--starts", type=int, default=3, help="random starts (default 3)")
    p.add_argument("--seed", type=int, default=0, help="the starts' seed (default 0)")
    p.add_argument("--dt", type=float, default=1e-3, help="control period [s] (default 1e-3)")
    p.add_argument("--kp", type=float, default=10.0,
                   help="joint-space gain Kp of theta_dot_ref [1/s] (default 10)")  # fmt: skip
    p.add_argument("--kd", type=float, default=None,
                   help="the law's damping Kd (default: the source's, else the law's own, "
                   "in proportion to the arm's mass matrix)")  # fmt: skip
    p.add_argument("--compare", action="store_true",
                   help="also the condition number of the source's own path run")  # fmt: skip
    p.set_defaults(func=cmd_excite)


def _locks(items: list[str]) -> dict[str, float]:
    locked = {}
    for item in items:
        joint, sep, value = item.partition("=")
        try:
            if not sep or not joint:
                raise ValueError
            locked[joint] = float(value)
        except ValueError:
            raise ExciteError(f"--lock {item!r}: expected JOINT=VALUE, VALUE a number") from None
    return locked


def cmd_excite(args) -> int:
    # deferred, start-up: casadi, h5py, numpy ... only when used
    from ..io.recording import check_output_path, write_output

    out = check_output_path(args.output)
    if out.suffix not in CONFIG_SUFFIXES:
        raise ExciteError(f"-o {args.output}: the configuration is written as .yaml or .yml")

    interrupts_now()  # Ctrl-C from here ends the design at once, nothing written
    made = excitation_config(
        args.source, out.stem, args.frame, _locks(args.lock), args.package_dir, args.period,
        args.harmonics, args.periods, args.margin, args.starts, args.seed, args.dt, args.kp,
        args.kd, args.compare,
    )  # fmt: skip
    text = excitation_text(made, args.source)
    write_output(out, lambda f: f.write(text.encode()), "the configuration")
    d = made.design
    print(f"condition number {d.condition_number:.4g} (best start {d.start_condition_number:.4g}); "
          f"peaks: position {d.peaks['position']:.0%}, velocity {d.peaks['velocity']:.0%}, "
          f"torque {d.peaks['torque']:.0%}")  # fmt: skip
    if made.helix_condition_number is not None:
        print(f"the source's own run of the same duration: {made.helix_condition_number:.4g}")
    print(f"written: {out} (run it: pfollow run {out})")
    return 0
