import contextlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pfollow import Robot

ROOT = Path(__file__).resolve().parents[1]
RTR_URDF = ROOT / "urdf" / "rtr.urdf"


@pytest.fixture(scope="session")
def rtr() -> Robot:
    """The paper's RTR, loaded once."""
    return Robot.from_urdf(RTR_URDF, "tool")


@pytest.fixture(scope="session")
def ur5() -> Robot:
    """example-robot-data's UR5 (6 joints), loaded once."""
    return Robot.from_example("ur5", "tool0")


@pytest.fixture(scope="session")
def scheduler():
    """The address of a local Dask cluster of one worker, one per test process: the tests of
    what a study does (its tables, resuming, its journal) submit to it as to any running
    scheduler (``--scheduler``); the tests of pfollow's own local clusters start theirs."""
    from fuzz_surfaces import study_cluster

    with study_cluster() as address:
        yield address


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


def random_rtr_state(rng, n=3):
    """A configuration away from the RTR's singularity sin(q3) = 0, and a velocity."""
    q = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(-1, 1), rng.uniform(0.3, 2.8)])
    return q, rng.normal(size=n)


PAPER_CONFIGS = ROOT / "configs" / "paper"


def paper_config_dict(name: str = "linear_one_param") -> dict:
    """A paper config as a mapping, with the URDF path made absolute."""
    import yaml

    data = yaml.safe_load((PAPER_CONFIGS / f"{name}.yaml").read_text())
    data["robot"]["urdf"] = str(RTR_URDF)
    return data


def write_config(tmp_path, data: dict, name: str = "exp.yaml"):
    import yaml

    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def pfollow(*args, timeout=120, env: dict | None = None) -> subprocess.CompletedProcess:
    """The command line as a user runs it: a subprocess, its exit status and output;
    ``env`` adds to (or overrides) the environment."""
    return subprocess.run(
        [sys.executable, "-m", "pfollow.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


@contextlib.contextmanager
def edited_recording(path):
    """A recording opened with h5py for an edit made on purpose (a test of what the readers
    check beneath the seal), sealed again when the edit is done
    (:func:`pfollow.io.recording.seal_recording`)."""
    import h5py

    from pfollow.io.recording import seal_recording

    with h5py.File(path, "a") as f:
        yield f
    seal_recording(path)
