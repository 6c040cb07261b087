"""The cache folder (pfollow/cache.py): atomic writes, least-recently-used pruning to the
bound of $PFOLLOW_CACHE_MB, the temporaries a killed writer leaves, and the variable's
errors; then a real compiled run whose entry was pruned builds again and agrees."""

import hashlib
import os
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_CONFIGS, pfollow

from pfollow.cache import (
    CACHE_SIZE_VARIABLE,
    PRUNE_INTERVAL_S,
    PRUNE_STAMP,
    STALE_TEMPORARY_S,
    cache_dir,
    cache_limit,
    keep_in_cache,
    mark_used,
    prune_cache,
)
from pfollow.exceptions import InvalidParameter, PfollowWarning


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("PFOLLOW_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv(CACHE_SIZE_VARIABLE, raising=False)
    return tmp_path / "cache"


def _file(path, size: int, age: float):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"x" * size)
    then = time.time() - age
    os.utime(path, (then, then))
    return path


def test_the_folder_follows_the_environment(folder):
    assert cache_dir() == folder


def _name(tag: str, digits: int = 32) -> str:
    """A hash-like name, as pfollow names its files."""
    return hashlib.sha256(tag.encode()).hexdigest()[:digits]


def test_pruning_removes_the_least_recently_used_first(folder):
    old = _file(folder / "engines" / f"{_name('old')}.json", 400, age=300)
    middle = _file(folder / f"pfollow_chunk-{_name('b', 20)}.so", 400, age=200)
    new = _file(folder / "time_optimal" / f"{_name('new')}.npz", 400, age=100)
    mark_used(old)  # used just now: the oldest is now ``middle``
    pruned = prune_cache(limit=900)
    assert (old.exists(), middle.exists(), new.exists()) == (True, False, True)
    assert (pruned.removed, pruned.freed, pruned.kept) == (1, 400, 800)
    assert prune_cache(limit=900).removed == 0  # under the bound: nothing more


def test_pruning_keeps_what_was_just_written_and_stale_temporaries_go(folder):
    kept = _file(folder / f"pfollow_a-{_name('a', 20)}.so", 1000, age=1000)
    other = _file(folder / f"pfollow_b-{_name('b', 20)}.so", 10, age=10)
    old = time.time() - STALE_TEMPORARY_S - 60
    stale = _file(folder / "engines" / ".pfollow-k2j4h5g6.json", 5, age=STALE_TEMPORARY_S + 60)
    build = folder / ".pfollow-build-xyz"
    _file(build / "lib.so", 5, age=STALE_TEMPORARY_S + 60)
    os.utime(build, (old, old))
    writing = _file(folder / ".pfollow-a1b2c3d4.so", 5, age=1.0)  # a writer at work
    entry = f"{_name('e', 32)}.json"  # pfollow.files.write_atomically's: .<target>.<8>.part
    part = _file(folder / "engines" / f".{entry}.k2j4_5g6.part", 5, age=STALE_TEMPORARY_S + 60)
    foreign = _file(folder / "engines" / ".notes.txt.k2j4_5g6.part", 5, age=10**6)
    pruned = prune_cache(limit=100, keep=[kept])
    assert kept.exists() and not other.exists()
    assert not stale.exists() and not build.exists() and writing.exists()
    assert not part.exists() and foreign.exists()
    assert pruned.removed == 4


def test_pruning_touches_nothing_but_pfollows_own_files(folder):
    """A cache folder shared with other files (``PFOLLOW_CACHE_DIR=/tmp``) loses none of
    them, however old and whatever the bound."""
    foreign = [
        _file(folder / "notes.txt", 5000, age=10**6),
        _file(folder / "lib.so", 5000, age=10**6),
        _file(folder / ".hidden" / "x.json", 5000, age=10**6),
        _file(folder / "mine" / f"{_name('m')}.json", 5000, age=10**6),
        _file(folder / "engines" / "readme.json", 5000, age=10**6),
    ]
    ours = _file(folder / "engines" / f"{_name('e')}.json", 10, age=10)
    pruned = prune_cache(limit=1)
    assert all(p.exists() for p in foreign) and not ours.exists()
    assert (pruned.removed, pruned.kept) == (1, 0)


def test_a_write_prunes_the_folder_to_its_bound_at_most_every_interval(folder, monkeypatch):
    monkeypatch.setenv(CACHE_SIZE_VARIABLE, "0.001")  # 1000 bytes
    first = _file(folder / "engines" / f"{_name('1')}.json", 600, age=100)
    target = folder / "engines" / f"{_name('2')}.json"
    assert keep_in_cache(target, lambda f: f.write(b"y" * 600)) is True
    assert target.read_bytes() == b"y" * 600 and not first.exists()
    third = folder / "engines" / f"{_name('3')}.json"  # within the interval: nothing pruned
    assert keep_in_cache(third, lambda f: f.write(b"z" * 600)) is True
    assert target.exists() and third.exists()
    stamp = folder / PRUNE_STAMP  # the interval over: the next write prunes again
    then = time.time() - PRUNE_INTERVAL_S - 1
    os.utime(stamp, (then, then))
    fourth = folder / "engines" / f"{_name('4')}.json"
    assert keep_in_cache(fourth, lambda f: f.write(b"w" * 10)) is True
    assert stamp.exists() and fourth.exists()
    assert sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) <= 1000


@pytest.mark.parametrize("value", ["abc", "0", "-5", "nan", "inf", "1e308"])
def test_a_bad_bound_is_an_error_naming_the_variable(folder, monkeypatch, value):
    monkeypatch.setenv(CACHE_SIZE_VARIABLE, value)
    with pytest.raises(InvalidParameter, match=f"{CACHE_SIZE_VARIABLE}: '{value}'") as info:
        cache_limit()
    assert info.value.names == (CACHE_SIZE_VARIABLE,)
    # a write still happens; only the pruning is skipped, with a warning
    with pytest.warns(PfollowWarning, match="not pruned"):
        assert keep_in_cache(folder / "toolchains.json", lambda f: f.write(b"{}")) is True


def test_the_command_line_refuses_a_bad_bound_in_one_line(folder):
    out = pfollow("check", PAPER_CONFIGS / "non_adaptive.yaml", env={CACHE_SIZE_VARIABLE: "lots"})
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"pfollow: error: {CACHE_SIZE_VARIABLE}: 'lots' is not a size in megabytes > 0 "
        "(unset: 2048)"
    ]


def test_a_pruned_engine_builds_again_and_agrees(folder):
    """A real compiled run, its cache pruned to nothing, then run again: traced and built
    anew, the same trajectory to the bit."""
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    config = load_config(
        PAPER_CONFIGS / "linear_one_param.yaml",
        ["simulation.duration=0.5", "simulation.engine=compiled"],
    )

    def run():
        return build_experiment(config, PAPER_CONFIGS).run(progress=None)

    first = run()
    assert any(folder.rglob("*.json"))
    assert prune_cache(limit=1).kept == 0  # everything goes
    second = run()
    assert second.engine.traced  # nothing was left to reuse
    np.testing.assert_array_equal(first.q, second.q)
    np.testing.assert_array_equal(first.u, second.u)


def test_every_writer_names_its_files_as_pruning_knows_them(folder):
    """The names that OWN_FILES recognises are those the writers produce: a VM function of
    the engine cache, a time-optimal profile, a compiled library and the compiler probe (a
    writer renamed without OWN_FILES would leave its files unpruned for ever)."""
    import casadi as ca

    from pfollow.engines.codegen import _write_probes, build
    from pfollow.engines.engine_cache import store_function
    from pfollow.planning.time_optimal import _cache_file

    x = ca.SX.sym("x")
    function = ca.Function("pfollow_cache_test", [x], [2 * x])
    written = [Path(store_function(function)), Path(build(function, True).library)]
    profile = _cache_file(_name("profile"))
    written.append(_file(profile, 10, age=0))
    _write_probes({"a compiler": ["a processor", "its flags"]})  # the -march=native probe
    written.append(folder / "toolchains.json")
    assert all(p.is_file() for p in written), written
    pruned = prune_cache(limit=1)
    assert not any(p.exists() for p in written) and pruned.kept == 0
