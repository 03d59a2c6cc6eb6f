"""Parser, loader, checker and formatter: located diagnostics, includes, canonical form."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import diagnostics

from asaf_bdi.lang import ast as A
from asaf_bdi.lang.formatter import fmt
from asaf_bdi.lang.loader import load_file
from asaf_bdi.lang.parser import parse
from asaf_bdi.program import load
from asaf_bdi.resources import shipped

PLANS = sorted(shipped("plans").rglob("*.plan")) + sorted(
    (Path(__file__).resolve().parents[1] / "bench").glob("*.plan"))


def errors(diags):
    return [(d.line, d.column, d.message) for d in diags if d.is_error]


def test_every_syntax_error_in_a_file_is_listed():
    text = "belief x(;\ngoal g\nplan p { mind.x(1) }\non +a => b;\nplan q { let X = 1 -+b; }\n"
    module, diags = parse(text, "bad.plan")
    assert module is None
    assert [(d.line, d.column) for d in diags] == [(1, 10), (3, 1), (3, 20), (5, 21)]
    assert "expected" in diags[0].message and "';'" in diags[2].message
    rendered = diags[0].render()
    assert rendered.startswith("bad.plan:1:10: error:") and "^" in rendered


def test_checker_reports_every_problem_with_its_place(probe):
    text = (Path(__file__).parent / "data" / "mistakes.plan").read_text()
    got = errors(diagnostics(text, probe))
    messages = "\n".join(m for _, _, m in got)
    for needle in ["belief prev/1 is declared twice", "no plan achieves goal orphan/0",
                   "variable W is not bound here", "unknown belief jiont/1",
                   "goal protect takes 0 argument(s), not 1",
                   "argument level of mind.alert must be atom, not string",
                   "unknown action mind.alrt", "variable Q is not bound here",
                   "variable V is already bound", "mind.constrain takes 0 argument(s), not 1",
                   "unknown goal nothere/0", "cannot be used as a value"]:
        assert needle in messages, needle
    assert all(line > 0 and col > 0 for line, col, _ in got)


def test_unreachable_and_duplicate_plans_are_reported(probe):
    diags = diagnostics("""
        goal g; goal lonely;
        on +reading(_) => g;
        plan g { succeed; }
        plan g { test.ok(1); }
        plan lonely { succeed; }
    """, probe)
    warnings = [d.message for d in diags if not d.is_error]
    assert any("plan for g/0 is unreachable: the plan at" in w for w in warnings)
    assert any("plan for lonely/0 is unreachable: no event-goal pair" in w for w in warnings)


def test_asaf_declarations_are_checked(probe):
    diags = diagnostics("""
        pain "1.0" PP levels none, slight "potential damage";
        pain "1.0" XX levels none, awful "again";
        faulty_region "RElbowRoll" positive low 1.6 medium 1.5 high 1.7;
        faulty_region "RShoulderPitch" sideways low 1 medium 2 high 3;
        awareness_region 1 "Upper Limit Subjective" cdv 1 to 24;
        awareness_region 2 "Lower Limit Subjective" cdv 20 to 48;
    """, probe)
    msgs = "\n".join(d.message for d in diags)
    for needle in ["pain 1.0 is declared twice", "unknown pain class XX", "unknown pain level awful",
                   "|low| < |medium| < |high|", "unknown side sideways", "overlaps awareness region 1"]:
        assert needle in msgs, needle


def test_asaf_parameters_are_checked_where_they_are_written(probe):
    diags = diagnostics("""
        param model = pm;
        param booster = maybe;
        param pattern_constant = 2.5;
        param prediction_period_s = 0;
        param similarity_epsilon = "none";
        param my_own = anything;
    """, probe)
    assert errors(diags) == [
        (2, 23, "param model must be spd or pain_matrix"),
        (3, 25, "param booster must be a number, predicted_advance or attended"),
        (4, 34, "param pattern_constant must be a whole number >= 1"),
        (5, 37, "param prediction_period_s must be a number > 0"),
        (6, 36, "param similarity_epsilon must be a number")]
    ok = diagnostics("""
        param model = pain_matrix;
        param booster = predicted_advance;
        param signal_exteroceptive = -0.001;
    """, probe)
    assert errors(ok) == []


def test_include_resolves_confines_and_detects_cycles(tmp_path, probe):
    (tmp_path / "sub").mkdir()
    (tmp_path / "main.plan").write_text('include "sub/common.plan";\ngoal g;\n'
                                        'on +reading(_) => g;\nplan g { !helper; }\n')
    (tmp_path / "sub" / "common.plan").write_text('goal helper;\nplan helper { test.ok(1); }\n'
                                                  'include "loop.plan";\n')
    (tmp_path / "sub" / "loop.plan").write_text('include "common.plan";\n')
    loaded = load_file(tmp_path / "main.plan")
    msgs = [d.message for d in loaded.diagnostics]
    assert any(m.startswith("include cycle:") for m in msgs)
    (tmp_path / "sub" / "loop.plan").write_text('include "../main.plan";\n')
    msgs = [d.message for d in load_file(tmp_path / "main.plan").diagnostics]
    assert any("leaves the folder of the including file" in m for m in msgs)
    (tmp_path / "sub" / "loop.plan").write_text("# nothing\n")
    prog = load(tmp_path / "main.plan", probe.registry())
    assert prog.ok, [d.render() for d in prog.diagnostics]
    assert any(isinstance(i, A.Plan) and i.goal.name == "helper" for i in prog.items)


def test_missing_include_and_unreadable_files_are_located(tmp_path):
    (tmp_path / "a.plan").write_text('\n\ninclude "nope.plan";\n')
    (d,) = load_file(tmp_path / "a.plan").diagnostics
    assert (d.line, d.column) == (3, 1) and "no such file" in d.message
    (tmp_path / "bin.plan").write_bytes(b"goal \xff;\n")
    (d,) = load_file(tmp_path / "bin.plan").diagnostics
    assert "not UTF-8" in d.message


def test_fmt_keeps_comments_and_is_canonical():
    text = ("# header\nbelief   prev( V );   # remembered\n\n\n\ngoal g;\n"
            "on +prev(V)=>g priority -1;\nplan g {\n  # first\n  any { [1>2] succeed; fail(\"x\"); }\n}\n")
    comments: list = []
    module, diags = parse(text, "c.plan", comments=comments)
    out = fmt(module, comments)
    assert out == ("# header\nbelief prev(V);  # remembered\n\ngoal g;\n\n"
                   "on +prev(V) => g priority -1;\n\nplan g {\n    # first\n    any {\n"
                   "        [1 > 2] succeed;\n        fail(\"x\");\n    }\n}\n")
    again: list = []
    assert fmt(parse(out, "c.plan", comments=again)[0], again) == out


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.name)
def test_shipped_plans_check_clean_and_are_formatted(path):
    from asaf_bdi.plugins.discovery import build_registry
    from asaf_bdi.plugins.manifest import declare, load_manifest
    registry = build_registry(bind=False)
    declare(registry, load_manifest(Path(__file__).resolve().parents[1] / "bench" / "robot.yaml"))
    prog = load(path, registry)
    assert prog.diagnostics == [] or all(not d.is_error for d in prog.diagnostics), \
        "\n".join(d.render() for d in prog.diagnostics)
    comments: list = []
    text = path.read_text()
    module, _ = parse(text, str(path), comments=comments)
    assert fmt(module, comments) == text, f"{path} is not in canonical form: run make fmt"


def test_the_engine_reads_every_shipped_plan_as_lark_does():
    from lark_reference import engine, outcome, reference
    for path in PLANS:
        text = path.read_text(encoding="utf-8")
        ours = outcome(engine, text)
        assert ours[0] == "ok" and ours == outcome(reference, text), path


def test_a_keyword_glued_to_a_name_is_one_word_not_two():
    for text, word in [("beliefb;", "beliefb"), ("goal g; planx { }", "planx"),
                       ('faulty_region "e" elbow low 1 medium 2 high3;', "high3")]:
        module, diags = parse(text, "glued.plan")
        assert module is None and f"unexpected {word!r}" in diags[0].message, diags
    module, diags = parse("belief b; goal g; plan g { succeed; }", "spaced.plan")
    assert diags == [] and len(module.items) == 3


def test_syntax_errors_name_symbols_by_their_text():
    _, diags = parse("on +a(X) b;", "sym.plan")
    assert diags[0].message == "unexpected 'b'; expected 'if', '=>'"
    _, diags = parse("plan p { mind.alert(1, 2) }", "sym.plan")
    assert "'}'" in diags[0].message and "expected ';'" in diags[0].message
    assert "ANON" not in diags[0].message
