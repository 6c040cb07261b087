"""Time of offline identification as a user sees it: ``pfollow identify`` on three 30-s UR5
recordings at 1 kHz (configs/examples/ur5_payload.yaml at three path speeds, every step
recorded), the whole command (start-up, loading, filtering, the regressor, least squares,
writing) and the library call alone, against the goal of 5 s; the same with --consistent and
--urdf-out (goal 30 s); then the recovered base parameters against the truth (the plant with
its 2 kg payload), least squares' and the consistent estimate's, by the recordings' own
acceleration scheme (forward: the Euler step) and, for comparison, by the others.

Run: python benchmarks/identify.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.identify import identify_recordings
from pfollow.io.recording import recording_from_result, save_recording

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "examples" / "ur5_payload.yaml"


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for speed in (0.3, 0.2, 0.4):
            overrides = ["output.record_every=1", "simulation.duration=30", f"timing.speed={speed}"]
            exp = build_experiment(load_config(CONFIG, overrides), CONFIG.parent)
            paths.append(save_recording(recording_from_result(exp.run(), exp),
                                        Path(tmp) / f"ur5_{speed}.h5"))  # fmt: skip
        t0 = time.perf_counter()
        report = identify_recordings(paths[:2], paths[2])
        library = time.perf_counter() - t0
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "pfollow", "identify", *map(str, paths[:2]),
               "--validate", str(paths[2]), "-o", str(Path(tmp) / "out")]  # fmt: skip
        subprocess.run(cmd, check=True, capture_output=True)
        command = time.perf_counter() - t0
        t0 = time.perf_counter()
        identify_recordings(paths)
        three = time.perf_counter() - t0
        t0 = time.perf_counter()
        report = identify_recordings(paths[:2], paths[2], consistent=True)
        consistent = time.perf_counter() - t0
        t0 = time.perf_counter()
        cmd = [*cmd, "--urdf-out", str(Path(tmp) / "identified.urdf")]
        subprocess.run(cmd, check=True, capture_output=True)
        consistent_command = time.perf_counter() - t0
        schemes = {}
        for scheme in ("midpoint", "central"):
            other = identify_recordings(paths[:2], paths[2], acceleration=scheme)
            schemes[scheme] = abs(other.result.estimate - other.truth).max()
    print(f"identify_recordings, 2 recordings + 1 to validate (90,000 samples): {library:.2f} s")
    print(f"identify_recordings, 3 recordings: {three:.2f} s")
    print(f"pfollow identify as a user runs it (start-up included): {command:.2f} s (goal 5 s)")
    print(f"identify_recordings(..., consistent=True), 2 + 1 recordings: {consistent:.2f} s")
    print(f"pfollow identify --urdf-out (consistent, URDF written): {consistent_command:.2f} s "
          "(goal 30 s)")  # fmt: skip
    r = report.result
    print(f"condition number {r.condition_number:.4g}; validation relative RMS "
          f"{', '.join(f'{x:.3g}' for x in report.validation)}\n")  # fmt: skip
    print(report.table())
    truth, ols = report.truth, r.estimate
    print(f"\nlargest error against the truth: least squares {abs(ols - truth).max():.4g}, "
          f"consistent {abs(report.consistent_base - truth).max():.4g} (largest true value "
          f"{abs(truth).max():.4g}); the consistent residual is "
          f"{report.consistent.fit_ratio:.4g} x the least squares'")  # fmt: skip
    for scheme, error in schemes.items():
        print(f"the {scheme} scheme instead (half a sample off): largest error {error:.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
