"""``pfollow export-c``: the controller as C99 for a robot (:mod:`pfollow.export`). Its
parser beside its handler."""

from __future__ import annotations

import math

from .common import config_options

EXIT_DISAGREES = 1
CHECK_TOLERANCE = 1e-9
"""Largest difference in torque [N m, N] and estimate that ``--check`` accepts."""


def add_export_c(sub) -> None:
    export = sub.add_parser(
        "export-c",
        help="write the configured controller as a C99 library for a robot's control loop",
        description="Write the controller of CONFIG (kinematic stage, path, timing law, "
        "dynamic law, estimator; not the plant) as DIR/NAME.h and DIR/NAME.c, C99 with no "
        "dependency beyond libm, with a Makefile, a CMakeLists.txt, a benchmark (make bench) "
        "and a README.md of its inputs and outputs. Writing needs no compiler; --check builds "
        "the export with the system compiler and replays a recording through it.",
        epilog="example: pfollow export-c configs/paper/linear_one_param.yaml -o export/rtr",
    )
    config_options(export)
    export.add_argument("-o", "--output", required=True, help="folder to write the export to")
    export.add_argument(
        "--prefix", default="pfollow", help="the files' name and every symbol's prefix "
        "(default pfollow: pfollow.h, pfollow_step, ...)",
    )  # fmt: skip
    export.add_argument(
        "--with-plant", action="store_true",
        help="also write NAME_plant.[ch], the simulated arm, for closed-loop tests on a PC "
        "(with plant.physics: mujoco, MuJoCo's C library on NAME_plant.mjb)",
    )  # fmt: skip
    export.add_argument(
        "--unhealthy-torque", default="auto", choices=["auto", "clip", "zero", "raw"],
        help="u under status bits 1 and 2 (no trustworthy reference): clip (to "
        "plant.torque_limits), zero, raw (the law's torque); auto (default): clip where limits "
        "are configured, else zero",
    )  # fmt: skip
    export.add_argument(
        "--check", metavar="REC", help="build the export and drive it over the recording REC "
        f"(of the same CONFIG): torques and estimates must agree to {CHECK_TOLERANCE:g}",
    )  # fmt: skip
    export.set_defaults(func=cmd_export_c)


def cmd_export_c(args) -> int:
    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..export.check import check_recording_matches, replay

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..export.writer import check_prefix, write_export

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..io.experiment import build_configured

    # deferred, start-up: casadi, h5py, numpy ... only when used
    from ..io.recording import check_output_folder, load_recording

    check_prefix(args.prefix)
    check_output_folder(args.output)
    recording = load_recording(args.check) if args.check else None
    experiment = build_configured(args.config, args.set)
    if recording is not None:
        check_recording_matches(recording, experiment, args.check)
    export = write_export(experiment, args.output, args.prefix, args.config, args.with_plant,
                          args.unhealthy_torque)  # fmt: skip
    ctl = export.controller
    names = ", ".join(p.name for p in export.files)
    print(
        f"pfollow: wrote {export.folder}/: {names} ({len(ctl.constants)} constants, "
        f"{len(ctl.initial_state) - ctl.internal_states} estimates"
        + (f" and {ctl.internal_states} internal states" if ctl.internal_states else "")
        + f", control period {ctl.period:g} s)"
    )
    if recording is None:
        print(f"  build: make -C {export.folder}   (cost per call: make -C {export.folder} bench)")
        return 0
    check = replay(export, recording)
    how = "state carried from the first sample" if check.carried else "sample by sample"
    agrees = check.agrees(CHECK_TOLERANCE)
    estimates = (
        "the estimates not compared (sample by sample)"
        if math.isnan(check.max_estimate_error)
        else f"max |d a_hat| = {check.max_estimate_error:.3g}"
    )
    print(
        f"check against {args.check}: {check.samples} samples ({how}), max |du| = "
        f"{check.max_torque_error:.3g}, {estimates}: "
        + (
            f"agree to {CHECK_TOLERANCE:g}"
            if agrees
            else f"DISAGREE (tolerance {CHECK_TOLERANCE:g})"
        )
    )
    return 0 if agrees else EXIT_DISAGREES
