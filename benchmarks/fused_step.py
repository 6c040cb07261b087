"""The paper's adaptive step hand-fused into one pure-Python loop: a bound, not a product.

Everything pfollow's stages do for the first paper experiment (sampled control, semi-implicit
Euler), written as one loop body on Python floats with no stage objects and no CasADi: one
Pinocchio pass for C, p, J, dJ/dt, the projection by Newton's method on the helix's closed
form, its Serret-Frenet frame in closed form, eq. (27) and its time derivative by hand, the
adaptive law (36)-(37) with the paper's a5 (regressor column (0, 0, cos q3)), the plant's aba
and the Euler update. It reads its gains, helix and timing law from the built experiment,
and :func:`check` asserts that it reproduces pfollow's own trajectory: an implementation
independent of the stage expressions, and the least a pure-Python loop of this step costs.
``bench_step.py`` times it beside pfollow's engines and the floor.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def helix_frame(helix):
    """(project, frame_rows) of a :class:`pfollow.Helix` in closed form: r = (a cos, a sin,
    b phi), phi = s/L; T = (-a sin, a cos, b)/L, N = (-cos, -sin, 0), B = (b sin, -b cos, a)/L,
    c = a/L^2, tau = b/L^2."""
    a, b = helix.radius, helix.pitch / (2 * math.pi)
    L = math.hypot(a, b)
    k, dk = (a / L**2, 0.0, b / L**2), (0.0, 0.0, 0.0)

    def project(p, s):
        for _ in range(25):
            cs, sn = math.cos(s / L), math.sin(s / L)
            dx, dy, dz = p[0] - a * cs, p[1] - a * sn, p[2] - b * s / L
            f = (-a * sn * dx + a * cs * dy + b * dz) / L
            fp = (-a * cs * dx - a * sn * dy) / L**2 - 1.0
            step = -f / fp
            s += step
            if abs(step) < 1e-7 * max(1.0, abs(s)):
                return s
        raise RuntimeError("no foot point")

    def frame_rows(s):
        cs, sn = math.cos(s / L), math.sin(s / L)
        rows = ((-a * sn / L, -cs, b * sn / L), (a * cs / L, -sn, -b * cs / L), (b / L, 0.0, a / L))
        return (a * cs, a * sn, b * s / L), rows, k, dk

    return project, frame_rows


def run_fused(experiment, steps: int, dt: float = 1e-3, record_every: int = 10):
    """(seconds per step, final q, final v) of the fused loop from the experiment's q0."""
    ctl = experiment.controller
    kin, dyn = ctl.kinematic, ctl.dynamic
    robot = kin.robot
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id
    pmodel = experiment.plant.robot.model
    pdata = pmodel.createData()
    coefficients = kin.timing.coefficients[::-1]  # the paper's polynomial s_d(t), by Horner
    project, frame_rows = helix_frame(kin.curve)
    (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = kin.Kp.tolist()
    q2d, q3d = kin.offsets
    (K00, K01, K02), (K10, K11, K12), (K20, K21, K22) = dyn.Kd.tolist()
    minus_gamma = (-dyn.Gamma).tolist()
    a_model = dyn.parametrization.model_values.tolist()
    zero, tol = np.zeros(3), kin.singular_tolerance
    q, v = experiment.q0.copy(), np.zeros(3)
    a = dyn.initial_estimates().tolist()
    s_hint = 0.0
    recorded = np.empty((steps // record_every + 1, 3))
    n = 0
    cori, place = pin.computeCoriolisMatrix, pin.updateFramePlacement
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    rnea, aba, array, isfinite, sqrt = pin.rnea, pin.aba, np.array, math.isfinite, math.sqrt
    t0 = time.perf_counter()
    for i in range(steps):
        t = i * dt
        (C00, C01, C02), (C10, C11, C12), (C20, C21, C22) = cori(model, data, q, v).tolist()
        p = place(model, data, fid).translation.tolist()
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = jac(model, data, fid, LWA)[:3].tolist()
        (d00, d01, d02), (d10, d11, d12), (d20, d21, d22) = jac_dot(model, data, fid, LWA)[
            :3
        ].tolist()
        c00, c01, c02 = j11 * j22 - j12 * j21, j12 * j20 - j10 * j22, j10 * j21 - j11 * j20
        det = j00 * c00 + j01 * c01 + j02 * c02
        norms = (
            sqrt(j00 * j00 + j10 * j10 + j20 * j20)
            * sqrt(j01 * j01 + j11 * j11 + j21 * j21)
            * sqrt(j02 * j02 + j12 * j12 + j22 * j22)
        )
        if abs(det) < tol * norms:
            raise RuntimeError("singular J")
        kk = 1.0 / det
        i00, i01, i02 = c00 * kk, (j02 * j21 - j01 * j22) * kk, (j01 * j12 - j02 * j11) * kk
        i10, i11, i12 = c01 * kk, (j00 * j22 - j02 * j20) * kk, (j02 * j10 - j00 * j12) * kk
        i20, i21, i22 = c02 * kk, (j01 * j20 - j00 * j21) * kk, (j00 * j11 - j01 * j10) * kk
        s = project(p, s_hint)
        (rx, ry, rz), rows, (ka, kb, kc), (dka, dkb, dkc) = frame_rows(s)
        (T0, U0, V0), (T1, U1, V1), (T2, U2, V2) = rows
        dx, dy, dz = p[0] - rx, p[1] - ry, p[2] - rz
        q2 = U0 * dx + U1 * dy + U2 * dz
        q3 = V0 * dx + V1 * dy + V2 * dz
        b0, b1, b2 = -ka * q2 - kb * q3, -kc * q3, kc * q2
        h = 1.0 + b0
        v0, v1, v2 = v.tolist()
        pd0 = j00 * v0 + j01 * v1 + j02 * v2
        pd1 = j10 * v0 + j11 * v1 + j12 * v2
        pd2 = j20 * v0 + j21 * v1 + j22 * v2
        s_dot = (T0 * pd0 + T1 * pd1 + T2 * pd2) / h
        q2_dot = U0 * pd0 + U1 * pd1 + U2 * pd2 - b1 * s_dot
        q3_dot = V0 * pd0 + V1 * pd1 + V2 * pd2 - b2 * s_dot
        sd = sd_dot = sd_ddot = 0.0
        for c in coefficients:
            sd_ddot = sd_ddot * t + sd_dot
            sd_dot = sd_dot * t + sd
            sd = sd * t + c
        sd_ddot *= 2.0
        e0, e1, e2 = s - sd, q2 - q2d, q3 - q3d
        f0 = s_dot - sd_dot
        w0 = sd_dot - (k00 * e0 + k01 * e1 + k02 * e2)
        w1 = -(k10 * e0 + k11 * e1 + k12 * e2)
        w2 = -(k20 * e0 + k21 * e1 + k22 * e2)
        wd0 = sd_ddot - (k00 * f0 + k01 * q2_dot + k02 * q3_dot)
        wd1 = -(k10 * f0 + k11 * q2_dot + k12 * q3_dot)
        wd2 = -(k20 * f0 + k21 * q2_dot + k22 * q3_dot)
        g0, g1, g2 = h * w0, b1 * w0 + w1, b2 * w0 + w2
        pr0 = T0 * g0 + U0 * g1 + V0 * g2
        pr1 = T1 * g0 + U1 * g1 + V1 * g2
        pr2 = T2 * g0 + U2 * g1 + V2 * g2
        tr0 = i00 * pr0 + i01 * pr1 + i02 * pr2
        tr1 = i10 * pr0 + i11 * pr1 + i12 * pr2
        tr2 = i20 * pr0 + i21 * pr1 + i22 * pr2
        bd0 = s_dot * (-dka * q2 - dkb * q3) - ka * q2_dot - kb * q3_dot
        bd1 = s_dot * (-dkc * q3) - kc * q3_dot
        bd2 = s_dot * (dkc * q2) + kc * q2_dot
        a0 = s_dot * (-ka * g1 - kb * g2) + wd0 * h + w0 * bd0
        a1 = s_dot * (ka * g0 - kc * g2) + wd0 * b1 + w0 * bd1 + wd1
        a2 = s_dot * (kb * g0 + kc * g1) + wd0 * b2 + w0 * bd2 + wd2
        c0 = T0 * a0 + U0 * a1 + V0 * a2 - (d00 * tr0 + d01 * tr1 + d02 * tr2)
        c1 = T1 * a0 + U1 * a1 + V1 * a2 - (d10 * tr0 + d11 * tr1 + d12 * tr2)
        c2 = T2 * a0 + U2 * a1 + V2 * a2 - (d20 * tr0 + d21 * tr1 + d22 * tr2)
        ar = [
            i00 * c0 + i01 * c1 + i02 * c2,
            i10 * c0 + i11 * c1 + i12 * c2,
            i20 * c0 + i21 * c1 + i22 * c2,
        ]
        ed0, ed1, ed2 = v0 - tr0, v1 - tr1, v2 - tr2
        t0_, t1_, t2_ = rnea(model, data, q, zero, array(ar)).tolist()
        u0 = t0_ + C00 * tr0 + C01 * tr1 + C02 * tr2 - (K00 * ed0 + K01 * ed1 + K02 * ed2)
        u1 = t1_ + C10 * tr0 + C11 * tr1 + C12 * tr2 - (K10 * ed0 + K11 * ed1 + K12 * ed2)
        u2 = t2_ + C20 * tr0 + C21 * tr1 + C22 * tr2 - (K20 * ed0 + K21 * ed1 + K22 * ed2)
        y = []
        columns = [(0.0, 0.0, math.cos(q[2]))]  # the paper's a5 (eq. 64)
        for col, aj, a0j in zip(columns, a, a_model, strict=True):
            da = aj - a0j
            u0, u1, u2 = u0 + da * col[0], u1 + da * col[1], u2 + da * col[2]
            y.append(col[0] * ed0 + col[1] * ed1 + col[2] * ed2)
        rate = [sum(map(float.__mul__, row, y)) for row in minus_gamma]
        if not isfinite(u0 + u1 + u2 + sum(rate)):
            raise RuntimeError("non-finite torque")
        if i % record_every == 0:
            recorded[n] = q
            n += 1
        acc0, acc1, acc2 = aba(pmodel, pdata, q, v, array((u0, u1, u2))).tolist()
        v0, v1, v2 = v0 + dt * acc0, v1 + dt * acc1, v2 + dt * acc2
        x0, x1, x2 = q.tolist()
        q, v = array((x0 + dt * v0, x1 + dt * v1, x2 + dt * v2)), array((v0, v1, v2))
        a = [x + dt * r for x, r in zip(a, rate, strict=True)]
        s_hint = s + s_dot * dt
    return (time.perf_counter() - t0) / steps, q, v


def pinocchio_only(experiment, steps: int, dt: float = 1e-3) -> float:
    """Seconds per step of the fused loop's Pinocchio calls and array conversions alone, with
    the algebra between them left out: the bound of any loop that drives these calls from
    Python."""
    robot = experiment.controller.kinematic.robot
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id
    pmodel = experiment.plant.robot.model
    pdata = pmodel.createData()
    q, v, zero = experiment.q0.copy(), np.zeros(3), np.zeros(3)
    cori, place = pin.computeCoriolisMatrix, pin.updateFramePlacement
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    rnea, aba, array = pin.rnea, pin.aba, np.array
    t0 = time.perf_counter()
    for _ in range(steps):
        cori(model, data, q, v).tolist()
        place(model, data, fid).translation.tolist()
        jac(model, data, fid, LWA)[:3].tolist()
        jac_dot(model, data, fid, LWA)[:3].tolist()
        tau = rnea(model, data, q, zero, array((0.0, 0.0, 0.0))).tolist()
        acc0, acc1, acc2 = aba(pmodel, pdata, q, v, array(tau)).tolist()
        v0, v1, v2 = v.tolist()
        x0, x1, x2 = q.tolist()
        v0, v1, v2 = v0 + dt * acc0, v1 + dt * acc1, v2 + dt * acc2
        q, v = array((x0 + dt * v0, x1 + dt * v1, x2 + dt * v2)), array((v0, v1, v2))
    return (time.perf_counter() - t0) / steps


def check(experiment, steps: int = 2000) -> float:
    """Largest |q| difference between the fused loop and pfollow after ``steps`` steps; raises
    if they differ by more than 1e-9."""
    result = experiment.simulator.run(experiment.q0, steps * experiment.simulator.dt)
    _, q, _ = run_fused(experiment, steps, experiment.simulator.dt)
    diff = float(np.abs(q - result.q[-1]).max())
    if not diff < 1e-9:
        raise AssertionError(f"the fused loop left pfollow's trajectory by {diff:.3g}")
    return diff
