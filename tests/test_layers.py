"""The layers (docs/architecture.md): the contracts `lint-imports` checks in `make test`,
what creating a database loads, and the predefined rows it stores."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_the_import_contracts_hold():
    lint = Path(sys.executable).with_name("lint-imports")
    if not lint.exists():
        pytest.skip("import-linter is not installed (the test extra installs it)")
    out = subprocess.run([str(lint)], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "BROKEN" not in out.stdout and out.stdout.count("KEPT") >= 2


def test_no_module_of_the_framework_imports_a_robot():
    """Robots are reached through the plugin loader, by name (plugins/discovery.py)."""
    bad = re.compile(r"^\s*(from|import)\s+(asaf_nao|asaf_panda|robots)\b", re.M)
    found = [str(p.relative_to(REPO)) for p in (REPO / "asaf_bdi").rglob("*.py")
             if bad.search(p.read_text())]
    assert found == []


def test_creating_a_database_runs_no_parser_compiler_or_discovery(tmp_path):
    code = ("import sys\n"
            "from asaf_bdi.database import Database\n"
            f"db = Database({str(tmp_path / 'new.sqlite')!r}, writer=False)\n"
            "assert db.trials(), 'the trials are stored'\n"
            "n = db.conn.execute('SELECT count(*) FROM pain_definitions').fetchone()[0]\n"
            "loaded = [m for m in ('asaf_bdi.lang.parser', 'asaf_bdi.core.compile',\n"
            "          'asaf_bdi.program', 'asaf_bdi.plugins.discovery') if m in sys.modules]\n"
            "print(n, loaded)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split(maxsplit=1) == ["5", "[]\n"]


def test_the_predefined_rows_are_the_shipped_plans():
    """asaf_bdi/data/predefined.json is what the shipped plans declare (run `python -m
    asaf_bdi.predefined` after changing one)."""
    from asaf_bdi import predefined
    assert predefined.load_rows() == predefined.rows()
