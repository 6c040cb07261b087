"""Writing an export: the C library of a configured controller, with its build files.

``DIR/NAME.h`` and ``DIR/NAME.c`` (CasADi's generated code for one control sample and the
wrapper of :mod:`pfollow.export.templates`), ``Makefile``, ``CMakeLists.txt``, ``bench.c``
and ``README.md``. Every exported symbol starts with ``NAME_``; the generated code's own
helpers with ``NAME_casadi_``. Writing needs no compiler.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

import casadi as ca
import numpy as np

from .. import __version__
from ..engines.arm import CheckedArms
from ..exceptions import InvalidParameter
from ..model.mujoco_model import load_mujoco, mujoco_library
from .function import HOLDING, STATUS_BITS, ControllerExport, controller_export

IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
RESERVED = ("casadi", "str", "mem", "is", "to", "wcs")
"""Name starts that the C standard reserves for the library (``str``, ``mem``, ``is``,
``to``, ``wcs``) or that CasADi's own code uses, refused as a prefix. Every exported symbol
is ``NAME_something``, so no bare name (glibc's ``step``, ../shared/FACTS.md) can occur."""


@dataclass(frozen=True)
class Export:
    """What :func:`write_export` wrote."""

    folder: Path
    name: str
    """The prefix without its underscore: the files' name."""
    files: tuple[Path, ...]
    controller: ControllerExport
    plant: bool
    """Whether ``NAME_plant.[ch]`` (the simulated arm, for closed-loop tests) were written."""
    plant_flags: tuple[str, ...] = ()
    """What a build of ``NAME_plant.c`` adds to the compiler's command: for a MuJoCo plant,
    the wheel's header folder, its shared library and the run-time path to it."""

    @property
    def prefix(self) -> str:
        return self.name + "_"


MAX_PREFIX = 64
"""The longest export name: file names stay far below 255 bytes and symbols readable."""


def check_prefix(prefix: str) -> str:
    """The export's name from ``--prefix`` (``pfollow`` or ``pfollow_``)."""
    name = prefix[:-1] if prefix.endswith("_") else prefix
    if len(name) > MAX_PREFIX:
        raise InvalidParameter(
            f"--prefix: {len(name)} characters; at most {MAX_PREFIX} (it begins every symbol "
            "and file name of the export)"
        )
    if not IDENTIFIER.fullmatch(name) or any(name.lower().startswith(r) for r in RESERVED):
        raise InvalidParameter(
            f"--prefix: {prefix!r} must be a C identifier (a letter, then letters, digits or _) "
            f"that does not start with any of {list(RESERVED)}"
        )
    return name


def write_export(
    experiment, folder: str | Path, prefix: str = "pfollow_", config: str = "",
    with_plant: bool = False, unhealthy_torque: str = "auto",
) -> Export:  # fmt: skip
    """Write the C library of ``experiment``'s controller into ``folder`` (created), its
    symbols prefixed ``prefix``; ``config`` names the source in the files' comments.
    ``with_plant`` also writes the simulated arm as ``NAME_plant.[ch]``;
    ``unhealthy_torque`` is u under bits 1 and 2
    (:data:`~pfollow.export.function.UNHEALTHY_TORQUES`)."""
    name = check_prefix(prefix)
    P = name + "_"
    ctl = controller_export(experiment, f"{P}eval", unhealthy_torque)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fields = _fields(ctl, name, config)
    fields.update(_work(ctl.function))
    files = {
        f"{name}.h": _template("controller.h", fields),
        f"{name}.c": _source(ctl.function, name, f'#include "{name}.h"\n')
        + _template("wrapper.c", fields),
        "bench.c": _template("bench.c", fields),
        "Makefile": _template("Makefile", fields),
        "CMakeLists.txt": _template("CMakeLists.txt", fields),
        "README.md": _readme(ctl, name, config),
    }
    plant_flags: tuple[str, ...] = ()
    if with_plant:
        physics = experiment.simulator.plant.physics
        if physics is None:
            plant = plant_function(experiment, f"{P}plant_eval")
            template, extra = "plant.c", dict[str, str]()
        else:
            plant = applied_torque_function(experiment, f"{P}plant_eval")
            mjb = folder.absolute() / f"{name}_plant.mjb"
            extra, plant_flags = _mujoco_plant(experiment, mjb)
            template = "mujoco_plant.c"
        plant_fields = {**fields, **_work(plant), "FUNCTION": f"{P}plant_eval", **extra}
        files[f"{name}_plant.h"] = _template("plant.h", plant_fields)
        files[f"{name}_plant.c"] = _source(plant, f"{name}_plant", f'#include "{name}_plant.h"\n')
        files[f"{name}_plant.c"] += _template(template, plant_fields)
    written = []
    for filename, text in files.items():
        path = folder / filename
        path.write_text(text)
        written.append(path)
    if plant_flags:
        written.append(folder / f"{name}_plant.mjb")
    return Export(folder, name, tuple(written), ctl, with_plant, plant_flags)


def applied_torque_function(experiment, name: str) -> ca.Function:
    """The plant's applied torque (t, q, v, u) -> tau: the command after the torque limits,
    minus the disturbance (:meth:`~pfollow.model.plant.Plant.symbolic_applied_torque`), which
    a MuJoCo plant holds over the period."""
    plant = experiment.simulator.plant
    robot = plant.robot
    t, u = ca.SX.sym("t"), ca.SX.sym("u", robot.nv)
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    tau = plant.symbolic_applied_torque(t, q, v, u)
    return ca.Function(name, [t, q, v, u], [tau], ["t", "q", "v", "u"], ["tau"], {"cse": True})


def _mujoco_plant(experiment, mjb: Path) -> tuple[dict, tuple[str, ...]]:
    """Write the MuJoCo model of the plant (integrator and timestep as configured) to
    ``mjb``; the template's fields (the steps per period, the configuration's maps between
    Pinocchio's q and MuJoCo's qpos) and the compiler's flags for MuJoCo's C library."""
    sim = experiment.simulator
    plant = sim.plant
    stepper = plant.physics.stepper(plant.robot, sim.dt)
    mjb.parent.mkdir(parents=True, exist_ok=True)
    load_mujoco().mj_saveModel(stepper.model, str(mjb), None)
    model = plant.robot.model
    to_qpos, from_qpos = [], []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        a, b = joint.idx_q, joint.idx_v
        if joint.nq == 2:  # a continuous joint: (cos, sin) in q, the angle in qpos
            to_qpos.append(f"    d->qpos[{b}] = atan2(q[{a + 1}], q[{a}]);")
            from_qpos.append(f"    q[{a}] = cos(d->qpos[{b}]);")
            from_qpos.append(f"    q[{a + 1}] = sin(d->qpos[{b}]);")
        else:
            to_qpos.append(f"    d->qpos[{b}] = q[{a}];")
            from_qpos.append(f"    q[{a}] = d->qpos[{b}];")
    include, library = mujoco_library()
    fields = {
        "MJB": str(mjb),
        "SUBSTEPS": str(stepper.substeps),
        "TO_QPOS": "\n".join(to_qpos),
        "FROM_QPOS": "\n".join(from_qpos),
    }
    return fields, (f"-isystem{include}", str(library), f"-Wl,-rpath,{library.parent}")


def plant_function(experiment, name: str) -> ca.Function:
    """The simulated arm as (t, q, v, u) -> (q, v) one control period later (semi-implicit
    Euler, as the engines integrate), on the compiled engine's symbolic model."""
    sim = experiment.simulator
    robot = sim.plant.robot
    arm = CheckedArms((robot,))(robot)
    t, u = ca.SX.sym("t"), ca.SX.sym("u", robot.nv)
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    acc = sim.plant.symbolic(arm, t, q, v, u)
    v_next = v + sim.dt * acc
    q_next = arm.integrate(q, sim.dt * v_next)
    return ca.Function(name, [t, q, v, u], [q_next, v_next], ["t", "q", "v", "u"],
                       ["q_next", "v_next"], {"cse": True})  # fmt: skip


def _source(function: ca.Function, name: str, include: str) -> str:
    """CasADi's C for ``function``, its helpers prefixed ``name_casadi_``, between pragmas
    that silence the unused-parameter warnings of generated signatures."""
    gen = ca.CodeGenerator(
        f"{name}.c",
        {"prefix": f"{name}_casadi", "with_header": False, "with_export": False,
         "casadi_int": "long long int"},
    )  # fmt: skip
    gen.add(function)
    return (
        f"/* {name}.c: generated by pfollow from CasADi's code generator, then a wrapper. */\n"
        f"{include}\n"
        "#if defined(__GNUC__)\n#pragma GCC diagnostic push\n"
        '#pragma GCC diagnostic ignored "-Wunused-parameter"\n'
        '#pragma GCC diagnostic ignored "-Wunused-function"\n#endif\n'
        f"{_internal(gen.dump())}\n"
        "#if defined(__GNUC__)\n#pragma GCC diagnostic pop\n#endif\n"
    )


_DEFINITION = re.compile(
    r"^(?!static\b)((?:const )?(?:casadi_real|casadi_int|int|void|char)\s*\**\s*)(\w+)\(", re.M
)


def _internal(code: str) -> str:
    """The generated functions made ``static``: the export's API is the wrapper's functions
    alone (NAME_init, NAME_step, NAME_status_text), not CasADi's entry points and helpers."""
    return _DEFINITION.sub(r"static \1\2(", code)


def _template(filename: str, fields: dict) -> str:
    text = resources.files(__package__).joinpath("templates", filename).read_text()
    return Template(text).substitute(fields)


def _numbers(values) -> str:
    values = np.asarray(values, float).ravel()
    return ", ".join(format(float(x), ".17g") for x in values) if values.size else "0.0"


def _strings(names) -> str:
    quoted = ['"' + n.replace("\\", "\\\\").replace('"', '\\"') + '"' for n in names]
    return ", ".join(quoted) if quoted else '""'


def _work(function: ca.Function) -> dict:
    return {
        "SZ_ARG": max(1, function.sz_arg()),
        "SZ_RES": max(1, function.sz_res()),
        "SZ_IW": max(1, function.sz_iw()),
        "SZ_W": max(1, function.sz_w()),
    }


def _fields(ctl: ControllerExport, name: str, config: str) -> dict:
    P = name + "_"
    na, nc = len(ctl.initial_state), len(ctl.constants)
    defines = "\n".join(
        f"#define {P}{label} {bit}u /* {text} */" for bit, (label, text) in STATUS_BITS.items()
    )
    cases = "\n".join(
        f'    case {bit}u: return "{text}";' for bit, (_, text) in STATUS_BITS.items()
    )
    return {
        "P": P, "NAME": name, "GUARD": name.upper() + "_H", "VERSION": __version__,
        "CONFIG": config or "a configuration", "DESCRIPTION": ctl.description.replace("*/", ""),
        "NQ": ctl.nq, "NV": ctl.nv, "NX": na, "NC": nc, "NT": ctl.task_dimension,
        "NX_ALLOC": max(1, na), "NC_ALLOC": max(1, nc),
        "STATUS_DEFINES": defines, "STATUS_CASES": cases, "HOLDING": HOLDING,
        "CONSTANTS": _numbers(ctl.constants), "STATE": _numbers(ctl.initial_state),
        "Q0": _numbers(ctl.q0), "CONSTANT_NAMES": _strings(ctl.constant_names),
        "STATE_NAMES": _strings(ctl.state_names),
        "S_HINT": format(ctl.s_hint, ".17g"), "PERIOD": format(ctl.period, ".17g"),
        "FUNCTION": f"{P}eval",
        "NAME_SIZE": 1 + max(map(len, (*ctl.constant_names, *ctl.state_names, ""))),
    }  # fmt: skip


def _internal_note(ctl: ControllerExport) -> str:
    if not ctl.internal_states:
        return ""
    k = len(ctl.initial_state) - ctl.internal_states
    return (
        f"\n`c.x` holds the {k} estimates, then the controller's {ctl.internal_states} "
        "internal states (a law's filters, a governed timing law's s_d and s_d'; names in the "
        "table below), integrated with them."
    )


def _readme(ctl: ControllerExport, name: str, config: str) -> str:
    P = name + "_"
    rows = "\n".join(
        f"| {i} | `{n}` | {format(float(x), '.6g')} |"
        for i, (n, x) in enumerate(zip(ctl.constant_names, ctl.constants, strict=True))
    )
    estimates = "\n".join(
        f"| {i} | `{n}` | {format(float(x), '.6g')} |"
        for i, (n, x) in enumerate(zip(ctl.state_names, ctl.initial_state, strict=True))
    )
    bits = "\n".join(
        f"| {bit} | `{P}{label}` | {text} |" for bit, (label, text) in STATUS_BITS.items()
    )
    return f"""# {name}: the pfollow controller of {config or "a configuration"}

{ctl.description}

Exported by `pfollow export-c`: the kinematic stage (path, timing law, eq. 27), the dynamic
law and its estimator, as C99 with no dependency beyond libm. Build with `make` (a static
library `lib{name}.a`) or add this folder to a CMake project (`add_subdirectory`, target
`{name}`); `make bench` prints the cost of one call on this machine.

## API ({name}.h)

```c
{P}controller c;            /* the caller owns the state: no allocation, no globals */
{P}output out;
{P}init(&c);                /* the configuration's values, change any of them after */
/* every control period, with the measured joint positions q and velocities v: */
unsigned status = {P}step(&c, t, q, v, &out);   /* out.u: the torques to apply */
```

- inputs: `t` [s] the timing law's clock (0 when following starts), `q[{ctl.nq}]` joint
  positions [rad, m], `v[{ctl.nv}]` joint velocities [rad/s, m/s];
- outputs: `out.u[{ctl.nv}]` the torques [N m, N] (0 where not finite), `out.x_rate`
  the state's rate (the estimates', eq. 37, then the internal states'), `out.s` and
  `out.s_dot` the foot point's arc length [m] and rate [m/s], `out.xi` the path coordinates
  (s, q2, q3) [m], `out.xi_d` their desired values, `out.task_error` xi - xi_d [m] (then
  the orientation error [rad] for a pose task), `out.status` the status word;
- state: `c.x` the controller's state (the estimates, then its internal states), advanced
  every call by `c.period` = {ctl.period:g} s
  (explicit Euler of the rate, as the simulation integrates them); `c.s_hint` the next foot
  point's guess (s + s_dot period), first {ctl.s_hint:.6g} m (the projection of the
  configuration's initial tool position; set it when the arm starts elsewhere);
  `c.constants` the numbers below.

A sample with status bit 1, 2, 4 or 16 leaves `c.x` as it was. `c.s_hint` becomes
s + s_dot period after a healthy sample, the last Newton iterate s after one whose projection
did not converge (the next sample goes on from there), and stays after a non-finite
input.{_internal_note(ctl)}

| bit | name | meaning |
|---|---|---|
{bits}

## Constants (`c.constants`, names in `{P}constant_names`)

| index | name | value |
|---|---|---|
{rows or "| | (none) | |"}

## State (`c.x`: the estimates, then the internal states; names in `{P}state_names`)

| index | name | initial value |
|---|---|---|
{estimates or "| | (none) | |"}
"""
