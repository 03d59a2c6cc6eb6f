"""Every Python example of the user docs runs, as a reader would paste it, from the root
of a clone."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = ("docs/python-api.md", "docs/testing.md", "docs/editors.md", "README.md")


def _examples():
    for page in PAGES:
        path = ROOT / page
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"^```python\n(.*?)^```", text, flags=re.S | re.M):
            line = text[:m.start()].count("\n") + 2
            yield pytest.param(path, line, m.group(1), id=f"{path.name}:{line}")


EXAMPLES = list(_examples())


def test_the_api_pages_exist_and_have_examples():
    assert (ROOT / "docs" / "python-api.md").exists()
    assert sum(1 for p in EXAMPLES if p.values[0].name == "python-api.md") >= 5


@pytest.mark.parametrize("path,line,code", EXAMPLES)
def test_doc_example_runs(path, line, code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    exec(compile(code, f"{path}:{line}", "exec"), {"__name__": "__doc_example__"})
