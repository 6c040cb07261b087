"""Progress bars: shown where someone sees them (forced here with set_progress(True), as a
terminal or a notebook would), never otherwise, and a Ctrl-C still keeps what was simulated."""

import casadi as ca
import pytest
from conftest import ROOT, pfollow

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.progress import interactive, progress_bar, set_progress

PAPER = ROOT / "configs" / "paper" / "linear_one_param.yaml"


@pytest.fixture
def shown():
    set_progress(True)
    yield
    set_progress(None)


def _experiment(engine="pinocchio", duration=0.5):
    config = load_config(PAPER, [f"simulation.engine={engine}", f"simulation.duration={duration}"])
    return build_experiment(config, PAPER.parent)


def test_no_bar_where_no_one_sees_it(capsys):
    """Under pytest stderr is no terminal and there is no notebook: no bar, by default."""
    assert not interactive()
    _experiment().run()
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("engine", ["pinocchio", "compiled"])
def test_a_run_shows_the_simulated_time(engine, shown, capsys):
    result = _experiment(engine).run()
    assert result.ok
    err = capsys.readouterr().err
    assert "linear_one_param" in err and "0.5/0.5 s" in err, err


def test_a_compilation_says_what_it_builds(shown, capsys, tmp_path, monkeypatch):
    from pfollow.engines.codegen import build, find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("PFOLLOW_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x")
    build(ca.Function("pfollow_progress_probe", [x], [2 * x]), True)
    assert "compiling pfollow_progress_probe" in capsys.readouterr().err


def test_switched_off(capsys, monkeypatch):
    monkeypatch.setenv("PFOLLOW_PROGRESS", "0")
    set_progress(None)
    with progress_bar(3, "x", "step") as bar:
        assert bar is None
    set_progress(False)
    _experiment().run()
    set_progress(None)
    assert capsys.readouterr().err == ""


def test_quiet_prints_nothing(tmp_path):
    proc = pfollow("run", str(PAPER), "--set", "simulation.duration=0.2", "--quiet",
                   "-o", str(tmp_path / "r.h5"))  # fmt: skip
    assert proc.returncode == 0 and proc.stderr == "" and proc.stdout == ""


def test_a_setting_for_one_block_comes_back(shown):
    """pfollow run --quiet switches bars off for its own command only (a later call in the
    same process, as a notebook makes, shows them again)."""
    from pfollow.progress import progress_setting

    with progress_setting(False):
        assert not interactive()
    assert interactive()
