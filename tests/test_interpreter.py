"""The reasoning cycle: events, event-goal pairs, AND/OR intentions, failures, actions."""

from conftest import diagnostics, make_agent

from asaf_bdi.core.beliefs import BeliefBase
from asaf_bdi.core.values import Atom


def run(agent, percepts=(), max_cycles=1000):
    for p in percepts:
        agent.push_percept("reading", (p,))
    return agent.run_until_idle(max_cycles)


def test_event_goal_pair_runs_plan_in_order(probe):
    a = make_agent("""
        goal react(V);
        on +reading(V) if V > 1 => react(V);
        plan react(V) { test.ok(V); test.ok(V * 10); }
    """, probe)
    run(a, [0.5, 2])
    assert [c[:2] for c in probe.calls] == [("ok", 2), ("ok", 20)]


def test_pairs_are_served_by_priority_then_arrival(probe):
    a = make_agent("""
        goal g(N);
        on +reading(V) => g(1) priority 1;
        on +reading(V) => g(3) priority 3;
        on +reading(V) => g(2) priority 2;
        on +reading(V) => g(22) priority 2;
        plan g(N) { test.ok(N); }
    """, probe)
    run(a, [1])
    assert [c[1] for c in probe.calls] == [3, 2, 22, 1]


def test_any_tries_alternatives_and_all_stops_at_first_failure(probe):
    a = make_agent("""
        goal g;
        on +reading(_) => g;
        plan g {
            any {
                all { test.ok(1); test.bad(2); test.ok(3); }
                test.bad(4);
                test.ok(5);
                test.ok(6);
            }
        }
    """, probe)
    run(a, [1])
    assert [c[:2] for c in probe.calls] == [("ok", 1), ("bad", 2), ("bad", 4), ("ok", 5)]
    assert a.unhandled_failures == []


def test_guard_fails_its_node_without_running_it(probe):
    a = make_agent("""
        goal g(V);
        on +reading(V) => g(V);
        plan g(V) { any { [V > 5] test.ok(big); [V > 1] test.ok(mid); test.ok(small); } }
    """, probe)
    run(a, [3])
    assert [c[1] for c in probe.calls] == [Atom("mid")]


def test_failure_raises_minus_goal_with_error_location_and_action(probe):
    a = make_agent("""
        goal g;
        goal recover(Kind, Msg, Action, Where);
        on +reading(_) => g;
        on -!g with error(K, M, A, W) => recover(K, M, A, W);
        plan g { test.bad(7); test.ok(never); }
        plan recover(K, M, A, W) { test.ok(K); test.ok(M); test.ok(A); test.ok(W); }
    """, probe)
    run(a, [1])
    got = [c[1] for c in probe.calls]
    assert got[0] == 7
    assert got[1:] == [Atom("action_failed"), "bad 7", "test.bad", "test.plan:6:18"]
    assert a.unhandled_failures == []


def test_unhandled_failure_is_reported_not_dropped(probe):
    a = make_agent("""
        goal g;
        on +reading(_) => g;
        plan g { fail("nothing works"); }
    """, probe)
    records = []
    a.trace = records.append
    run(a, [1])
    assert len(a.unhandled_failures) == 1
    f = a.unhandled_failures[0]
    assert (f["goal"], f["error"], f["message"], f["at"]) == ("g", "fail", "nothing works",
                                                              "test.plan:4:18")
    fails = [x for r in records for x in r["failures"]]
    assert fails and fails[0]["handled"] is False


def test_sub_goal_failure_recovers_in_parent_any(probe):
    a = make_agent("""
        goal g;
        goal risky;
        on +reading(_) => g;
        plan g { any { !risky; test.ok(fallback); } test.ok(after); }
        plan risky { test.bad(1); }
    """, probe)
    run(a, [1])
    assert [c[1] for c in probe.calls] == [1, Atom("fallback"), Atom("after")]
    assert a.unhandled_failures == []


def test_handler_success_lets_the_parent_continue(probe):
    a = make_agent("""
        goal g;
        goal risky;
        goal mend;
        on +reading(_) => g;
        on -!risky => mend;
        plan g { !risky; test.ok(after); }
        plan risky { test.bad(1); }
        plan mend { test.ok(mended); }
    """, probe)
    run(a, [1])
    assert [c[1] for c in probe.calls] == [1, Atom("mended"), Atom("after")]


def test_no_applicable_plan_is_a_goal_failure(probe):
    a = make_agent("""
        goal g(V);
        on +reading(V) => g(V);
        plan g(V) if V > 100 { test.ok(V); }
    """, probe)
    run(a, [1])
    assert a.unhandled_failures[0]["error"] == "no_applicable"


def test_async_action_waits_without_blocking_other_intentions(probe):
    a = make_agent("""
        goal slow;
        goal quick(V);
        on +reading(V) if V == 0 => slow;
        on +reading(V) if V > 0 => quick(V);
        plan slow { test.later(1); test.ok(slow_done); }
        plan quick(V) { test.ok(V); }
    """, probe)
    run(a, [0, 5, 6])
    assert [c[1] for c in probe.calls] == [1, 5, 6]  # slow waits, the others run
    assert len(a.waiting) == 1
    probe.pending[0].succeed()
    run(a)
    assert probe.calls[-1][1] == Atom("slow_done")


def test_failed_async_action_fails_the_goal(probe):
    a = make_agent("""
        goal slow;
        on +reading(_) => slow;
        plan slow { test.later(1); test.ok(no); }
    """, probe)
    run(a, [0])
    probe.pending[0].fail("motor stalled")
    run(a)
    assert a.unhandled_failures[0]["message"] == "motor stalled"
    assert a.unhandled_failures[0]["error"] == "action_failed"


def test_plugin_exception_fails_the_action_not_the_run(probe):
    a = make_agent("""
        goal g;
        on +reading(_) => g;
        plan g { test.crash(); }
    """, probe)
    run(a, [0])
    assert "RuntimeError: boom" in a.unhandled_failures[0]["message"]


def test_round_robin_interleaves_intentions(probe):
    a = make_agent("""
        goal g(N);
        on +reading(_) => g(1);
        on +reading(_) => g(2);
        plan g(N) { test.ok(N); test.ok(N); test.ok(N); }
    """, probe)
    run(a, [0])
    # cycle 1 starts g(1) and runs its first step; from cycle 2 both exist and alternate
    assert [c[1] for c in probe.calls] == [1, 1, 2, 1, 2, 2]


def test_achieve_goal_holds_until_its_belief_holds(probe):
    a = make_agent("""
        belief count(N);
        initial count(0);
        goal reach achieve count(3);
        on +reading(_) => reach;
        plan reach if count(N) { test.ok(N); -+count(N + 1); }
    """, probe)
    run(a, [0])
    assert [c[1] for c in probe.calls] == [0, 1, 2]
    assert a.believes("count", (3,))


def test_achieve_goal_with_retry_limit_fails_not_achieved(probe):
    a = make_agent("""
        belief done;
        goal reach achieve done retry 1;
        on +reading(_) => reach;
        plan reach { test.ok(try); }
    """, probe)
    run(a, [0])
    assert len(probe.calls) == 2
    assert a.unhandled_failures[0]["error"] == "not_achieved"


def test_changed_and_removed_events_and_messages(probe):
    a = make_agent("""
        belief level(L);
        initial level(1);
        goal seen(What, X);
        on +reading(V) => seen(reading, V);
        on ~level(L) => seen(changed, L);
        on -level(L) => seen(removed, L);
        on message stop(Why) from S => seen(S, Why);
        plan seen(W, X) { test.ok(W); }
        goal bump;
        on +reading(V) if V > 1 => bump;
        plan bump { -+level(2); }
    """, probe)
    run(a, [5])
    a.tell("observer", "stop", ("too fast",))
    run(a)
    whats = [c[1] for c in probe.calls]
    assert Atom("reading") in whats and Atom("changed") in whats and Atom("removed") in whats
    assert whats[-1] == "observer"


def test_pain_events(probe):
    a = make_agent("""
        goal hurt(Level);
        on pain ip(Code, L) if Code == "2.2" => hurt(L);
        plan hurt(L) { test.ok(L); }
    """, probe)
    a.evoke_pain("ip", ("2.1", Atom("slight")))
    a.evoke_pain("ip", ("2.2", Atom("severe")))
    a.run_until_idle()
    assert [c[1] for c in probe.calls] == [Atom("severe")]


def test_mind_actions_change_the_minds_beliefs(probe):
    a = make_agent("""
        goal g;
        on +reading(_) => g;
        plan g { mind.shift_attention(4); mind.constrain(); mind.alert(stop_now, "Stop now"); }
    """, probe)
    assert a.believes("mind_state", (Atom("unconstrained"),))
    run(a, [0])
    assert a.believes("mind_state", (Atom("constrained"),))
    assert a.believes("attention", (1,))
    assert a.outputs[0]["text"] == "Stop now" and a.outputs[0]["level"] == "stop_now"


def test_constrained_mind_refuses_to_leave_region_one(probe):
    a = make_agent("""
        goal g;
        on +reading(_) => g;
        plan g { mind.constrain(); mind.shift_attention(3); }
    """, probe)
    run(a, [0])
    assert "constrained" in a.unhandled_failures[0]["message"]
    assert a.believes("attention", (1,))


def test_keyed_percepts_replace_only_their_own_key(probe):
    a = make_agent("goal g; on +sample(N, V) => g; plan g { succeed; }", probe)
    for name, v in [("a", 1), ("b", 2), ("a", 3)]:
        a.push_percept("sample", (name, v))
    a.run_until_idle()
    assert a.believes("sample", ("a", 3)) and a.believes("sample", ("b", 2))
    assert not a.believes("sample", ("a", 1))


def test_belief_base_indexes_by_first_argument():
    bb = BeliefBase()
    key = ("current", "b", 2)
    for i in range(1000):
        bb.add(key, (i % 10, i))
    assert len(bb.with_first(key, 3)) == 100
    assert bb.holds(key, (3, 13)) and not bb.holds(key, (3, 14))
    bb.replace(key, (3, -1), key_args=1)
    assert list(bb.with_first(key, 3)) == [(3, -1)]
    assert len(bb.group(key)) == 901


def test_queries_bind_and_backtrack(probe):
    a = make_agent("""
        belief item(Name, Weight);
        initial item(a, 1);
        initial item(b, 7);
        initial item(c, 3);
        goal heavy;
        on +reading(_) => heavy;
        plan heavy if item(N, W) and W > 2 { test.ok(N); }
    """, probe)
    run(a, [0])
    assert [c[1] for c in probe.calls] == [Atom("b")]


def test_random_is_seeded(probe):
    text = """
        goal g;
        on +reading(_) => g;
        plan g { test.ok(random()); test.ok(random_int(1, 144)); }
    """
    values = []
    for seed in (1, 1, 2):
        probe.calls.clear()
        run(make_agent(text, probe, seed=seed), [0])
        values.append([c[1] for c in probe.calls])
    assert values[0] == values[1] != values[2]


def test_runtime_type_error_fails_the_step(probe):
    a = make_agent("""
        goal g(V);
        on +reading(V) => g(V);
        plan g(V) { let X = V / 0; test.ok(X); }
    """, probe)
    run(a, [1])
    assert a.unhandled_failures[0]["error"] == "eval"
    assert probe.calls == []


def test_errors_in_guards_contexts_and_achieve_conditions_fail_cleanly(probe):
    a = make_agent("""
        belief n(V);
        initial n(0);
        goal g(V);
        goal h achieve n(X) and 1 / X > 0 retry 0;
        on +reading(V) => g(V);
        on +reading(V) if V / 0 > 1 => g(V);
        on +reading(V) => h;
        plan g(V) { any { [V / 0 > 1] test.ok(never); test.ok(V); } }
        plan h { test.ok(h); }
    """, probe)
    run(a, [3])
    assert sorted(str(c[1]) for c in probe.calls) == ["3", "h"]
    assert [f["error"] for f in a.unhandled_failures] == ["not_achieved"]


def test_runaway_recursion_fails_the_goal(probe):
    a = make_agent("goal g; on +reading(_) => g; plan g { !g; }", probe)
    run(a, [0], max_cycles=100_000)
    assert a.unhandled_failures[0]["error"] == "too_deep"


def test_a_goal_maintenance_condition_drops_a_sub_goal_and_the_parent_recovers(probe):
    records: list = []
    agent = make_agent("""
        goal top(V); goal hold(V) while reading(X) and X == V;
        on +reading(V) if V > 0 => top(V);
        plan top(V) { any { !hold(V); test.ok("recovered"); } }
        plan hold(V) { test.later(V); test.ok("held"); }
    """, probe, trace=records.append)
    agent.push_percept("reading", (1,))
    agent.run_until_idle()
    assert [c[:2] for c in probe.calls] == [("later", 1)]
    agent.push_percept("reading", (0,))  # hold(1)'s condition no longer holds
    agent.run_until_idle()
    probe.pending[0].succeed()  # the abandoned action completes: nothing resumes
    agent.run_until_idle()
    assert [c[:2] for c in probe.calls] == [("later", 1), ("ok", "recovered")]
    [dropped] = [f for r in records for f in r["failures"] if f["error"] == "dropped"]
    assert dropped["goal"] == "hold(1)" and dropped["at"] == "test.plan:2:41"
    assert agent.unhandled_failures == [] and agent.idle


def test_a_sub_goal_whose_while_is_false_when_chosen_runs_nothing(probe):
    """The intention was checked at this belief state before it adopted the sub-goal: the
    sub-goal's own condition is still checked before its plan's first operation."""
    for traced in (False, True):
        probe.calls.clear()
        agent = make_agent("""
            belief prev(v); initial prev(4);
            goal top(V); goal sub(V);
            on +reading(V) => top(V);
            plan top(V) { any { !sub(V); test.ok("recovered"); } }
            plan sub(V) while prev(P) and P < 4 { test.ok("ran"); }
        """, probe, trace=[].append if traced else None)
        agent.push_percept("reading", (1,))
        agent.run_until_idle()
        assert [c[:2] for c in probe.calls] == [("ok", "recovered")], traced


def test_a_dropped_goal_can_be_handed_to_a_failure_plan(probe):
    agent = make_agent("""
        goal warn(V); goal note(M);
        on +reading(V) if V > 0 => warn(V);
        on -!warn(V) with error(dropped, M, _, _) => note(M);
        plan warn(V) while reading(V) { test.later(V); test.ok("said"); }
        plan note(M) { test.ok(M); }
    """, probe)
    agent.push_percept("reading", (5,))
    agent.run_until_idle()
    agent.push_percept("reading", (6,))
    agent.run_until_idle()
    notes = [c[1] for c in probe.calls if c[0] == "ok"]
    assert notes[0] == ("warn(5) dropped: its maintenance condition `reading(V)` no longer "
                        "holds")
    assert "said" not in notes


def test_a_maintenance_condition_is_checked_like_a_context(probe):
    diags = diagnostics("goal g; on +reading(_) => g;\nplan g while nothere(X) { succeed; }\n",
                        probe)
    assert any(d.message == "unknown belief nothere/1" and d.line == 2 for d in diags)


def test_a_step_runs_at_most_max_ops_mental_operations(probe):
    """A chain of sub-goals, two `let`s at its end, then every frame closing, one
    operation each: an intention runs MAX_OPS (256) of them a step, a step a cycle, so it takes as
    many cycles as its count of operations says."""
    import math
    text = """
        goal count(N);
        on +reading(N) => count(N);
        plan count(N) if N > 0 { !count(N - 1); }
        plan count(N) { let X = N; let Y = X; }
    """
    for n in (0, 1, 126, 127, 128, 254, 255, 256, 300, 382, 383, 600):
        a = make_agent(text, probe)
        ops = n + 2 + (n + 1)  # the sub-goals, the lets, a frame closing per goal
        assert run(a, [n]) == math.ceil(ops / 256), n
        assert not a.intentions()
