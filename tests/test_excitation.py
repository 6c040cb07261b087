"""The excitation of a run: the regressor along it, the information matrix, PE, directions."""

import numpy as np
import pytest
from conftest import PAPER_CONFIGS, edited_recording, pfollow

from pfollow.exceptions import InvalidParameter
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment, excitation
from pfollow.io.recording import recording_from_result, save_recording
from pfollow.simulation.excitation import parameter_unit

SETS = ["simulation.integrator=euler", "simulation.control=sampled", "simulation.duration=4",
        "output.record_every=10"]  # fmt: skip


def run(name, extra=()):
    path = PAPER_CONFIGS / f"{name}.yaml"
    exp = build_experiment(load_config(path, [*SETS, *extra]), path.parent)
    result = exp.run()
    assert result.status == "complete"
    return exp, recording_from_result(result, exp)


def test_information_matrix_against_a_separate_quadrature():
    """W over the run and over a window equal sums of Y1^T Y1 h with Y1 from the pinocchio
    engine's stages and Pinocchio's regressor, sample by sample."""
    exp, rec = run("linear_two_params")
    ex = excitation(rec, window=1.0, experiment=exp)
    engine = exp.simulator.pinocchio_engine().controller.kinematic
    par = exp.simulator.controller.dynamic.parametrization
    Ys = []
    for t, q, v, s in zip(rec.t, rec.q, rec.v, rec.s, strict=True):
        ref = engine.reference(t, q, v, s)
        Ys.append(par.regressor(q, v, ref.theta_dot_ref, ref.theta_ddot_ref))
    h = np.full(len(rec.t), rec.t[1] - rec.t[0])
    terms = np.array([Y.T @ Y for Y in Ys]) * h[:, None, None]
    scale = np.abs(terms.sum(axis=0)).max()
    np.testing.assert_allclose(ex.information, terms.sum(axis=0), rtol=0, atol=1e-12 * scale)
    i = len(rec.t) - 1
    inside = rec.t > rec.t[i] - 1.0 + 1e-12
    window = terms[inside].sum(axis=0)
    assert ex.lambda_min[i] == pytest.approx(np.linalg.eigvalsh(window)[0], rel=1e-9)
    assert ex.lambda_max[i] == pytest.approx(np.linalg.eigvalsh(window)[-1], rel=1e-9)
    assert np.isnan(ex.lambda_min[0])  # before the first full window
    assert ex.persistently_exciting and ex.level > 0


def test_a_combination_this_motion_does_not_separate_is_unexcited():
    """The RTR's two masses act almost only as their sum (link2.m + link3.m on joint 2; apart
    from it only link3.m, through joint 1's inertia, 0.81 m^2 times it, which this run hardly
    turns; link2.m's joint-1 entry is exactly 0): W is singular to 1e-8 and its least
    excited direction is (1, -1)/sqrt 2; the run is not persistently exciting."""
    exp, rec = run("linear_two_params", [
        "controller.dynamic.parametrization=standard",
        "controller.dynamic.unknown=[link2.m, link3.m]",
        "controller.dynamic.Gamma=1.0", "controller.dynamic.initial_estimates=nominal",
    ])  # fmt: skip
    ex = excitation(rec, window=1.0, experiment=exp)
    assert not ex.persistently_exciting
    assert ex.level >= 0.0 and np.nanmin(ex.lambda_min) >= 0.0  # no -1e-17 of round-off
    (_, direction), *_ = ex.unexcited()
    vec = np.array([direction["link2.m"], direction["link3.m"]])
    np.testing.assert_allclose(np.abs(vec), [2**-0.5] * 2, atol=1e-9)
    assert vec[0] * vec[1] < 0
    assert "NOT" in ex.summary() and "link2.m" in ex.summary()


def test_units():
    assert parameter_unit("link3.I_xx") == "kg m^2" and parameter_unit("a5") == "N m"
    assert parameter_unit("link3.mc_x + 0.5 link2.m") == "kg m"


def test_command_line(tmp_path):
    _, rec = run("linear_one_param")
    path = save_recording(rec, tmp_path / "lin.h5")
    out = pfollow("excitation", path, "--window", "2", "-o", tmp_path / "fig")
    assert out.returncode == 0, out.stderr
    assert "persistently exciting" in out.stdout and "(a5) [N m]" in out.stdout
    assert (tmp_path / "fig" / "excitation.png").stat().st_size > 10_000
    assert (tmp_path / "fig" / "direction.png").exists()
    _, plain = run("non_adaptive")
    none = pfollow("excitation", save_recording(plain, tmp_path / "na.h5"))
    assert none.returncode == 2 and "no unknown parameters" in none.stderr
    assert len(none.stderr.strip().splitlines()) == 1


def test_no_unknowns_is_refused():
    exp, rec = run("non_adaptive")
    with pytest.raises(InvalidParameter, match="no unknown parameters"):
        excitation(rec, experiment=exp)


def test_the_ratio_and_the_top_level_name():
    import pfollow

    exp, rec = run("linear_two_params")
    ex = pfollow.excitation(rec, window=1.0, experiment=exp)
    full = np.isfinite(ex.ratio)
    np.testing.assert_allclose(ex.ratio[full], ex.lambda_min[full] / ex.lambda_max[full])
    assert 0 < ex.ratio[full].min() <= ex.ratio[full].max() <= 1


def test_the_estimates_converge_along_the_excited_directions_only():
    """The RTR's two masses: along their sum (excited) the error falls, along their
    difference (excited 1e-8 times less) it stays where it started."""
    exp, rec = run("linear_two_params", [
        "controller.dynamic.parametrization=standard",
        "controller.dynamic.unknown=[link2.m, link3.m]",
        "controller.dynamic.Gamma=1.0", "controller.dynamic.initial_estimates=[10.0, 12.0]",
    ])  # fmt: skip
    table = excitation(rec, window=1.0, experiment=exp).error_along_directions()
    (lam0, start0, end0), (lam1, start1, end1) = table
    assert lam0 < 1e-8 * lam1
    assert abs(end0 - start0) < 1e-4 * abs(start0)  # the difference: hardly touched
    assert abs(end1) < 0.5 * abs(start1)  # the sum: corrected


def test_excitation_refuses_a_foreign_recording_and_a_file_as_output(tmp_path):
    """A recording whose estimates are not its configuration's unknowns (edited config), and
    -o naming a file: one line each, exit status 2, before any computation."""

    rec = tmp_path / "r.h5"
    done = pfollow("run", PAPER_CONFIGS / "linear_one_param.yaml", "-o", rec, "--quiet",
                   "--set", "simulation.duration=1")  # fmt: skip
    assert done.returncode == 0
    a_file = tmp_path / "file"
    a_file.write_text("")
    out = pfollow("excitation", rec, "-o", a_file)
    assert out.returncode == 2 and "is a file, not a folder" in out.stderr
    with edited_recording(rec) as f:  # the same run, its config now with two unknowns
        import yaml

        key = "config" if "config" in f.attrs else None
        assert key, list(f.attrs)
        config = yaml.safe_load(f.attrs[key])
        config["controller"]["dynamic"]["unknown"] = ["a4", "a5"]
        config["controller"]["dynamic"]["initial_estimates"] = [40.0, 49.05]
        f.attrs[key] = yaml.safe_dump(config)
    out = pfollow("excitation", rec, "-o", tmp_path / "ex")
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and "another configuration" in lines[0], (
        out.stderr
    )
