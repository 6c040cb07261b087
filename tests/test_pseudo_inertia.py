"""Pseudo-inertia, physical consistency and the log-Cholesky parameters."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT, edited_recording

from pfollow.exceptions import InvalidParameter
from pfollow.io.config import load_config
from pfollow.io.display import summary_lines
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import (
    RecordingError,
    load_recording,
    recording_from_result,
    save_recording,
)
from pfollow.model.pseudo_inertia import (
    consistency_margin,
    log_cholesky_from_standard,
    margin_summary,
    pseudo_inertia,
    standard_from_log_cholesky,
)

EXAMPLES = ROOT / "configs" / "examples"


def random_body(rng) -> np.ndarray:
    """The standard parameters of a random solid box (consistent by construction)."""
    m = rng.uniform(0.1, 10)
    sides = rng.uniform(0.05, 1.0, 3)
    inertia_c = m / 12 * np.diag([sides[1] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[2] ** 2,
                                  sides[0] ** 2 + sides[1] ** 2])  # fmt: skip
    R = pin.exp3(rng.normal(size=3))
    return pin.Inertia(m, rng.normal(size=3) * 0.3, R @ inertia_c @ R.T).toDynamicParameters()


def test_pseudo_inertia_is_the_second_moment_of_point_masses(rng):
    """J = sum m_i [x_i; 1][x_i; 1]^T for a cloud of point masses, built independently."""
    points, masses = rng.normal(size=(7, 3)), rng.uniform(0.1, 2, 7)
    pairs = list(zip(masses, points, strict=True))
    inertia = sum(m * (x @ x * np.eye(3) - np.outer(x, x)) for m, x in pairs)
    h = (masses[:, None] * points).sum(axis=0)
    p = np.array([masses.sum(), *h, inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2],
                  inertia[1, 2], inertia[2, 2]])  # fmt: skip
    expected = sum(m * np.outer([*x, 1.0], [*x, 1.0]) for m, x in pairs)
    np.testing.assert_allclose(pseudo_inertia(p), expected, atol=1e-12)
    assert consistency_margin(p) > 0


def test_an_impossible_body_is_inconsistent(rng):
    p = random_body(rng)
    p[4] = -abs(p[4]) - 1.0  # I_xx < 0: no mass distribution has it
    assert consistency_margin(p) < 0
    q = random_body(rng)
    q[0] = -1.0  # negative mass
    assert consistency_margin(q) < 0


@pytest.mark.parametrize("seed", range(4))
def test_margin_summary_is_every_row_computed(seed):
    """The summary from references every 32 rows and Weyl's bound: the same rows below each
    threshold, the same lowest value (to the bit) at the same first row as lambda_min of
    every row, on random walks of estimates that leave consistency and come back, with
    jumps, ties (repeated rows) and thresholds at the values themselves."""
    rng = np.random.default_rng(seed)
    p0 = random_body(rng)
    scale = 0.05 * np.abs(p0) + 1e-3 * np.abs(p0).max()
    steps = rng.normal(size=(3000, 10)) * scale
    steps[rng.integers(0, 3000, 5)] *= 30  # jumps
    p = np.empty((3000, 10))
    p[0] = p0
    for k in range(1, 3000):  # drawn back to the body: in and out of consistency
        p[k] = p[k - 1] + 0.02 * (p0 - p[k - 1]) + steps[k]
    p[1000:1100] = p[999]  # a stretch of equal rows
    margins = consistency_margin(p)
    assert (margins < 0).any() and (margins > 0).any()
    for threshold in (-1e-12, 0.0, float(np.median(margins)), float(margins.min()),
                      float(margins.max()) + 1.0, float(margins[1050])):  # fmt: skip
        summary = margin_summary(p, threshold)
        np.testing.assert_array_equal(summary.below, margins < threshold)
        assert summary.lowest == margins.min() and summary.lowest_row == int(np.argmin(margins))
    one = margin_summary(p[:1], 0.0)
    assert (one.lowest, one.lowest_row) == (float(margins[0]), 0)


def test_log_cholesky_round_trip_and_every_theta_is_a_body(rng):
    for _ in range(20):
        p = random_body(rng)
        theta = log_cholesky_from_standard(p)
        np.testing.assert_allclose(standard_from_log_cholesky(theta), p, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(log_cholesky_from_standard(standard_from_log_cholesky(theta)),
                                   theta, atol=1e-10)  # fmt: skip
        anything = rng.normal(size=10) * 2
        assert consistency_margin(standard_from_log_cholesky(anything)) > 0


def test_symbolic_and_numeric_maps_agree(rng):
    theta = ca.SX.sym("theta", 10)
    f = ca.Function("f", [theta], [standard_from_log_cholesky(theta)])
    x = rng.normal(size=10)
    np.testing.assert_allclose(np.asarray(f(x)).ravel(), standard_from_log_cholesky(x),
                               rtol=1e-14)  # fmt: skip


def test_a_rod_has_no_log_cholesky_parameters():
    rod = np.array([20.0, 10.0, 0, 0, 0, 0, 1.35, 0, 0, 1.35])  # mass on a line: J singular
    with pytest.raises(InvalidParameter, match="rod: its pseudo-inertia is not positive"):
        log_cholesky_from_standard(rod, "rod")


def run(name, duration=2.0):
    path = EXAMPLES / f"{name}.yaml"
    exp = build_experiment(load_config(path, [f"simulation.duration={duration}"]), path.parent)
    result = exp.run()
    assert result.status == "complete"
    return exp, result


def test_the_report_sees_the_standard_estimate_leave_and_log_cholesky_stay(tmp_path):
    """On the UR5 payload example the standard estimate stops being a body within 0.2 s;
    the log-Cholesky twin's never does; the lowest margin lambda_min(J) and its time are the
    minimum of an independent computation; the report travels in the recording."""
    exp, res = run("ur5_payload")
    rec = recording_from_result(res, exp)
    ((first, total, lowest, lowest_at),) = rec.consistency.values()
    assert 0 < first < 0.2 and total > 1.5
    i = exp.model.parameter_names.index("forearm_link.m")
    margins = np.array([consistency_margin(exp.parametrization.standard_estimate(a)[i : i + 10])
                        for a in res.a_hat])  # fmt: skip
    assert min(margins) < -0.05  # an independent look at the same thing
    assert lowest == pytest.approx(margins.min(), rel=1e-9)
    assert lowest_at == res.t[np.argmin(margins)]
    twin_exp, twin = run("ur5_payload_consistent")
    report = twin_exp.parametrization.consistency(twin.t, twin.a_hat)
    assert list(report) == ["forearm_link"] and report["forearm_link"].total == 0.0
    assert np.isnan(report["forearm_link"].first)  # never inconsistent
    assert report["forearm_link"].lowest > 0
    path = save_recording(rec, tmp_path / "r.h5")
    np.testing.assert_allclose(load_recording(path).consistency["forearm_link"],
                               (first, total, lowest, lowest_at))  # fmt: skip
    assert "lowest lambda_min(J)" in "\n".join(summary_lines(rec))


def test_a_damaged_consistency_attribute_is_refused(tmp_path):
    exp, res = run("ur5_payload", 0.1)
    path = save_recording(recording_from_result(res, exp), tmp_path / "r.h5")
    with edited_recording(path) as f:
        f.attrs["estimate_consistency"] = "[1, 2"
    with pytest.raises(RecordingError, match="estimate_consistency"):
        load_recording(path)


def test_a_rod_in_a_config_is_one_line_naming_the_key():
    from conftest import PAPER_CONFIGS, pfollow

    out = pfollow("check", PAPER_CONFIGS / "linear_one_param.yaml",
                  "--set", "controller.dynamic.parametrization=log_cholesky",
                  "--set", "controller.dynamic.unknown=[link3]",
                  "--set", "controller.dynamic.initial_estimates=nominal")  # fmt: skip
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "controller.dynamic.unknown: body 'link3' of rtr" in out.stderr
