"""The paper's RTR follows its helix with the adaptive controller (one unknown, a5)."""

from pathlib import Path

import numpy as np

import pfollow as pf

URDF = Path(__file__).resolve().parents[1] / "urdf" / "rtr.urdf"

rtr = pf.Robot.from_urdf(URDF, "tool")
kinematic = pf.KinematicController(rtr, pf.Helix(), pf.Polynomial([0.0, 0.1]), Kp=0.05)
unknown = pf.PaperRTRParameters(rtr, ["a5"])
dynamic = pf.AdaptiveController(unknown, Kd=100.0, Gamma=800.0, initial_estimates=[0.0])
sim = pf.Simulator(pf.Plant(rtr), pf.PathFollowingController(kinematic, dynamic), dt=1e-3)
result = sim.run(q0=[0.0, -0.9, 1.5], duration=20.0)

a5 = unknown.values(rtr)[0]
print(f"status: {result.status} ({result.wall_time:.1f} s wall for 20 s simulated)")
for t in (0.0, 5.0, 10.0, 20.0):
    i = int(np.argmin(np.abs(result.t - t)))
    e_s, e2, e3 = result.e_xi[i]
    print(
        f"t = {t:5.1f} s   e_s = {e_s:+.4f} m   e2 = {e2:+.4f} m   e3 = {e3:+.4f} m   "
        f"a5_hat - a5 = {result.a_hat[i, 0] - a5:+.3f} N m"
    )
