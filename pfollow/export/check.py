"""Checking an export: building it with the system compiler and driving it from C.

:func:`replay` runs the exported step over the samples of a recording (the C harness
``templates/replay.c``) and compares its torques and estimates with the recorded ones;
:func:`closed_loop` runs it against the simulated arm (``NAME_plant.c``, the harness
``templates/closed_loop.c``). Both compile with ``-std=c99 -Wall -Wextra -Werror``.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

import numpy as np

from ..engines.codegen import find_compiler
from ..exceptions import EngineError, InvalidParameter
from .writer import Export

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")
"""How the checks compile an export (the engines issue's ``-Werror`` build)."""
SANITIZE_FLAGS = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g")


@dataclass(frozen=True)
class ReplayCheck:
    """The export's step over a recording's samples against what the recording holds."""

    samples: int
    carried: bool
    """True: the export carried its estimates and foot-point guess from the first sample
    (a sampled, semi-implicit Euler recording of every step); False: every sample set them
    from the recording, so only the torque and the next estimate of each sample compare."""
    max_torque_error: float
    """max |u_C - u_recorded| over every sample and joint [N m, N]."""
    max_estimate_error: float
    """max |a_hat_C - a_hat_recorded| (carried: over the whole run; else NaN)."""
    statuses: np.ndarray
    """The status word of every sample."""

    def agrees(self, tolerance: float = 1e-9) -> bool:
        worst = max(self.max_torque_error, np.nan_to_num(self.max_estimate_error))
        return bool(worst <= tolerance)


def compile_harness(
    export: Export, harness: str, out: Path, flags=STRICT_FLAGS, sources: tuple[str, ...] = (),
    cc: str | None = None, link: tuple[str, ...] = (),
) -> Path:  # fmt: skip
    """Compile the harness ``harness`` (a template of ``templates/``) with the export's
    sources into ``out`` (with ``cc``, default the system's compiler; ``link``: more
    arguments, a library's); raises
    :class:`EngineError` without a C compiler or when the build fails (its first error
    line)."""
    cc = cc or find_compiler()
    if cc is None:
        raise EngineError("no C compiler found (cc, gcc or clang; or set $CC) for the check")
    text = resources.files(__package__).joinpath("templates", harness).read_text()
    fields = {"P": export.prefix, "NAME": export.name}
    source = out.parent / f"{out.name}.c"
    source.write_text(Template(text).safe_substitute(fields))
    files = [str(export.folder / f"{export.name}.c"), *sources, str(source)]
    cmd = [cc, *flags, f"-I{export.folder}", *files, *link, "-lm", "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stderr or proc.stdout).splitlines() if "error" in ln]
        raise EngineError(f"building the export with {cc} failed: {(lines or [''])[0]}")
    return out


def run_replay(
    export: Export, rows: np.ndarray, carried: bool, flags=STRICT_FLAGS, cc: str | None = None
) -> np.ndarray:
    """The exported step over ``rows`` of (t, q, v, x, s_hint): rows of (u, x
    after the sample, s, status), built with ``cc`` (default the system's compiler)."""
    ctl = export.controller
    nq, nv, na = ctl.nq, ctl.nv, len(ctl.initial_state)
    if rows.shape[1] != 1 + nq + nv + na + 1:
        raise EngineError(f"replay: rows of {rows.shape[1]} values, expected {2 + nq + nv + na}")
    with tempfile.TemporaryDirectory(prefix="pfollow-check-") as tmp:
        exe = compile_harness(export, "replay.c", Path(tmp) / "replay", flags, cc=cc)
        inp, out = Path(tmp) / "in.bin", Path(tmp) / "out.bin"
        head = np.array([len(rows), 1.0 if carried else 0.0])
        np.concatenate([head, rows.ravel()]).astype("<f8").tofile(inp)
        proc = subprocess.run([str(exe), str(inp), str(out)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise EngineError(
                f"the replay harness failed (exit {proc.returncode}): "
                f"{(proc.stderr.strip().splitlines() or [''])[0]}"
            )
        return np.fromfile(out, "<f8").reshape(len(rows), nv + na + 2)


def check_recording_matches(recording, experiment, source: str = "--check") -> None:
    """Raise :class:`~pfollow.exceptions.InvalidParameter` naming ``source`` when
    ``recording`` is not a run of ``experiment``'s configuration: another robot, estimates,
    path, timing law, controller or control period (the first that differs is named)."""
    mine = experiment.config.model_dump(mode="json")
    theirs = recording.config or {}
    if tuple(recording.estimate_names) != tuple(experiment.estimate_names):
        raise InvalidParameter(
            f"the recording's estimates {list(recording.estimate_names)} are not the "
            f"configuration's {list(experiment.estimate_names)}: it is a run of another "
            "configuration",
            name=source,
        )
    keys = [("robot", "frame"), ("robot", "example"), ("robot", "locked_joints"), ("path",),
            ("timing",), ("controller",), ("simulation", "dt")]  # fmt: skip
    for key in keys:
        a, b = mine, theirs
        for part in key:
            a = a.get(part) if isinstance(a, dict) else None
            b = b.get(part) if isinstance(b, dict) else None
        if a != b:
            raise InvalidParameter(
                f"the recording's {'.'.join(key)} differs from the configuration's "
                "(it is a run of another configuration); replay a recording of this one",
                name=source,
            )


def replay(export: Export, recording, flags=STRICT_FLAGS) -> ReplayCheck:
    """Drive the export over ``recording`` (a :class:`~pfollow.io.recording.Recording`) and
    compare. A recording of every step of a sampled run with semi-implicit Euler is replayed
    with the state carried; any other one sample by sample."""
    ctl = export.controller
    config = recording.config or {}
    sim = config.get("simulation", {})
    every = int(config.get("output", {}).get("record_every", 1))
    carried = (
        sim.get("control") == "sampled" and sim.get("integrator") == "euler" and every == 1
        and abs(float(sim.get("dt", 0.0)) - ctl.period) < 1e-15
    )  # fmt: skip
    n = len(recording.t)
    a_hat = recording.a_hat.reshape(n, -1)
    if a_hat.shape[1] != len(ctl.initial_state):
        raise EngineError(
            "--check: the law keeps internal states (its filters) that a recording does not "
            "hold; check it in closed loop with the simulated arm (--with-plant)"
        )
    hint = recording.s
    rows = np.column_stack([recording.t, recording.q, recording.v, a_hat, hint])
    out = run_replay(export, rows, carried, flags)
    nv = ctl.nv
    u = out[:, :nv]
    du = float(np.max(np.abs(u - recording.u), initial=0.0))
    da = float("nan")
    if carried and a_hat.shape[1]:
        da = float(np.max(np.abs(out[:-1, nv : nv + a_hat.shape[1]] - a_hat[1:]), initial=0.0))
    elif carried:
        da = 0.0
    return ReplayCheck(n, carried, du, da, out[:, -1].astype(int))


def closed_loop(export: Export, steps: int, flags=STRICT_FLAGS) -> dict[str, np.ndarray]:
    """Run the export against its simulated arm (written with ``with_plant``) for ``steps``
    periods from the configuration's q0 at rest: t, q, v, x (the controller's state), u and
    status per step."""
    if not export.plant:
        raise EngineError("closed_loop: the export has no plant (write it with with_plant=True)")
    ctl = export.controller
    nq, nv, na = ctl.nq, ctl.nv, len(ctl.initial_state)
    plant = str(export.folder / f"{export.name}_plant.c")
    with tempfile.TemporaryDirectory(prefix="pfollow-loop-") as tmp:
        exe = compile_harness(
            export, "closed_loop.c", Path(tmp) / "loop", flags, (plant,), link=export.plant_flags
        )
        out = Path(tmp) / "out.bin"
        proc = subprocess.run([str(exe), str(steps), str(out)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise EngineError(f"the closed-loop harness failed (exit {proc.returncode})")
        table = np.fromfile(out, "<f8").reshape(steps, 1 + nq + 2 * nv + na + 1)
    cuts = np.cumsum([1, nq, nv, na, nv])
    t, q, v, a, u, status = np.split(table, cuts, axis=1)
    return {"t": t[:, 0], "q": q, "v": v, "x": a, "u": u, "status": status[:, 0]}
