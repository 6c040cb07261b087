"""The governed timing law against constant speed and offline time-optimal timing, for
docs/planning.md.

The set-up (configs/examples/ur5_governed.yaml): the UR5 with its wrist locked follows its
helix with the adaptive law (eqs. 36-37) on the 10 standard parameters of the forearm, which
carries an unknown payload 30 % as heavy as the model's forearm; the estimates start at the
nominal (payload-free) values. The torque limits come from a nominal run: the payload-free
arm at the constant nominal speed, whose peak torque per joint, times 0.8, is the limit where
that is more than the payload plant's gravity torque needs (1.25 times its peak along the
path); elsewhere no timing could keep the limit, and the joint keeps 1.25 times the gravity
peak (joint 3 on this path, see docs/planning.md). Then, with the payload and those limits:

- (a) constant speed s_d' = v_nom from the start;
- (b) the time-optimal profile (toppra) on the nominal model within the same limits;
- (c) the governed law: v_nom and (b)'s profile as the ceiling, the limits online on the
  controller's estimates.

For each: the saturated samples (the plant clips the torque), the largest distance of the
tool from the path [m], the largest |s - s_d| [m], the traversal time (s_d within 1 mm of the
end of the distance) and how far s_d went past that end. Writes docs/figures/governor_ur5.png
(s_d' and u / limit per joint for (a), (b), (c)) unless --no-figures.

With --cases, the comparison like for like (issue 35): every timing from rest to rest over
the same 2 m, (a') a trapezoidal timing tuned per case (v_max = v_nom, the largest a_max with
no saturated sample, by bisection) as the plain baseline, (b) and (c) as above, over six
payload and centre-of-mass cases and three control rates, with the example's limits; the mean
and the worst of each figure, and where a goal (no saturated sample, path error below 1 mm,
s_d within 1 mm of the end) is missed.

Run: python benchmarks/governor.py [--no-figures] [--cases]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from pfollow.io.experiment import build_configured

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "examples" / "ur5_governed.yaml"
PEAK_SHARE = 0.8
GRAVITY_MARGIN = 1.25


def _run(overrides: list[str]):
    experiment = build_configured(str(CONFIG), overrides)
    return experiment, experiment.run()


def _gravity_peak(experiment, result) -> np.ndarray:
    """max |g(q)| per joint of the plant (with its payload) along the run's joint path."""
    model = experiment.plant.robot.model
    data = model.createData()
    return np.max([np.abs(pin.computeGeneralizedGravity(model, data, q)) for q in result.q], 0)


def metrics(experiment, result, distance: float) -> dict:
    s_d = result.xi_d[:, 0]
    s_end = s_d[0] + distance
    reached = np.nonzero(s_d >= s_end - 1e-3)[0]
    offset = np.linalg.norm(result.xi[:, 1:] - result.xi_d[:, 1:], axis=1)
    return {
        "status": result.status,
        "saturated_samples": int(np.any(result.saturated, axis=1).sum()),
        "path_error": float(offset.max()),
        "lag": float(np.abs(result.xi[:, 0] - s_d).max()),
        "traversal": float(result.t[reached[0]]) if len(reached) else float("nan"),
        "past_end": float(s_d.max() - s_end),
        "stops": bool(abs(s_d[-1] - s_d[-2]) < 1e-9),
        "peak_ratio": np.abs(result.u).max(0) / experiment.plant.torque_limits,
    }


CASES = {
    "no payload": None,
    "0.7 kg": (0.7, [0.0, 0.0, 0.05]),
    "1.47 kg (the example)": (1.47, [0.0, 0.0, 0.05]),
    "1.47 kg, c off-axis": (1.47, [0.05, 0.0, 0.05]),
    "2 kg, c at 0.1 m": (2.0, [0.0, 0.0, 0.1]),
    "3 kg": (3.0, [0.0, 0.0, 0.05]),
}
"""The plant's payload per case: (mass [kg], centre of mass in the tool frame [m])."""
RATES = (0.002, 0.001, 0.0005)
"""The control periods [s] (500 Hz, 1 kHz, 2 kHz)."""


def _payload_keys(case) -> list[str]:
    if case is None:
        return ["plant.payload=null"]
    mass, com = case
    return [f"plant.payload={{mass: {mass}, com: {com}}}"]


def _tuned_trapezoid(common: list[str], v_nom: float, distance: float) -> tuple[float, dict]:
    """The largest a_max [m/s^2] (bisection on a log scale, 0.3 to 100) whose trapezoid has
    no saturated sample, and its metrics."""

    def attempt(a_max):
        timing = (f"timing={{kind: trapezoidal, distance: {distance}, v_max: {v_nom}, "
                  f"a_max: {a_max}}}")  # fmt: skip
        exp, res = _run([*common, timing])
        return metrics(exp, res, distance)

    lo, hi = 0.3, 100.0
    best = attempt(lo)
    if best["saturated_samples"]:
        return lo, best
    for _ in range(8):
        middle = float(np.sqrt(lo * hi))
        m = attempt(middle)
        if m["saturated_samples"]:
            hi = middle
        else:
            lo, best = middle, m
    return lo, best


def comparison() -> int:
    """The like-for-like table over :data:`CASES` and :data:`RATES`."""
    base = build_configured(str(CONFIG), [])
    law = base.config.timing
    v_nom, distance = law.speed, law.distance
    lim = "[" + ", ".join(f"{x:.6g}" for x in law.torque_limits) + "]"
    optimal = (f"timing={{kind: time_optimal, distance: {distance}, torque_limits: {lim}, "
               f"torque_margin: {law.torque_margin}}}")  # fmt: skip
    rows: dict[str, list[dict]] = {"(a') trapezoid, tuned": [], "(b) time-optimal": [],
                                   "(c) governed": []}  # fmt: skip
    print("| case | rate [Hz] | timing | saturated | path error [mm] | traversal [s] | "
          "s_d past the end [mm] |\n|---|---|---|---|---|---|---|")  # fmt: skip
    for case_name, case in CASES.items():
        for dt in RATES:
            common = [*_payload_keys(case), f"simulation.dt={dt}", "simulation.duration=3.0"]
            a_max, trapezoid = _tuned_trapezoid(common, v_nom, distance)
            found = {
                "(a') trapezoid, tuned": trapezoid,
                "(b) time-optimal": metrics(*_run([*common, optimal]), distance),
                "(c) governed": metrics(*_run(common), distance),
            }
            for name, m in found.items():
                rows[name].append(m)
                label = f"{name} (a_max {a_max:.3g})" if name.startswith("(a'") else name
                print(f"| {case_name} | {1 / dt:.0f} | {label} | {m['saturated_samples']} | "
                      f"{1e3 * m['path_error']:.3g} | {m['traversal']:.3f} | "
                      f"{1e3 * m['past_end']:.3g} |", flush=True)  # fmt: skip
    print(f"\nover {len(CASES)} cases x {len(RATES)} rates (mean / worst):\n")
    print("| timing | saturated samples | path error [mm] | traversal [s] | s_d past the end [mm] "
          "| goals missed |\n|---|---|---|---|---|---|")  # fmt: skip
    for name, ms in rows.items():
        sat = np.array([m["saturated_samples"] for m in ms], float)
        err = 1e3 * np.array([m["path_error"] for m in ms])
        trav = np.array([m["traversal"] for m in ms])
        past = 1e3 * np.array([m["past_end"] for m in ms])
        missed = sum(int(m["saturated_samples"] > 0 or m["path_error"] > 1e-3
                         or abs(m["past_end"]) > 1e-3) for m in ms)  # fmt: skip
        print(f"| {name} | {sat.mean():.3g} / {sat.max():.0f} | {err.mean():.3g} / {err.max():.3g} "
              f"| {np.nanmean(trav):.3f} / {np.nanmax(trav):.3f} | {past.mean():.3g} / "
              f"{np.abs(past).max():.3g} | {missed} of {len(ms)} |")  # fmt: skip
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-figures", action="store_true")
    parser.add_argument("--cases", action="store_true", help="the comparison over cases")
    args = parser.parse_args(argv)
    if args.cases:
        return comparison()
    base = build_configured(str(CONFIG), [])
    law = base.config.timing
    v_nom, distance = law.speed, law.distance
    duration = base.config.simulation.duration
    payload = base.config.plant.payload
    nominal_speed = [f"timing={{kind: constant_speed, speed: {v_nom}}}"]
    # the nominal run: no payload, no limits, constant speed
    _, run0 = _run([*nominal_speed, "plant.payload=null", "plant.torque_limits=none",
                       f"simulation.duration={distance / v_nom}"])  # fmt: skip
    peak = np.abs(run0.u).max(0)
    gravity = _gravity_peak(base, run0)
    limits = np.maximum(PEAK_SHARE * peak, GRAVITY_MARGIN * gravity)
    lim = "[" + ", ".join(f"{x:.6g}" for x in limits) + "]"
    print(
        f"payload {payload.mass:g} kg; nominal run at {v_nom:g} m/s: peak |u| "
        f"{np.round(peak, 2).tolist()}, payload gravity peak {np.round(gravity, 2).tolist()}"
    )
    source = ["peak" if p * PEAK_SHARE >= g * GRAVITY_MARGIN else "gravity"
              for p, g in zip(peak, gravity, strict=True)]  # fmt: skip
    print(f"torque limits {np.round(limits, 3).tolist()} N m (from: {', '.join(source)})")
    limit_keys = [f"plant.torque_limits={lim}"]
    optimal = (f"timing={{kind: time_optimal, distance: {distance}, torque_limits: {lim}, "
               f"torque_margin: {law.torque_margin}}}")  # fmt: skip
    cases = {
        "(a) constant speed": [*nominal_speed, *limit_keys],
        "(b) time-optimal (nominal model)": [optimal, *limit_keys],
        "(c) governed": [*limit_keys, f"timing.torque_limits={lim}"],
    }
    results = {}
    print(
        "\n| timing | saturated samples | path error [mm] | max abs(s - s_d) [mm] | "
        "traversal [s] | s_d past the end [mm] | peak abs(u) / limit |\n"
        "|---|---|---|---|---|---|---|"
    )
    for name, overrides in cases.items():
        exp, res = _run([*overrides, f"simulation.duration={duration}"])
        m = metrics(exp, res, distance)
        results[name] = (exp, res, m)
        past = f"{1e3 * max(m['past_end'], 0.0):.3g}" if m["stops"] else "(does not stop)"
        print(
            f"| {name} | {m['saturated_samples']} | {1e3 * m['path_error']:.3g} | "
            f"{1e3 * m['lag']:.3g} | {m['traversal']:.3f} | "
            f"{past} | "
            f"{', '.join(f'{x:.3f}' for x in m['peak_ratio'])} |"
        )
    if not args.no_figures:
        out = ROOT / "docs" / "figures" / "governor_ur5.png"
        series = {name: (res.t, np.gradient(res.xi_d[:, 0], res.t), res.u / limits)
                  for name, (_, res, _) in results.items()}  # fmt: skip
        figure(series, base.model.velocity_names, out)
        print(f"\nwritten: {out.relative_to(ROOT)}")
    return 0


def figure(series: dict, joints, out: Path) -> None:
    """s_d' against time, then u_j / limit_j per joint, for each timing."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 2.2 * (1 + len(joints))), layout="constrained")
    axes = fig.subplots(1 + len(joints), 1, sharex=True)
    for name, (t, speed, ratio) in series.items():
        axes[0].plot(t, speed, lw=1.2, label=name)
        for j, ax in enumerate(axes[1:]):
            ax.plot(t, ratio[:, j], lw=1.0, label=name)
    axes[0].set_ylabel("s_d' [m/s]")
    axes[0].legend(fontsize=8)
    for j, ax in enumerate(axes[1:]):
        for bound in (-1.0, 1.0):
            ax.axhline(bound, color="tab:red", lw=0.8, ls="--")
        ax.set_ylabel(f"u / limit\n{joints[j]}")
        ax.set_ylim(-1.6, 1.6)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.savefig(out, dpi=100)


if __name__ == "__main__":
    sys.exit(main())
