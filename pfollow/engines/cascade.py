"""The cascade as expressions on an arm: what both engines evaluate.

Each engine builds its functions from these pieces with its own arm: the compiled engine with
:class:`~pfollow.engines.arm.SymbolicArm` (everything a function of q), the pinocchio engine
with :class:`~pfollow.engines.measured.MeasuredArm` (the arm's quantities filled in by
Pinocchio). The stages' mathematics is written once, in their ``symbolic`` methods.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from ..exceptions import InvalidParameter
from ..interface import KINEMATIC_OUTPUTS, ReferenceExpressions, output_shape
from .signals import Sig

OUTPUT_NAMES = (*(o.name for o in KINEMATIC_OUTPUTS), Sig.CONVERGED)
"""What :func:`kinematic_outputs` gives, by name: the stage's outputs
(:data:`pfollow.interface.KINEMATIC_OUTPUTS`) and whether the projection converged (and
``s_ddot_d``, the governed law's s_d'' [m/s^2], on the compiled engine's cascade with a
governed timing law)."""


def all_finite(x) -> ca.SX:
    """1 if every entry of x is finite: a sum is NaN or infinite if any term is."""
    return ca.fabs(ca.sum1(x)) < ca.inf


def kinematic_outputs(kinematic, arm, t, q, v, s_hint) -> tuple[dict, ReferenceExpressions]:
    """(outputs, ref): the kinematic stage at the foot point found from ``s_hint`` (the
    stage's ``symbolic_foot_point``), as a dict of :data:`OUTPUT_NAMES` and as the
    :class:`~pfollow.interface.ReferenceExpressions` the dynamic stage reads. The foot point
    is a pure symbol while the stage is traced (automatic differentiation by s needs one) and
    substituted afterwards."""
    s_sym = ca.SX.sym(Sig.S)
    traced = kinematic.symbolic(arm, t, q, v, s_sym)
    s, converged = kinematic.symbolic_foot_point(traced.p, s_hint)

    def at_foot(x):  # and at the run's time, for a law with a clock of its own
        return kinematic.timing.at_time([ca.substitute(ca.SX(x), s_sym, s)], t)[0]

    ref = ReferenceExpressions(**{name: at_foot(x) for name, x in traced.as_dict().items()})
    return {**ref.as_dict(), Sig.CONVERGED: converged}, ref


def controller_function(controller, arm_of: Callable, lifted) -> ca.Function:
    """The cascade of ``controller`` as one function on symbolic arms: (t, q, v, x, s_hint,
    constants) -> the kinematic stage's :data:`OUTPUT_NAMES`, ``u`` and ``x_rate`` (the rate
    of the controller's state x: the estimates, then the law's internal states) by name.
    ``arm_of(robot)`` gives the arm of each stage's robot; ``constants`` are the
    configuration's numbers that ``lifted`` (a :class:`~pfollow.constants.LiftedConstants`
    being recorded) holds once the controller is traced."""
    kinematic, dynamic = controller.kinematic, controller.dynamic
    nq, nv, k = kinematic.robot.nq, kinematic.robot.nv, controller.state_size
    t, hint = ca.SX.sym(Sig.T), ca.SX.sym(Sig.S_HINT)
    q, v, x = ca.SX.sym(Sig.Q, nq), ca.SX.sym(Sig.V, nv), ca.SX.sym(Sig.X, k)
    outs, ref = kinematic_outputs(kinematic, arm_of(kinematic.robot), t, q, v, hint)
    n_law = dynamic.n_states
    u, rate = dynamic.symbolic(arm_of(dynamic.model), q, v, ref, x[:n_law])
    if kinematic.timing.state_names:
        outs, u, rate = governed(kinematic.timing, outs, u, rate, x[n_law:])
    outs.update(u=u, x_rate=ca.reshape(rate, k, 1))
    return ca.Function(
        "pfollow_controller", [t, q, v, x, hint, lifted.symbols], list(outs.values()),
        [Sig.T, Sig.Q, Sig.V, Sig.X, Sig.S_HINT, Sig.CONSTANTS], list(outs),
    )  # fmt: skip


def affine_parts(exprs: list, x) -> tuple[list, list]:
    """(values at x = 0, slopes d/dx) of ``exprs``, each affine in the SX symbol ``x``, by one
    forward sweep of automatic differentiation over all of them (they share the graph).
    Raises :class:`InvalidParameter` (``timing``) where one is not affine in x."""
    exprs = [ca.SX(e) for e in exprs]
    flat = ca.vertcat(*[ca.vec(e) for e in exprs])
    slope = ca.jtimes(flat, x, ca.DM(1.0))
    if ca.depends_on(slope, x):
        # the graph may name x where it cancels (a product with a term that is zero on this
        # path: a line's curvature): the second derivative must vanish at sampled points
        if not _vanishes(ca.jtimes(slope, x, ca.DM(1.0))):
            raise InvalidParameter(
                "a governed law needs a dynamic law whose torque is affine in theta_ddot_ref "
                "(and so in s_d''); this one is not",
                name="timing",
            )
        slope = ca.substitute(slope, x, ca.DM(0.0))
    value = ca.substitute(flat, x, ca.DM(0.0))
    values, slopes, k = [], [], 0
    for e in exprs:
        n = e.numel()
        values.append(ca.reshape(value[k : k + n], e.shape))
        slopes.append(ca.reshape(slope[k : k + n], e.shape))
        k += n
    return values, slopes


AFFINE_SAMPLES = 8
"""Seeded random points at which a second derivative that the graph cannot rule out must be
zero (:func:`affine_parts`)."""


def _vanishes(second) -> bool:
    """Whether the SX expression ``second`` is zero (to 1e-9) at :data:`AFFINE_SAMPLES` seeded
    random values of its symbols, each in [-1, 1] (non-finite entries, outside an expression's
    domain, are skipped; some must be finite)."""
    symbols = ca.symvar(second)
    evaluate = ca.Function("pfollow_affine_check", symbols, [second])
    rng = np.random.default_rng(0)
    finite = 0
    for _ in range(AFFINE_SAMPLES):
        values = [rng.uniform(-1.0, 1.0, sym.shape) for sym in symbols]
        result = np.asarray(evaluate(*values), dtype=float)
        kept = result[np.isfinite(result)]  # a point outside an expression's domain says nothing
        finite += kept.size
        if not np.all(np.abs(kept) <= 1e-9):
            return False
    return finite > 0


def governed(timing, outs: dict, u, rate, state) -> tuple:
    """(outs, u, rate) with a governed timing law's acceleration chosen
    (:meth:`~pfollow.planning.Governed.symbolic_acceleration`) and its state (s_d, s_d') read
    from ``state``: the rate gains (s_d', s_d''), the outputs ``s_ddot_d``.

    Every output is affine in s_d'' (it enters through theta_ddot_ref only), so each is
    value + slope s_d'' from one forward sweep: the torque's two parts u0 and b for the
    governor, and no second evaluation of the law at the chosen s_d''."""
    names = list(outs)
    values, slopes = affine_parts([*outs.values(), u, rate], timing.acceleration_symbol)
    u0, b = values[-2], slopes[-2]
    z = timing.state_symbols
    sdd = timing.symbolic_acceleration(u0, b, z[0], z[1])
    exprs = [v + d * sdd for v, d in zip(values, slopes, strict=True)]
    exprs = ca.substitute([*exprs, sdd], [z], [state])
    *values, u, rate, sdd = exprs
    outs = dict(zip(names, values, strict=True))
    outs[Sig.S_DDOT_D] = sdd
    return outs, u, ca.vertcat(rate, state[1], sdd)


def reference_symbols(nv: int, task: int) -> tuple[ReferenceExpressions, dict]:
    """(ref, symbols): the kinematic stage's output as the dynamic stage reads it, a
    :class:`~pfollow.interface.ReferenceExpressions` of fresh symbols, and those symbols by
    name (``task``: the task's dimension), one per line of
    :data:`~pfollow.interface.KINEMATIC_OUTPUTS`."""
    sym = {o.name: ca.SX.sym(o.name, *output_shape(o, nv, task)) for o in KINEMATIC_OUTPUTS}
    return ReferenceExpressions(**sym), sym
