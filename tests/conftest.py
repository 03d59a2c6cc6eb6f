"""Shared helpers: a test plugin whose actions log their calls, and program runners."""

from __future__ import annotations

import pytest

from asaf_bdi.core.agent import Agent
from asaf_bdi.asaf import actions as mind
from asaf_bdi.plugins.registry import ActionError, ActionHandle, Registry
from asaf_bdi.program import load_string


class Probe:
    """The ``test`` plugin: ok/bad succeed or fail at once, later(i) completes on demand."""

    def __init__(self):
        self.calls: list[tuple] = []
        self.pending: list[ActionHandle] = []

    def registry(self) -> Registry:
        reg = mind.register(Registry())
        reg.declare_percept("reading", ("value",), "a test percept", "test", key=0)
        reg.declare_percept("sample", ("name", "value"), "a keyed test percept", "test", key=1)
        reg.declare_pain("ip", ("code", "level"), "a test pain", "test")

        @reg.action("test.ok", (("i", "any"),), "succeeds at once")
        def ok(ctx, i):
            self.calls.append(("ok", i, ctx.intention))

        @reg.action("test.bad", (("i", "any"),), "fails at once")
        def bad(ctx, i):
            self.calls.append(("bad", i, ctx.intention))
            raise ActionError(f"bad {i}")

        @reg.action("test.later", (("i", "any"),), "completes when the test says so")
        def later(ctx, i):
            self.calls.append(("later", i, ctx.intention))
            h = ActionHandle()
            self.pending.append(h)
            return h

        @reg.action("test.crash", (), "a plugin bug")
        def crash(ctx):
            raise RuntimeError("boom")

        return reg


@pytest.fixture
def probe():
    return Probe()


def make_agent(text: str, probe: Probe, seed: int = 0, trace=None, name="t") -> Agent:
    reg = probe.registry()
    prog = load_string(text, reg, file="test.plan")
    prog.raise_on_errors()
    return Agent(prog, reg, seed=seed, trace=trace, name=name)


def cli(capsys, *argv):
    """Run the command line: (exit status, stdout, stderr)."""
    from asaf_bdi.cli import main
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def write(folder, name: str, text):
    """A file in ``folder`` with ``text`` (str or bytes)."""
    path = folder / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def diagnostics(text: str, probe: Probe):
    return load_string(text, probe.registry(), file="test.plan").diagnostics


@pytest.fixture(autouse=True)
def _private_database(tmp_path, monkeypatch):
    """No test writes to the user's data folder."""
    monkeypatch.setenv("ASAF_BDI_DB", str(tmp_path / "asaf.sqlite"))


# the trace tests' program: two pairs of one trigger, a failure handler, a maintenance-free
# any-block, actions completed at once and later, a string argument with non-ASCII text
TRACE_PLAN = """
belief seen(v);
goal react(V); goal recover(V);
on +reading(V) => react(V);
on +reading(V) if V > 2 => react(V * 2) priority 1;
on -!react(V) => recover(V);
plan react(V) if V > 3 {
    +seen(V); test.ok("é\\n"); test.ok(V); any { test.bad(V); test.later(V); }
}
plan react(V) { -seen(_); test.ok(V); test.bad(V); }
plan recover(V) { test.ok(V); }
"""


def feed_readings(plan: str, values, sink):
    """Run ``plan`` with trace ``sink`` on one ``reading`` percept per value (at time
    i), completing every pending ``test.later`` action after each: the trace tests'
    run."""
    probe = Probe()
    agent = make_agent(plan, probe, seed=1, trace=sink)
    for i, v in enumerate(values):
        agent.push_percept("reading", (v,), time=float(i))
        agent.run_until_idle()
        for h in probe.pending:
            h.succeed()
        probe.pending.clear()
        agent.run_until_idle()
    return agent
