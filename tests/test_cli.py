"""The command line: exit codes, located messages, JSON trace valid against its schema."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

from asaf_bdi.cli import main
from asaf_bdi.resources import shipped

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "plans" / "examples" / "elbow_guard.plan"
DATA = REPO / "plans" / "examples" / "online-push-1.csv"
SCHEMA = json.loads(shipped("schema", "trace.schema.json").read_text())


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_check_exits_1_and_lists_located_errors(capsys):
    code, out, _ = run_cli(capsys, "check", Path(__file__).parent / "data" / "mistakes.plan")
    assert code == 1
    assert "mistakes.plan:8:24: error: variable W is not bound here" in out
    assert "error(s)" in out.splitlines()[-1]


def test_check_exits_0_on_shipped_plans(capsys):
    code, out, _ = run_cli(capsys, "check", EXAMPLE)
    assert code == 0 and out.startswith("ok:")


def test_check_with_a_manifest(capsys):
    code, _, _ = run_cli(capsys, "check", REPO / "bench" / "peer.plan")
    assert code == 1
    code, _, _ = run_cli(capsys, "check", "--manifest", REPO / "bench" / "robot.yaml",
                         REPO / "bench" / "peer.plan")
    assert code == 0


def test_fmt_check_and_rewrite(tmp_path, capsys):
    f = tmp_path / "x.plan"
    f.write_text("goal   g;on +joint(N,V,T)=>g;plan g{succeed;}\n")
    assert run_cli(capsys, "fmt", "--check", f)[0] == 1
    assert run_cli(capsys, "fmt", f)[0] == 0
    assert f.read_text() == "goal g;\n\non +joint(N, V, T) => g;\n\nplan g {\n    succeed;\n}\n"
    assert run_cli(capsys, "fmt", "--check", f)[0] == 0
    bad = tmp_path / "bad.plan"
    bad.write_text("goal g\n")
    code, _, err = run_cli(capsys, "fmt", bad)
    assert code == 1 and "bad.plan:1:" in err and bad.read_text() == "goal g\n"


def test_run_prints_outputs_and_summary(capsys):
    code, out, _ = run_cli(capsys, "run", EXAMPLE, "--sensor", "replay", "--data", DATA)
    assert code == 0
    assert "[stop_now] Stop now" in out and out.splitlines()[-1].startswith("done:")


def test_run_json_streams_schema_valid_records(capsys):
    code, out, _ = run_cli(capsys, "run", EXAMPLE, "--data", DATA, "--json", "--seed", "3")
    assert code == 0
    lines = [json.loads(line) for line in out.splitlines()]
    *records, last = lines
    assert records and "summary" in last and last["summary"]["seed"] == 3
    for rec in records:
        jsonschema.validate(rec, SCHEMA)
    assert any(a["name"] == "mind.alert" for r in records for a in r["actions"])


def test_schema_rejects_a_wrong_record():
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"schema": "asaf-bdi.trace/1", "cycle": 0}, SCHEMA)


@pytest.mark.parametrize("content, needle", [
    ("", "the file is empty"),
    ("seq,value_rad\n1,0.1\n", "missing column(s) time_s"),
    ("seq,time_s,value_rad\n1,0.1,abc\n", ":2: value_rad 'abc' is not a number"),
    ("seq,time_s,value_rad\n1,0.1,0.2\n1,0.6,0.3\n", ":3: seq 1 repeats seq 1"),
    ("seq,time_s,value_rad\n2,0.1,0.2\n1,0.6,0.3\n", ":3: seq 1 goes back from seq 2"),
    ("seq,time_s,value_rad\nx,0.1,0.2\n", ":2: seq 'x' is not a whole number"),
])
def test_run_rejects_malformed_csv_with_a_location(tmp_path, capsys, content, needle):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    code, _, err = run_cli(capsys, "run", EXAMPLE, "--data", f)
    assert code == 1 and needle in err and "Traceback" not in err


def test_run_refuses_a_plan_with_errors(capsys):
    code, _, err = run_cli(capsys, "run", Path(__file__).parent / "data" / "mistakes.plan")
    assert code == 1 and "not run" in err


def test_help_teaches(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for word in ("check", "fmt", "run", "examples:", "docs/plan-language.md"):
        assert word in out


def test_actions_lists_the_registry(capsys):
    code, out, _ = run_cli(capsys, "actions")
    assert code == 0 and "mind.alert(level: atom, text: string)" in out
    assert "joint(name, value, time)" in out


def test_actions_show_argument_ranges_and_the_robots_joints(capsys):
    code, out, _ = run_cli(capsys, "actions", "--robot", "nao")
    assert code == 0 and "body.set_stiffness(names: text, stiffness: number 0..1)" in out
    assert "joints of nao (range rad, speed limit rad/s, faulty region):" in out
    assert "  RElbowRoll: 0.0087 .. 1.5621, up to 7.19407 rad/s; faulty region positive: " \
        "low 1.5521, medium 1.5621, high 1.6621" in out


def test_console_script_runs_without_traceback(tmp_path):
    exe = shutil.which("asaf-bdi", path=str(Path(sys.executable).parent))
    assert exe, "the asaf-bdi console script is installed with the package"
    bad = tmp_path / "bad.plan"
    bad.write_text("plan {")
    proc = subprocess.run([exe, "check", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 1 and "bad.plan:1:6: error:" in proc.stdout
    assert "Traceback" not in proc.stderr
