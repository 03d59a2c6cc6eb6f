"""The mind over NAOqi: `asaf-bdi sim serve` in another process, the NAOqi backend in this
one, libqi between them over TCP on 127.0.0.1. No mock in the path."""

from __future__ import annotations

import json
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time

import pytest

qi = pytest.importorskip("qi")
pytest.importorskip("pybullet")

from asaf_bdi.cli import main  # noqa: E402
from asaf_nao.naoqi_server import Served  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server():
    started = []

    def start(*args, port: int = 0):
        s = Served(*args, port=port)
        started.append(s)
        return s
    yield start
    for s in started:
        s.stop()


def _summary(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def test_a_plain_qi_script_reads_the_elbow_and_stiffens_the_arm(server):
    """The ten lines of docs/naoqi.md, as they stand there."""
    url = server().url
    session = qi.Session()
    session.connect(url)
    motion = session.service("ALMotion")
    elbow = motion.getAngles(["RElbowRoll"], True)[0]
    motion.setStiffnesses("RArm", 1.0)
    print(f"elbow {elbow:.4f} rad, stiffness", motion.getStiffnesses("RArm"))
    assert 0.6 < elbow < 0.8 and motion.getStiffnesses("RArm") == [1.0] * 5
    memory = session.service("ALMemory")
    assert memory.getData("Device/SubDeviceList/RElbowRoll/Position/Sensor/Value") == \
        pytest.approx(elbow, abs=0.01)
    with pytest.raises(RuntimeError):
        memory.getData("Device/SubDeviceList/RBicep/Position/Sensor/Value")
    with pytest.raises(AttributeError):
        motion.wakeUpAndDance()
    session.close()


def test_over_naoqi_the_mind_keeps_the_elbow_out_and_without_it_the_elbow_enters(
        server, capsys):
    url = server().url
    code = main(["run", "--robot-url", url, "--no-db", "--json"])
    s = _summary(capsys.readouterr().out)
    assert code == 0 and s["mind"] and s["stop_s"] is not None
    assert s["entered_faulty_region"] is False and s["peak_elbow_rad"] < 1.5521
    # the schedule keeps time: a slot a loaded machine missed is skipped, not run late, so
    # the slots read and skipped span the run (how many are skipped is bench naoqi's figure)
    slots = s["readings"] + s["skipped_samples"]
    assert abs(slots * s["sampling_s"] - s["sim_time_s"]) <= 2 * s["sampling_s"]
    url = server().url  # the same push, nobody minding the arm
    code = main(["run", "--robot-url", url, "--no-mind", "--no-db", "--json"])
    s = _summary(capsys.readouterr().out)
    assert code == 0 and s["entered_faulty_region"] is True


def test_the_header_names_the_plan_and_a_finished_scenario_is_not_run_again(
        server, capsys, tmp_path):
    from conftest import write
    plan = write(tmp_path, "mine.plan", 'include "asaf:protective_spd.plan";\n')
    url = server("--scenario", "rest").url
    code = main(["run", "--robot-url", url, "--no-db", str(plan)])
    out = capsys.readouterr().out
    assert code == 0 and f"profile custom ({plan}), model spd" in out.splitlines()[0]
    code = main(["run", "--robot-url", url, "--no-db"])
    captured = capsys.readouterr()
    assert code == 1 and captured.out == ""
    assert (f"the virtual NAO at {url} has finished its scenario (rest, seed 0; it plays it "
            "once): start `asaf-bdi sim serve` again for another run") in captured.err


def test_a_stiff_arm_is_refused_on_connect_and_the_run_leaves_the_arm_as_it_found_it(
        server, capsys):
    url = server().url
    session = qi.Session()
    session.connect(url)
    motion = session.service("ALMotion")
    motion.setStiffnesses("RArm", 1.0)
    code = main(["run", "--robot-url", url, "--no-db"])
    err = capsys.readouterr().err
    assert code == 1 and "the arm is held stiff (RElbowRoll stiffness 1.00)" in err
    motion.setStiffnesses("RArm", 0.15)
    assert main(["run", "--robot-url", url, "--no-db", "--duration", "3"]) == 0
    assert motion.getStiffnesses("RArm") == [0.15] * 5  # stiffened by the mind, then given back
    session.close()


def test_nobody_at_the_url_is_a_message(capsys):
    code = main(["run", "--robot-url", f"tcp://127.0.0.1:{_free_port()}", "--no-db"])
    assert code == 1 and "cannot reach a NAO at tcp://127.0.0.1:" in capsys.readouterr().err


def test_a_lost_link_is_a_sensor_fault_and_the_run_goes_on_when_it_is_back(server, tmp_path):
    """The server is killed mid-run: the mind gets missing readings (SMP 3.1, then 3.2),
    the database keeps every reading, and the run goes on once a server is back."""
    from asaf_bdi.database import Database
    from asaf_bdi.plugins.episode import remote
    port = _free_port()
    first = server("--scenario", "rest", port=port)
    db = Database(tmp_path / "link.sqlite")
    box: dict = {}
    said: list = []

    def client():
        # 10 s: reconnection waits back off up to 2 s (naoqi.BACKOFF_S), and a loaded
        # machine can take seconds to start the second server; 5 s flaked under CI.
        box["out"] = remote("nao", first.url, duration_s=10.0, db=db, say=said.append)
    t = threading.Thread(target=client)
    t.start()
    time.sleep(1.5)
    first.kill()
    time.sleep(1.0)
    server("--scenario", "rest", "--start-now", port=port)
    t.join(30)
    s = box["out"].summary
    assert s["outage_readings"] >= 50  # a second or more without the robot
    kinds = [what for _, what, _ in s["link_events"]]
    assert kinds[:2] == ["lost", "back"]
    assert any("was lost" in line for line in said) and any("was back" in line for line in said)
    recs = box["out"].records
    diagnoses = {r.get("diagnosis") for r in recs if r["belief"] == "special"}
    assert {"temporary", "damaged"} <= diagnoses  # SMP 3.1, then 3.2 while it stays down
    assert recs[-1]["belief"] == "current"  # readings again after the link came back
    db.close()
    con = sqlite3.connect(tmp_path / "link.sqlite")
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    stored = con.execute("SELECT count(*) FROM beliefs").fetchone()[0]
    assert stored == len(recs)  # every reading that arrived, and every missing one
    # a joint the mind cannot see stops the interaction (plans/sensor_guard.plan)
    assert s["stop_s"] is not None
    assert con.execute("SELECT status FROM runs").fetchone()[0] == "halted"


def _client(url: str, out) -> subprocess.Popen:
    """``asaf-bdi run --json`` on ``url``, its lines into the file ``out`` (a pipe nobody
    reads while the test stops the robot would fill and block the run)."""
    return subprocess.Popen([sys.executable, "-m", "asaf_bdi.cli", "run", "--no-db", "--json",
                             "--robot-url", url], stdout=out, stderr=subprocess.PIPE, text=True)


def test_a_virtual_nao_frozen_for_a_second_as_the_push_begins_keeps_its_elbow_out(server,
                                                                                  tmp_path):
    """The safety finding: the virtual NAO's process stopped (SIGSTOP) at 1.3 s of its
    scenario and resumed (SIGCONT) 1 s later. The stiffening decided while the link is
    down fails; the mind stiffens again once it is back, and the elbow stays out."""
    import os
    nao = server()
    lines = open(tmp_path / "run.jsonl", "w+")
    client = _client(nao.url, lines)
    session = qi.Session()
    session.connect(nao.url)
    scenario = session.service("ASAFScenario")
    deadline = time.monotonic() + 30
    while (not scenario.status()["started"] or scenario.status()["time_s"] < 1.3) and \
            time.monotonic() < deadline:
        time.sleep(0.002)
    session.close()
    os.kill(nao.proc.pid, signal.SIGSTOP)
    time.sleep(1.0)
    os.kill(nao.proc.pid, signal.SIGCONT)
    _, err = client.communicate(timeout=60)
    lines.seek(0)
    s = _summary(lines.read())
    kinds = [what for _, what, _ in s["link_events"]]
    assert kinds[:2] == ["lost", "back"], err
    assert s["stiffened_s"] is not None and s["stiffened_s"] >= s["link_events"][1][0]
    assert s["entered_faulty_region"] is False, s["peak_elbow_rad"]


@pytest.mark.parametrize("kind", ["drop", "reboot"])
def test_a_virtual_nao_that_drops_its_link_as_the_push_begins_keeps_its_elbow_out(
        server, tmp_path, kind):
    nao = server("--link-fault", kind, "--link-fault-at", "1.3", "--link-fault-for", "1.0")
    lines = open(tmp_path / "run.jsonl", "w+")
    _, err = _client(nao.url, lines).communicate(timeout=60)
    lines.seek(0)
    s = _summary(lines.read())
    assert [what for _, what, _ in s["link_events"]][:2] == ["lost", "back"], err
    assert s["stop_s"] is not None and s["stiffened_s"] is not None
    assert s["entered_faulty_region"] is False, s["peak_elbow_rad"]


def test_a_run_without_a_duration_ends_when_the_robot_is_gone(server):
    """The robot dies mid-run: the run ends once it has not answered for gone_after_s,
    says so, and says that the robot's last status is from before it went."""
    from asaf_bdi.plugins.episode import remote
    nao = server("--scenario", "rest", "--start-now")
    box: dict = {}
    said: list = []
    t = threading.Thread(target=lambda: box.setdefault("out", remote(
        "nao", nao.url, say=said.append, gone_after_s=1.0)))
    t.start()
    time.sleep(1.5)
    nao.kill()
    t.join(30)
    assert not t.is_alive(), "the run went on after the robot was gone"
    s = box["out"].summary
    assert s["robot_gone_s"] is not None and s["robot_status_at_s"] <= s["robot_gone_s"]
    assert any("the robot has not answered for 1 s" in line for line in said)


def test_bench_naoqi_reports_round_trips_and_the_sampling_schedule(tmp_path, capsys):
    code = main(["bench", "naoqi", "--seconds", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0 and "ALMotion.getAngles round trip" in out
    report = json.loads((tmp_path / "naoqi.json").read_text())
    assert report["sampler"]["slots"] == 100 and report["with_mind"]["readings"] > 0
    assert report["schedule"]["slots"] == 100 and "this machine's baseline" in out
    for call in ("getAngles", "setStiffnesses"):
        assert 0 < report["round_trips"][call]["median_ms"] <= report["round_trips"][call]["p99_ms"]


def test_sigterm_mid_run_gives_the_arm_back_its_stiffness(server):
    url = server().url
    session = qi.Session()
    session.connect(url)
    motion, scenario = session.service("ALMotion"), session.service("ASAFScenario")
    before = motion.getStiffnesses("RArm")
    client = subprocess.Popen([sys.executable, "-m", "asaf_bdi.cli", "run", "--robot-url", url,
                               "--no-db"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True)
    deadline = time.monotonic() + 20
    while scenario.status()["stiffened_s"] is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert max(motion.getStiffnesses("RArm")) == 1.0  # the mind is holding the arm
    client.send_signal(signal.SIGTERM)
    out, _ = client.communicate(timeout=20)
    assert "stiffness is back to what it was on connect" in out
    assert motion.getStiffnesses("RArm") == before
    session.close()


def test_the_empathy_scene_serves_two_naos_and_the_observers_camera():
    """`sim serve --robots 2`: the Observer's ALVideoDevice sends frames in NAOqi's image
    array, in which the Mediator's red marker is found; a resolution the camera does not
    give is refused."""
    import numpy as np
    from asaf_nao import load_config
    from asaf_nao.perception import find_marker
    with Served("--robots", "2") as pair:
        mediator_url, observer_url = pair.mediator_url, pair.observer_url
        session = qi.Session()
        session.connect(observer_url)
        video = session.service("ALVideoDevice")
        handle = video.subscribeCamera("test", 0, 1, 11, 30)  # kQVGA, kRGBColorSpace
        image = video.getImageRemote(handle)
        width, height, layers, space = image[:4]
        assert (width, height, layers, space) == (320, 240, 3, 11)
        rgb = np.frombuffer(bytes(image[6]), dtype=np.uint8).reshape(height, width, 3)
        assert find_marker(rgb, load_config()["empathy"]["marker_rule"]) is not None
        assert video.unsubscribe(handle)
        with pytest.raises(RuntimeError):
            video.subscribeCamera("test", 0, 2, 11, 30)  # VGA: not this camera
        mediator = qi.Session()
        mediator.connect(mediator_url)
        assert mediator.service("ALMotion").getStiffnesses("RShoulderPitch") == [0.6]
        session.close()
        mediator.close()


def test_the_empathy_scenario_over_naoqi_stops_before_the_mediator_is_hurt(capsys):
    """Two virtual NAOs in one world; the minds here: the Observer calibrates its camera
    over NAOqi, watches through ALVideoDevice, decides Stop Now before the Mediator's
    shoulder enters its faulty region, says so aloud (the person lets go) and tells the
    Mediator, which stiffens its arm through its own ALMotion."""
    with Served("--robots", "2", "--direction", "down", "--seed", "1") as pair:
        code = main(["run", "--scenario", "empathy", "--direction", "down", "--seed", "1",
                     "--robot-url", pair.mediator_url, "--observer-url", pair.observer_url,
                     "--json"])
        s = _summary(capsys.readouterr().out)
    assert code == 0 and s["over"] == "naoqi"
    assert s["calibration_rms_rad"] < 0.02 and s["served_frames"] >= s["frames"] > 30
    assert s["projection_rms_rad"] < 0.05
    assert s["observer_stop_s"] is not None and s["mediator_resisted_s"] is not None
    assert s["heard_stop_s"] is not None  # said aloud on the Observer's ALTextToSpeech
    assert s["mediator_faulty_entry_s"] is None or \
        s["observer_stop_s"] < s["mediator_faulty_entry_s"]
    assert s["unattended_entry_s"] is not None  # the same push, unminded, would have hurt it


def test_without_libqi_the_backend_says_how_to_get_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "qi", None)  # as if it were not installed
    code = main(["run", "--robot-url", "tcp://127.0.0.1:9559", "--no-db"])
    assert code == 1 and "pip install -e '.[naoqi]' in the asaf-bdi clone" in capsys.readouterr().err
    assert main(["sim", "serve"]) == 1
    assert "pip install -e '.[naoqi]' in the asaf-bdi clone" in capsys.readouterr().err


def test_a_run_given_a_duration_lasts_it_past_the_end_of_the_scenario(server, tmp_path):
    """`run --duration S` against sim serve: the hand push's scenario is over after some
    3.5 s, and the run goes on reading the arm at rest until S; the virtual NAO's own
    account (the elbow kept out) is still in the summary."""
    url = server().url
    done = subprocess.run([sys.executable, "-m", "asaf_bdi.cli", "run", "--robot-url", url,
                           "--duration", "6", "--json", "--db", str(tmp_path / "d.sqlite")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    s = _summary(done.stdout)
    assert s["sim_time_s"] >= 5.9 and s["readings"] >= 500
    assert s["stiffened_s"] is not None and s["entered_faulty_region"] is False
    stored = sqlite3.connect(tmp_path / "d.sqlite").execute(
        "SELECT count(*) FROM beliefs").fetchone()[0]
    assert stored == s["readings"]
