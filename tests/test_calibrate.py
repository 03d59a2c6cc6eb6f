"""Self-generated faulty regions (asaf_bdi/calibrate.py; Sec. 3.3, 3.4.2): the robot
sweeps a joint past its range and reads its regions from where it stops following;
`run --thresholds self` and `bench safety --thresholds` use them."""

from __future__ import annotations

import json

import pytest

from asaf_bdi.calibrate import CalibrationError, calibrate, region_of
from asaf_bdi.database import Database
from asaf_bdi.plugins import episode
from asaf_bdi.plugins.protocol import Sweep
from conftest import cli

Q = 0.0015


def synthetic(limit: float, soft: float, lag: float = 0.02, end: str = "upper",
              start: float = 0.5, n: int = 400) -> Sweep:
    """A joint that trails its command by ``lag``, begins to resist ``soft`` rad before
    ``limit`` (its lag growing) and stops there; quantised to Q."""
    d = 1.0 if end == "upper" else -1.0
    stop = d * limit
    commands, angles = [], []
    for i in range(n):
        c = d * start + d * (abs(stop - d * start) + 0.15) * (i + 1) / n
        free = c - d * lag
        x = free
        if d * free > limit - soft:  # resisting: it goes half as fast, up to its stop
            over = d * free - (limit - soft)
            x = d * min(limit, limit - soft + over / 2)
        commands.append(c)
        angles.append(round(x / Q) * Q)
    declared = (-limit, limit) if end == "lower" else (0.0, limit)
    return Sweep("j", end, tuple(commands), tuple(angles), Q, declared)


def test_a_sweep_gives_low_where_the_joint_resists_medium_at_its_limit_high_beyond():
    r = region_of(synthetic(1.5, soft=0.05))
    assert r["side"] == "positive"
    assert r["medium"] == pytest.approx(1.5, abs=Q)
    assert 1.45 - Q <= r["low"] < 1.5 - 2 * Q + 1e-9  # within the resisting part
    assert r["high"] == pytest.approx(2 * r["medium"] - r["low"])
    assert r["evidence"]["free_lag_rad"] == pytest.approx(0.02, abs=Q)


def test_a_lower_end_gives_a_negative_region_and_a_hard_stop_a_narrow_one():
    r = region_of(synthetic(1.2, soft=1e-6, end="lower", start=0.0))
    assert r["side"] == "negative"
    assert r["medium"] == pytest.approx(-1.2, abs=Q)
    assert r["low"] == pytest.approx(r["medium"] + 2 * Q, abs=1e-6)  # two quanta inside
    assert r["high"] < r["medium"] < r["low"] < 0


def test_a_joint_that_never_stops_or_a_short_sweep_is_refused():
    free = Sweep("j", "upper", tuple(i * 0.01 for i in range(200)),
                 tuple(i * 0.01 - 0.02 for i in range(200)), Q, (0.0, 1.0))
    with pytest.raises(CalibrationError, match="no limit showed"):
        region_of(free)
    with pytest.raises(CalibrationError, match="at least 20"):
        region_of(Sweep("j", "upper", (0.1,) * 5, (0.1,) * 5, Q, (0.0, 1.0)))


def test_the_nao_finds_its_elbow_limit_and_says_why_its_lower_end_has_no_region():
    result = calibrate("nao")
    (elbow,) = result["regions"]["RElbowRoll"]
    # medium: NAO V3.2's RElbowRoll limit (the expert's medium), to the encoder's quantum
    assert elbow["medium"] == pytest.approx(1.5621, abs=2 * 2 * 3.1416 / 4096)
    assert 1.50 < elbow["low"] < elbow["medium"] < elbow["high"]
    assert [(s["joint"], s["end"]) for s in result["skipped"]] == [("RElbowRoll", "lower")]
    assert result["provenance"]["method"] == "sweep"
    assert calibrate("nao")["regions"] == result["regions"]  # the same sweep, the same regions


def test_the_panda_calibrates_through_the_same_protocol():
    result = calibrate("panda", ["panda_joint4"])
    (elbow,) = result["regions"]["panda_joint4"]
    assert elbow["side"] == "negative" and elbow["medium"] == pytest.approx(-3.1416, abs=0.002)


def test_calibrate_stores_the_regions_and_run_thresholds_self_judges_by_them(capsys,
                                                                            tmp_path):
    db = tmp_path / "c.sqlite"
    code, out, _ = cli(capsys, "calibrate", "--db", db)
    assert code == 0
    assert "RElbowRoll       positive" in out and "1.5521, 1.5621, 1.6621" in out
    stored = Database(db).calibration("thresholds:nao")
    assert stored["regions"]["RElbowRoll"][0]["medium"] > 1.56
    # a region far inside the range, stored as if the robot had found it: the mind
    # judged by it stops the push earlier than with the expert's
    Database(db).store_calibration("thresholds:nao", {"robot": "nao", "regions": {
        "RElbowRoll": [{"side": "positive", "low": 1.0, "medium": 1.1, "high": 1.2}]},
        "skipped": [], "provenance": {"method": "test"}})
    runs = {}
    for which in ("expert", "self"):
        code, out, _ = cli(capsys, "run", "--thresholds", which, "--db", db, "--json",
                           "--out", tmp_path / which)
        assert code == 0
        runs[which] = json.loads(out.splitlines()[-1])
    assert runs["self"]["stop_s"] < runs["expert"]["stop_s"]
    assert runs["self"]["peak_elbow_rad"] < runs["expert"]["peak_elbow_rad"]


def test_thresholds_self_without_a_calibration_is_a_clear_error(capsys, tmp_path):
    code, _, err = cli(capsys, "bench", "safety", "--thresholds", "self", "--db",
                       tmp_path / "none.sqlite")
    assert code != 0 and "no database" in err and "asaf-bdi calibrate" in err
    assert not (tmp_path / "none.sqlite").exists()
    code, _, err = cli(capsys, "run", "--thresholds", "self", "--db", tmp_path / "empty.sqlite")
    assert code != 0 and "holds no faulty regions the nao robot found itself" in err
    assert "Traceback" not in err


def test_bench_safety_puts_a_row_of_each_threshold_in_one_table(capsys, tmp_path):
    db = tmp_path / "c.sqlite"
    assert cli(capsys, "calibrate", "--db", db)[0] == 0
    code, out, _ = cli(capsys, "bench", "safety", "--thresholds", "both", "--db", db,
                       "--episodes", "2", "--profile", "protective", "--model", "spd",
                       "--period", "0.01", "--margins", "none")
    assert code == 0
    rows = [line for line in out.splitlines() if line.startswith("| 0.01 s")]
    assert [r.split(" | ")[3] for r in rows] == ["-", "expert", "self"]


def test_a_given_region_replaces_the_experts_in_the_episodes_mind():
    given = {"RElbowRoll": [("positive", 1.0, 1.1, 1.2)]}
    out = episode.simulate("nao", "hand-push", 0, regions=given)
    expert = episode.simulate("nao", "hand-push", 0)
    assert out.summary["stop_s"] < expert.summary["stop_s"]
    # the entry is still measured against the robot's expert region
    assert out.summary["faulty_region_low_rad"] == expert.summary["faulty_region_low_rad"]
