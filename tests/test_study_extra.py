"""The study extra: without its packages a plain run, its figures and check work, and a
sweep or a tuning is one line that says what to install. The packages are hidden from the
import system of a real subprocess (a finder ahead of the others refuses them, as for a
package that is not installed)."""

import subprocess
import sys

from conftest import ROOT

from pfollow.study.extra import STUDY_PACKAGES

CONFIG = ROOT / "configs/paper/linear_one_param.yaml"

HIDDEN = """
import sys
class Hide:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {hidden!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, Hide())
from pfollow.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _without(hidden, *args, cwd=None):
    code = HIDDEN.format(hidden=set(hidden))
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)  # fmt: skip


def test_the_core_install_runs_checks_and_plots_without_the_study_extra(tmp_path):
    out = tmp_path / "run.h5"
    done = _without(STUDY_PACKAGES, "run", CONFIG, "--set", "simulation.duration=0.5",
                    "--quiet", "-o", out)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert _without(STUDY_PACKAGES, "plot", out, "-o", tmp_path / "figs").returncode == 0
    assert _without(STUDY_PACKAGES, "check", CONFIG).returncode == 0


def test_a_sweep_or_a_tuning_without_the_extra_is_one_line_naming_it(tmp_path):
    for command, study in (("sweep", "kp_grid.yaml"), ("tune", "ur5_tune.yaml")):
        done = _without({"optuna", "dask"}, command, ROOT / "configs/sweeps" / study,
                        "-o", tmp_path / command)  # fmt: skip
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert "'study' extra" in lines[0] and 'pip install "pfollow[study]"' in lines[0]
        assert "dask" in lines[0] and "optuna" in lines[0]
        assert not (tmp_path / command).exists()  # refused before anything was written
