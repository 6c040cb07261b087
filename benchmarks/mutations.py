"""Which deliberate mistakes the tests catch: each mutation of MUTATIONS (a sign, a dropped
term, a wrong bit) is applied to a copy of the package, the test module of the mutated
module's own runs on it (``-x``, in a subprocess), and the mutation counts as caught when that
module fails. The ratio is measured, not assumed (issue 35: of 24 observable mutations the
suite once caught 16). Each mutation must apply to the source as it is: one that no longer
matches is reported as stale, so the list is kept true as the code changes.

Run: python benchmarks/mutations.py [--only NAME ...] [--jobs 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]


class Mutation(NamedTuple):
    name: str
    file: str
    """The mutated module, relative to the repository."""
    old: str
    new: str
    tests: str
    """The test module(s) that must catch it (its own module's), space-separated."""


MUTATIONS = (
    Mutation("governor: no terminal ceiling", "pfollow/planning/governor.py",
             "        end_binds = v_end <= v_c", "        end_binds = v_end < -1.0",
             "tests/test_governor.py"),
    Mutation("governor: the bounds by construction dropped", "pfollow/planning/governor.py",
             "        return ca.fmin(ca.fmax(chosen, lowest), highest)",
             "        return chosen", "tests/test_governor.py"),
    Mutation("timing: held at the end itself", "pfollow/path/timing/base.py",
             "((s_max, s > s_max), (s_min, s < s_min))",
             "((s_max, s >= s_max), (s_min, s <= s_min))", "tests/test_timing.py"),
    Mutation("identification: u filtered, the regressor not",
             "pfollow/model/identification.py",
             "    rows = motion.kept(np.concatenate([Y, F], axis=2), stride)",
             "    rows = np.concatenate([Y, F], axis=2)[motion.edge : n - motion.edge : stride]",
             "tests/test_identification.py"),
    Mutation("identification: the forward scheme half a sample late",
             "pfollow/model/identification.py",
             "        samples = (t[:-1], q[:-1], v[:-1], forward, u[:-1])",
             "        samples = (t[1:], q[1:], v[1:], forward, u[1:])",
             "tests/test_identification.py"),
    Mutation("identification: white-noise deviations (no lags)",
             "pfollow/model/identification.py",
             "    lags = [math.ceil(m.edge / stride) for m in motions]",
             "    lags = [0 for m in motions]", "tests/test_identification.py"),
    Mutation("gain with a zero entry accepted", "pfollow/validation.py",
             "        if np.any(arr <= 0.0):\n            raise InvalidParameter(f\"all entries",
             "        if np.any(arr < 0.0):\n            raise InvalidParameter(f\"all entries",
             "tests/test_validation.py"),
    Mutation("export: non-finite output is bit 32", "pfollow/export/function.py",
             "status + 16 * (1 - output_ok)", "status + 32 * (1 - output_ok)",
             "tests/test_export.py"),
    Mutation("export: HOLDING without 16", "pfollow/export/function.py",
             "HOLDING = 1 | 2 | 4 | 16", "HOLDING = 1 | 2 | 4", "tests/test_export.py"),
    Mutation("recording: orientation_error not saved", "pfollow/io/recording.py",
             "        for key in (*SERIES, *MEASURED_SERIES, *SCENE_SERIES):\n"
             "            data = getattr",
             "        for key in (k for k in SERIES if k != 'orientation_error'):\n"
             "            data = getattr", "tests/test_recording.py"),
    Mutation("recording: torque columns swapped", "pfollow/io/recording.py",
             "            data = np.asarray(data, dtype=float)\n",
             "            data = np.asarray(data, dtype=float)\n"
             "            data = data[:, [1, 0, *range(2, data.shape[1])]]"
             " if key == 'u' else data\n",
             "tests/test_recording.py"),
    Mutation("RK4: wrong weights on the state's rate", "pfollow/engines/loop.py",
             "a_new = a + c * (rate + 2 * r2 + 2 * r3 + r4)",
             "a_new = a + c * (rate + 2 * r2 + r3 + 2 * r4)", "tests/test_loop.py"),
    Mutation("RK4: wrong weights on the velocity", "pfollow/engines/loop.py",
             "v_new = v + c * (acc + 2 * acc2 + 2 * acc3 + acc4)",
             "v_new = v + c * (acc + acc2 + 2 * acc3 + 2 * acc4)", "tests/test_loop.py"),
    Mutation("consistent fit without friction >= 0", "pfollow/model/consistent.py",
             "    if n_f:\n        constraints.append(x[n_std:] >= 0)\n", "",
             "tests/test_consistent.py"),
    Mutation("seal not checked", "pfollow/io/recording.py",
             "            sealed = head[:SEAL_SIZE] == _seal(_file_crc(f))",
             "            sealed = True", "tests/test_recording.py"),
    Mutation("log3: axial vector's sign", "pfollow/rotation.py",
             "    return factor * vee(R)", "    return -factor * vee(R)",
             "tests/test_rotation.py"),
    Mutation("exp3: series term dropped", "pfollow/rotation.py",
             "0.5 - t / 24.0 + t * t / 720.0", "0.5 + t * t / 720.0", "tests/test_rotation.py"),
    Mutation("time-optimal check: q'' s_d'^2 -> q'' s_d'", "pfollow/planning/time_optimal.py",
             "    a = d1 * sdd[:, None] + d2 * (sd**2)[:, None]",
             "    a = d1 * sdd[:, None] + d2 * sd[:, None]", "tests/test_time_optimal.py"),
    Mutation("plan: torque with q'' s_d' for q'' s_d'^2", "pfollow/planning/feasibility.py",
             "path.d2q_ds2 * (s_dot**2)[:, None]", "path.d2q_ds2 * s_dot[:, None]",
             "tests/test_planning.py"),
    Mutation("plan: the last sample's point not timed", "pfollow/planning/feasibility.py",
             "        found = k < len(run)\n", "        found = k < len(run) - 1\n",
             "tests/test_planning.py"),
    Mutation("composite law: Gamma dropped from the prediction term",
             "pfollow/control/composite.py",
             "rate = rate - kappa * (constant(self.Gamma, \"Gamma\") @ phi) * eps",
             "rate = rate - kappa * phi * eps", "tests/test_composite.py"),
    Mutation("Slotine-Li: the gravity-free copy's sign", "pfollow/engines/arm.py",
             "            Cw = self.slotine_li_torque(q, v, w, zero, pi)",
             "            Cw = -self.slotine_li_torque(q, v, w, zero, pi)",
             "tests/test_engines_arm.py"),
    Mutation("margins: the table's last margin skipped", "pfollow/interface.py",
             "    for name in MARGIN_OUTPUTS:\n", "    for name in MARGIN_OUTPUTS[:-1]:\n",
             "tests/test_simulation.py"),
    Mutation("margin summary: Weyl's bound halved", "pfollow/model/pseudo_inertia.py",
             "    spread = spread * (1 + 1e-12)", "    spread = 0.5 * spread * (1 + 1e-12)",
             "tests/test_pseudo_inertia.py"),
    Mutation("start: the desired offsets ignored", "pfollow/planning/start.py",
             "    error = ref.p - ref.r - ref.rotation @ offsets", "    error = ref.p - ref.r",
             "tests/test_start.py"),
    Mutation("guard: the lower bound's outward direction flipped", "pfollow/control/guard.py",
             "active = ca.logic_and(depth < 1, parts[i] < 0)",
             "active = ca.logic_and(depth < 1, parts[i] > 0)", "tests/test_guard.py"),
    Mutation("guard: the leakage pulls toward zero", "pfollow/control/guard.py",
             '(a_hat - constant(self.nominal, "a_0"))', "a_hat", "tests/test_guard.py"),
    Mutation("drive: the actuator's start torque acts, not its period mean",
             "pfollow/model/drive.py",
             "mean = w + (self._torque - w) * ((1.0 - self._decay) / a_dt)",
             "mean = self._torque", "tests/test_drive.py"),
    Mutation("drive: the differentiated velocity unfiltered", "pfollow/model/drive.py",
             "self._v_filtered + self._alpha * (raw - self._v_filtered)", "raw",
             "tests/test_drive.py"),
    Mutation("symbolic arm: the armature's sign", "pfollow/engines/arm.py",
             "tau[j] + float(armature[j]) * a[int(j)]", "tau[j] - float(armature[j]) * a[int(j)]",
             "tests/test_drive.py"),
    Mutation("MuJoCo plant: one step whatever the timestep", "pfollow/model/mujoco_plant.py",
             "for _ in range(self.substeps):", "for _ in range(1):",
             "tests/test_mujoco_plant.py"),
    Mutation("redundancy: the joint-limit descent's sign", "pfollow/control/redundancy.py",
             "z[iv] = -w * (q[iq] - middle) / half", "z[iv] = w * (q[iq] - middle) / half",
             "tests/test_redundancy.py"),
    Mutation("redundancy: z not projected into the null space", "pfollow/control/redundancy.py",
             "y = ca.solve(AAt, w - A @ z)", "y = ca.solve(AAt, w)",
             "tests/test_redundancy.py"),
    Mutation("collision: adjacent bodies paired", "pfollow/model/collision.py",
             "return i == j or model.parents[i] == j or model.parents[j] == i", "return i == j",
             "tests/test_collision.py"),
    Mutation("collision: a body's shapes at their largest distance", "pfollow/model/collision.py",
             "np.minimum.at(out, self._group, raw)", "np.maximum.at(out, self._group, raw)",
             "tests/test_collision.py"),
    Mutation("plan: the contact margin ignored", "pfollow/planning/feasibility.py",
             "plan.distances[order, j] <= plan.contact_margin", "plan.distances[order, j] <= 0",
             "tests/test_collision.py"),
)  # fmt: skip


def run_one(m: Mutation, timeout: float) -> tuple[str, float]:
    """'caught', 'MISSED', 'stale' (the text to replace is not in the file) or 'timeout'."""
    source = (ROOT / m.file).read_text()
    if source.count(m.old) != 1:
        return "stale", 0.0
    with tempfile.TemporaryDirectory(prefix="pfollow-mutant-") as tmp:
        copy = Path(tmp)
        shutil.copytree(ROOT / "pfollow", copy / "pfollow",
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
        shutil.copytree(
            ROOT / "tests", copy / "tests", ignore=shutil.ignore_patterns("__pycache__")
        )
        for name in ("urdf", "configs", "docs", "README.md", "pyproject.toml"):
            target = ROOT / name
            (copy / name).symlink_to(target, target_is_directory=target.is_dir())
        (copy / m.file).write_text(source.replace(m.old, m.new))
        env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1"}
        cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
               *m.tests.split()]  # fmt: skip
        t0 = time.perf_counter()
        try:
            done = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - t0
        took = time.perf_counter() - t0
        return ("caught" if done.returncode != 0 else "MISSED"), took


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", help="mutations whose name contains one of these")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=900.0)
    args = parser.parse_args()
    chosen = [m for m in MUTATIONS if not args.only or any(o in m.name for o in args.only)]
    print("| mutation | its test module | outcome | seconds |\n|---|---|---|---|")
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        outcomes = list(pool.map(lambda m: run_one(m, args.timeout), chosen))
    for m, (outcome, took) in zip(chosen, outcomes, strict=True):
        print(f"| {m.name} | {m.tests} | {outcome} | {took:.0f} |")
    caught = sum(o == "caught" for o, _ in outcomes)
    live = sum(o in ("caught", "MISSED") for o, _ in outcomes)
    print(f"\ncaught {caught} of {live} applicable mutations"
          f" ({len(outcomes) - live} stale or timed out)")  # fmt: skip
    return 0 if caught == live else 1


if __name__ == "__main__":
    sys.exit(main())
