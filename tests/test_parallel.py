"""Episodes spread over processes or Ray give what the serial run gives, and a sweep
stores one row per episode and resumes where it stopped."""

from __future__ import annotations

import json
import sqlite3

import pytest

from asaf_bdi.cli import main
from asaf_bdi.parallel import Processes, Serial

pytest.importorskip("pybullet")
from asaf_nao import bench  # noqa: E402

VARIES = ("real_time_factor",)  # wall-clock figures: not part of the result


def _rows(text: str) -> list:
    return [{k: v for k, v in json.loads(line).items() if k not in VARIES}
            for line in text.splitlines() if line.startswith("{")]


def test_local_processes_give_the_serial_results():
    serial = bench.faults(episodes=3, model="spd", as_json=True, stream=open("/dev/null", "w"),
                          runner=Serial())
    with Processes(2) as two:
        parallel = bench.faults(episodes=3, model="spd", as_json=True,
                                stream=open("/dev/null", "w"), runner=two)
    assert parallel == serial and len(serial) == 10  # one row per sensor and link fault


def test_bench_safety_on_a_local_ray_gives_the_serial_results(capsys):
    pytest.importorskip("ray")
    argv = ["bench", "safety", "--episodes", "2", "--model", "spd", "--profile",
            "protective", "--margins", "0.0", "--json"]
    assert main(argv) == 0
    serial = _rows(capsys.readouterr().out)
    assert main(argv + ["--ray"]) == 0
    on_ray = _rows(capsys.readouterr().out)
    assert on_ray == serial and len(serial) == 6  # control and mind per sampling, 2 curve points
    assert main(argv + ["--workers", "2"]) == 0
    assert _rows(capsys.readouterr().out) == serial


SWEEP = """\
name: tiny
seed: 4
episodes: 2
scenarios: [hand-push, rest]
grid:
  model: [spd]
  push_speed_m_s: [0.1, 0.3]
"""


def test_a_sweep_stores_every_episode_and_resumes(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(SWEEP)
    db = tmp_path / "s.sqlite"
    out = tmp_path / "out"
    argv = ["sweep", str(config), "--db", str(db), "--out", str(out)]
    assert main(argv + ["--workers", "2"]) == 0
    first = capsys.readouterr().out
    assert "2 grid point(s) x 2 scenario(s) x 2 seed(s) = 8 episodes" in first
    assert "ran 8 episode(s)" in first
    con = sqlite3.connect(db)
    stored = con.execute("SELECT point, scenario, seed, summary FROM sweep_episodes "
                         "ORDER BY point, scenario, seed").fetchall()
    assert [(p, s, seed) for p, s, seed, _ in stored] == [
        (p, s, seed) for p in (0, 1) for s in ("hand-push", "rest") for seed in (4, 5)]
    # a sweep cut short: two episodes lost; the next run runs those two only, the same
    con.execute("DELETE FROM sweep_episodes WHERE point = 1 AND scenario = 'hand-push'")
    con.commit()
    assert main(argv) == 0
    again = capsys.readouterr().out
    assert "ran 2 episode(s)" in again and "6 were stored already" in again
    redone = con.execute("SELECT point, scenario, seed, summary FROM sweep_episodes "
                         "ORDER BY point, scenario, seed").fetchall()

    def strip(rows):
        return [(p, s, seed, {k: v for k, v in json.loads(j).items()
                              if k not in ("wall_time_s", "real_time_factor", "run_id")})
                for p, s, seed, j in rows]
    assert strip(redone) == strip(stored)
    summary = json.loads((out / "summary.json").read_text())
    assert [r["push_speed_m_s"] for r in summary] == [0.1, 0.3]
    assert all(r["pushes"] == 2 and r["rests"] == 2 for r in summary)
    assert (out / "sweep.png").stat().st_size > 0 and (out / "summary.md").exists()


@pytest.mark.parametrize("text,where,what", [
    ("name: x\ngrid:\n  speed: [1]\n", "3:3", "unknown parameter 'speed'"),
    ("name: x\ngrid:\n  model: [spd, snn]\n", "3:16", "model must be spd or pain_matrix"),
    ("name: x\nepisodes: 0\n", "2:11", "episodes must be a whole number >= 1"),
    ("name: x\nscenarios: [push]\n", "2:13", "unknown scenario 'push'"),
    ("grid: {}\n", "1:1", "name: the sweep's name is required"),
    ("name: [x\n", "2:1", "not valid YAML"),
])
def test_a_bad_sweep_configuration_is_a_located_error(tmp_path, capsys, text, where, what):
    config = tmp_path / "bad.yaml"
    config.write_text(text)
    assert main(["sweep", str(config), "--db", str(tmp_path / "s.sqlite")]) == 1
    err = capsys.readouterr().err
    assert f"{config}:{where}: " in err and what in err, err


def test_the_runner_options_say_what_they_cannot_do(capsys, monkeypatch):
    assert main(["bench", "naoqi", "--workers", "2"]) == 1
    assert "--workers and --ray belong to" in capsys.readouterr().err
    import builtins
    real = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_ray)
    assert main(["bench", "faults", "--episodes", "1", "--ray"]) == 1
    assert "pip install -e '.[cluster]' in the asaf-bdi clone" in capsys.readouterr().err
