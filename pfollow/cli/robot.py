"""``pfollow inspect``: a robot's joints, limits, frames and inertias, checked. Its parser
beside its handler."""

from __future__ import annotations

__all__ = ["add_inspect"]


def add_inspect(sub) -> None:
    inspect = sub.add_parser(
        "inspect",
        help="show a robot's joints, limits, frames and inertias, and check it",
        description="Show ROBOT's joints (kinds, limits), bodies (masses, inertias) and frames, "
        "and check that its meshes resolve, its inertias are physically valid and its joints "
        "have effort limits. Exit status 1 if a check fails.",
        epilog="example: pfollow inspect ur5   |   pfollow inspect urdf/rtr.urdf",
    )
    inspect.add_argument("robot", help="a URDF file or an example-robot-data name")
    inspect.add_argument(
        "--package-dir",
        action="append",
        default=[],
        help="where package:// mesh URIs resolve (repeatable)",
    )
    inspect.add_argument(
        "--identifiable",
        action="store_true",
        help="also print the base parameters: the combinations of the standard parameters "
        "that a motion can identify",
    )
    inspect.set_defaults(func=cmd_inspect)


def cmd_inspect(args) -> int:
    from ..io.inspection import inspect_robot  # deferred, start-up: a command loads its own modules

    report = inspect_robot(args.robot, args.package_dir)
    print(report.format())
    if args.identifiable:
        # deferred, start-up: a command loads its own modules
        from ..io.inspection import identifiability_report

        print(identifiability_report(args.robot, args.package_dir))
    return 1 if report.problems else 0
