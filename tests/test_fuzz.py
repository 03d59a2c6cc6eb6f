"""The fuzzing harness (bench/fuzz.py) in brief: a seeded quick run finds no crash, hang
or non-idempotent format, and every input kept in tests/fuzz/regressions/ (the inputs
that once crashed or hung asaf-bdi) goes through its front door without one. The long
run is `make fuzz`."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("fuzz", REPO / "bench" / "fuzz.py")
fuzz = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fuzz)

KEPT = sorted((REPO / "tests" / "fuzz" / "regressions").iterdir())


def test_a_quick_seeded_run_finds_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(fuzz, "REGRESSIONS", tmp_path / "found")
    report = fuzz.fuzz(400, seed=0)
    assert (report["crashes"], report["hangs"], report["non_idempotent_formats"]) == (0, 0, 0)
    assert not (tmp_path / "found").exists()


@pytest.mark.parametrize("path", KEPT, ids=lambda p: p.name)
def test_every_kept_input_is_handled(path, tmp_path, monkeypatch):
    monkeypatch.setattr(fuzz, "REGRESSIONS", tmp_path / "found")
    harness = fuzz.Harness(timeout=5.0)
    kind = path.name.split("-", 1)[0]
    harness.run(kind, path.read_bytes(), 0)
    assert harness.crashes == [] and harness.hangs == [] and harness.unstable == []


def test_the_harness_catches_a_crash(tmp_path, monkeypatch):
    monkeypatch.setattr(fuzz, "REGRESSIONS", tmp_path / "found")
    harness = fuzz.Harness()
    monkeypatch.setattr(harness, "_csv", lambda data, n: 1 / 0)
    harness.run("csv", b"seq\n", 0)
    assert len(harness.crashes) == 1 and len(list((tmp_path / "found").iterdir())) == 1


def test_a_hang_is_cpu_time_past_the_timeout_or_a_long_block(tmp_path, monkeypatch):
    import time
    monkeypatch.setattr(fuzz, "REGRESSIONS", tmp_path / "found")
    monkeypatch.setattr(fuzz, "WALL_FACTOR", 3)
    harness = fuzz.Harness(timeout=0.2)

    def spin(data, n):
        while True:
            pass
    harness._plan = spin
    harness.run("plan", b"spin", 0)
    harness._plan = lambda data, n: time.sleep(5)  # blocked: no CPU used
    t0 = time.perf_counter()
    harness.run("plan", b"block", 1)
    assert time.perf_counter() - t0 < 1.5
    harness._plan = lambda data, n: time.sleep(0.3)  # slower than the timeout, but idle
    harness.run("plan", b"idle", 2)
    assert [why for _, _, why in harness.hangs] == [
        "longer than 0.2 s of CPU time (or 0.6 s blocked)"] * 2
