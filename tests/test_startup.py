"""What a command's start skips: the parse tables come from the user cache, the entry
points from the metadata files, and a command imports only its own module."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import distributions, entry_points as metadata_entry_points

import pytest

from asaf_bdi.lang import lalr, parser as P
from asaf_bdi.plugins import entry_points as E

SAMPLE = """include "asaf:spd.plan";
belief b(x);
goal g(X);
on +b(X) => g(X);
plan g(X) { mind.alert(future_pain, "hi"); -b(X); }
"""


def _fresh_engine(monkeypatch, cache):
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    P._engine.cache_clear()
    try:
        return P._engine()
    finally:
        P._engine.cache_clear()


def test_the_tables_read_back_from_the_cache_are_the_ones_lark_builds(tmp_path, monkeypatch):
    built = lalr.tables(P._lark())
    first = _fresh_engine(monkeypatch, tmp_path)  # builds and keeps them
    path, key = P.tables_path(P.grammar_text())
    assert path.parent == tmp_path / "asaf-bdi"
    held = json.loads(path.read_text())
    assert held["key"] == key and held["tables"] == json.loads(json.dumps(built))
    second = _fresh_engine(monkeypatch, tmp_path)  # reads them back
    for engine in (first, second):
        assert engine.actions == {s: row for s, row in built["actions"]}
        assert engine.goto == {s: row for s, row in built["goto"]}
        assert [r[:4] for r in engine.rules] == \
            [r[:4] for r in lalr.Engine(built, _callbacks()).rules]
    pos = lambda *span: span  # noqa: E731
    assert repr(first.parse(SAMPLE, pos)) == repr(second.parse(SAMPLE, pos))


def _callbacks():
    build = P._Build()
    return {n: getattr(build, n) for n in dir(build) if not n.startswith("_")}


@pytest.mark.parametrize("damage", ["not json", '{"key": "other", "tables": {}}',
                                    "KEY_WITH_BAD_TABLES", '[1, 2]'])
def test_a_damaged_or_foreign_cache_file_is_built_again(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path, key = P.tables_path(P.grammar_text())
    path.parent.mkdir(parents=True)
    if damage == "KEY_WITH_BAD_TABLES":
        damage = json.dumps({"key": key, "tables": {"terminals": [], "rules": [[1]]}})
    path.write_text(damage)
    engine = _fresh_engine(monkeypatch, tmp_path)
    assert engine.parse(SAMPLE, lambda *span: span) is not None
    assert json.loads(path.read_text())["key"] == key  # rewritten whole


def test_a_cache_that_cannot_be_written_costs_time_only(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache folder would be")
    engine = _fresh_engine(monkeypatch, blocked)
    assert engine.parse(SAMPLE, lambda *span: span) is not None
    assert blocked.read_text().startswith("a file")


def _groups() -> set:
    return {ep.group for d in distributions() for ep in d.entry_points}


def test_the_entry_point_reader_finds_what_importlib_metadata_finds():
    groups = _groups() | {E.ROBOTS_GROUP, E.COMMANDS_GROUP, E.SCENARIOS_GROUP}
    assert E.ROBOTS_GROUP in groups
    for group in groups:
        ours = sorted((ep.name, ep.value) for ep in E._from_folders(group))
        theirs = sorted((ep.name, ep.value) for ep in metadata_entry_points(group=group))
        assert ours == theirs, group
    robots = {ep.name: ep for ep in E.entry_points(E.ROBOTS_GROUP)}
    assert {"nao", "replay"} <= set(robots)
    assert robots["replay"].load() is metadata_entry_points(
        group=E.ROBOTS_GROUP)["replay"].load()


def test_the_first_distribution_of_a_name_on_the_path_wins(tmp_path, monkeypatch):
    for folder, value in (("a", "first:x"), ("b", "second:x")):
        info = tmp_path / folder / "Some.Bot-1.0.dist-info"
        info.mkdir(parents=True)
        (info / "entry_points.txt").write_text(
            f"# a comment\n[{E.ROBOTS_GROUP}]\n; another\nbot = {value}\n\n[other]\nx = y:z\n")
    other = tmp_path / "b" / "some_bot-2.0.dist-info"  # the same name, normalised
    monkeypatch.setattr(sys, "path", [str(tmp_path / "a"), str(tmp_path / "b")])
    found = [(ep.name, ep.value) for ep in E._from_folders(E.ROBOTS_GROUP)]
    assert found == [("bot", "first:x")]
    assert other.parent.is_dir()


def test_a_zip_on_the_path_is_left_to_importlib_metadata(tmp_path, monkeypatch):
    archive = tmp_path / "plugins.zip"
    archive.write_bytes(b"PK\x05\x06" + bytes(18))
    monkeypatch.setattr(sys, "path", [str(archive)] + sys.path)
    assert E._from_folders(E.ROBOTS_GROUP) is None
    assert {ep.name for ep in E.entry_points(E.ROBOTS_GROUP)} >= {"nao", "replay"}


def _modules_after(argv: list) -> set:
    code = ("import sys\nfrom asaf_bdi.cli import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            "print('\\n'.join(sorted(sys.modules)), file=sys.stderr)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    return set(done.stderr.split()), done.stdout


def test_help_lists_every_command_and_imports_none_of_them():
    from asaf_bdi.commands import SUMMARIES
    modules, out = _modules_after(["--help"])
    for name, summary in SUMMARIES.items():
        assert name in out and summary.split()[0] in out
    assert {m for m in modules if m.startswith("asaf_bdi.commands.")} == {
        "asaf_bdi.commands.common"}  # what every command shares: its errors
    assert not {"importlib.metadata", "lark", "yaml", "asaf_bdi.lang.ast"} & modules


def test_a_command_imports_its_own_module_only_and_keeps_its_full_help():
    modules, out = _modules_after(["check", "--help"])
    assert "asaf_bdi.commands.check" in modules
    assert not {m for m in modules if m.startswith("asaf_bdi.commands.")} - {
        "asaf_bdi.commands.check", "asaf_bdi.commands.common"}
    assert "file:line:col" in out  # check's own description


def test_a_misspelt_command_is_refused_with_the_list():
    done = subprocess.run([sys.executable, "-m", "asaf_bdi", "chek"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    assert "invalid choice: 'chek'" in done.stderr and "'check'" in done.stderr


def test_a_manifest_checked_once_comes_from_the_cache_until_it_changes(tmp_path, monkeypatch):
    from asaf_bdi.plugins import manifest as M
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = tmp_path / "robot.yaml"
    path.write_text("robot: r\npercepts:\n  - name: joint\n    params: [name, value]\n")
    calls = []
    real = M._load_manifest
    monkeypatch.setattr(M, "_load_manifest", lambda p: calls.append(p) or real(p))
    monkeypatch.setattr(M, "_CACHE", {})
    first = M.load_manifest(path)
    monkeypatch.setattr(M, "_CACHE", {})  # another process: only the user cache is left
    assert M.load_manifest(path) == first and len(calls) == 1
    path.write_text("robot: r\npercepts:\n  - name: joint\n    params: [name]\n")
    monkeypatch.setattr(M, "_CACHE", {})
    assert M.load_manifest(path)["percepts"][0]["params"] == ["name"] and len(calls) == 2
    file, _ = M._cache_file(path)
    file.write_text("{damaged")
    monkeypatch.setattr(M, "_CACHE", {})
    assert M.load_manifest(path)["percepts"][0]["params"] == ["name"] and len(calls) == 3
    path.write_text("robot: r\npercepts: 3\n")  # a mistake is found and located, not cached
    monkeypatch.setattr(M, "_CACHE", {})
    with pytest.raises(M.ManifestError, match=r"robot.yaml:2:\d+: percepts must be a list"):
        M.load_manifest(path)


def test_a_check_whose_manifests_are_cached_reads_no_yaml():
    modules, out = _modules_after(["check", "plans/spd.plan"])  # the first writes the cache
    modules, out = _modules_after(["check", "plans/spd.plan"])
    assert "no problems" in out
    assert not {"yaml", "lark", "importlib.metadata"} & modules
