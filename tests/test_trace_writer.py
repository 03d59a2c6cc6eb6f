"""The trace's JSON lines written by a helper process (asaf_bdi/trace_writer.py): the
same lines as the run's own writer, in order, after what the run wrote before; every
line written by close(); a reader that went away, a helper that died and a value pickle
cannot take each end in a clear outcome, never a hang or a lost record."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from conftest import TRACE_PLAN, feed_readings
from hypothesis import given, settings
from hypothesis import strategies as st

from asaf_bdi import helper
from asaf_bdi.core import trace as T
from asaf_bdi.trace_writer import JsonLinesProcess, TraceWriteError, json_lines

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the helper needs POSIX")

REPO = Path(__file__).resolve().parent.parent



def _run(values, sink):
    return feed_readings(TRACE_PLAN, values, sink)


def _in_process(values) -> str:
    out = io.StringIO()
    with T.JsonLinesWriter(out) as sink:
        _run(values, sink)
    return out.getvalue()


@settings(max_examples=12, deadline=None)
@given(st.lists(st.one_of(st.integers(0, 6), st.sampled_from([0.0, -0.0, 1.0, True, 2.5,
                                                              float("inf")])),
                max_size=40),
       st.sampled_from([1, 3, 64]))
def test_the_helper_writes_the_lines_the_run_would(values, batch):
    """Byte for byte the in-process writer's lines, in order, after what the stream
    held before, whatever the batch size."""
    with tempfile.TemporaryFile("w+", encoding="utf-8") as out:
        out.write("before\n")
        sink = JsonLinesProcess(out)
        sink.BATCH = batch
        _run(values, sink)
        sink.close()
        out.write("after\n")
        out.flush()
        out.seek(0)
        text = out.read()
    assert text == "before\n" + _in_process(values) + "after\n"


def test_a_slow_run_s_lines_reach_the_stream_before_it_closes():
    """What a run makes is sent within SEND_S, not only once BATCH records wait."""
    with tempfile.TemporaryFile("w+", encoding="utf-8") as out:
        with JsonLinesProcess(out) as sink:
            sink.SEND_S = 0.05
            _run([1], sink)
            time.sleep(0.1)
            _run([2], sink)  # this record is past SEND_S after the first: both are sent
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and os.fstat(out.fileno()).st_size == 0:
                time.sleep(0.01)
            assert os.fstat(out.fileno()).st_size > 0
        out.seek(0)
        assert len(out.read().splitlines()) == len(_in_process([1]).splitlines()) * 2


def test_a_batch_pickle_cannot_take_is_written_from_the_run():
    class Local(str):  # a str subclass of a function's own: json takes it, pickle not
        pass

    def record(i, value):
        rec = T.CycleTrace("a", i, float(i))
        rec.entries = [T.GIVEN["failures"], {"goal": Local(value), "error": "e"}]
        return rec

    with tempfile.TemporaryFile("w+", encoding="utf-8") as out:
        with JsonLinesProcess(out) as sink:
            for i in range(3):
                sink(record(i, f"g{i}"))
        out.seek(0)
        got = [json.loads(line) for line in out.read().splitlines()]
    assert [d["failures"] for d in got] == [[{"goal": f"g{i}", "error": "e"}] for i in range(3)]


def test_a_reader_that_went_away_is_a_broken_pipe_not_a_hang():
    r, w = os.pipe()
    os.close(r)
    with os.fdopen(w, "w") as out:
        sink = JsonLinesProcess(out)
        _run([1, 2, 3], sink)
        with pytest.raises(BrokenPipeError):
            sink.close()
        assert sink.closed


def test_a_helper_that_died_is_reported_at_the_next_send():
    with tempfile.TemporaryFile("w+", encoding="utf-8") as out:
        sink = JsonLinesProcess(out)
        sink.BATCH = 1
        os.kill(sink.pid, signal.SIGKILL)
        time.sleep(0.2)
        with pytest.raises(TraceWriteError, match="writer process stopped"):
            for _ in range(50):  # the socket's buffer takes a few before the send fails
                _run([1, 2], sink)
        assert sink.closed
        sink.close()  # once closed, closing again does nothing


def test_json_lines_writes_in_the_run_without_a_file_descriptor_or_a_helper(monkeypatch):
    assert isinstance(json_lines(io.StringIO()), T.JsonLinesWriter)
    with tempfile.TemporaryFile("w+") as out:
        with json_lines(out) as sink:
            assert isinstance(sink, JsonLinesProcess)

        def no_process(*args, **kwargs):
            raise OSError(24, "Too many open files")
        monkeypatch.setattr(helper, "spawn", no_process)
        with json_lines(out) as sink:
            assert isinstance(sink, T.JsonLinesWriter)


def test_run_json_on_a_pipe_writes_every_line_then_the_summary(tmp_path):
    """`run --sensor replay --json` with stdout a pipe (the helper writes the lines): the
    in-process writer's lines, then the summary."""
    data = tmp_path / "push.csv"
    data.write_text("seq,time_s,value_rad\n" + "".join(
        f"{i + 1},{0.52 * i:.2f},{0.3 + 0.01 * i:.5f}\n" for i in range(300)))
    plan = REPO / "plans" / "examples" / "elbow_guard.plan"
    out = subprocess.run([sys.executable, "-m", "asaf_bdi", "run", str(plan), "--sensor",
                          "replay", "--data", str(data), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "summary" in json.loads(lines[-1])
    assert [json.loads(x)["cycle"] for x in lines[:-1]] == list(range(1, len(lines)))
    assert len(lines) > 300


def test_ctrl_c_mid_run_leaves_whole_lines_and_exit_130(tmp_path):
    data = tmp_path / "long.csv"
    data.write_text("seq,time_s,value_rad\n" + "".join(
        f"{i + 1},{0.01 * i:.2f},{0.3 + 0.2 * (i % 50) / 50:.5f}\n" for i in range(400_000)))
    plan = REPO / "plans" / "examples" / "elbow_guard.plan"
    with tempfile.TemporaryFile("w+") as out:
        proc = subprocess.Popen([sys.executable, "-m", "asaf_bdi", "run", str(plan),
                                 "--sensor", "replay", "--data", str(data), "--json"],
                                stdout=out, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while os.fstat(out.fileno()).st_size < 200_000 and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        out.seek(0)
        lines = out.read().splitlines()
    assert proc.returncode == 130, err
    assert "interrupted" in err
    cycles = [json.loads(x)["cycle"] for x in lines]  # every line whole
    assert cycles == list(range(1, len(cycles) + 1)) and len(cycles) > 100


def test_a_closed_sink_takes_no_more_records():
    with tempfile.TemporaryFile("w+") as out:
        sink = JsonLinesProcess(out)
        sink.BATCH = 1
        sink.close()
        with pytest.raises(TraceWriteError, match="closed"):
            _run([1, 2], sink)
