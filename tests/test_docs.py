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


# ---- citations of the thesis

_TABLES = re.compile(r"\bTables?\s+((?:[A-C]?\d+\.\d+[a-z]?(?:\s*(?:-|–|/|,|and|to)\s*)?)+)")
_SECTIONS = re.compile(r"\b(?:Secs?\.|Sections?)\s*((?:\d+(?:\.\d+)+(?:\s*(?:-|–|/|,|and)\s*)?)+)")
_CITING = ("README.md", "docs/*.md", "plans/**/*.plan", "robots/**/*.plan", "robots/**/*.yaml",
           "robots/**/*.py", "asaf_bdi/**/*.py", "asaf_bdi/**/*.yaml", "asaf_bdi/**/*.pxd")


def _citations(text: str):
    """(line, "Table N.M" or "Sec. N.M") of every table and section a text names."""
    for lineno, line in enumerate(text.splitlines(), 1):
        for m in _TABLES.finditer(line):
            for chapter, k in re.findall(r"([A-C]?\d+)\.(\d+)", m.group(1)):
                yield lineno, ("table", chapter, int(k))
        for m in _SECTIONS.finditer(line):
            for number in re.findall(r"\d+(?:\.\d+)+", m.group(1)):
                yield lineno, ("section", number, None)


def _unknown(citations, index) -> list:
    out = []
    for lineno, (kind, a, b) in citations:
        if kind == "table" and not 1 <= b <= index["tables"].get(a, 0):
            out.append((lineno, f"Table {a}.{b}"))
        elif kind == "section" and a not in index["sections"]:
            out.append((lineno, f"Sec. {a}"))
    return out


def test_every_table_and_section_the_project_cites_is_one_the_thesis_has():
    """Every "Table N.M" (a range's ends too) and "Sec. N.M" named in the README, the docs,
    the plans, the robots and the package is in the thesis's list of its tables and
    sections (asaf_bdi/data/thesis_index.yaml)."""
    import yaml
    index = yaml.safe_load((ROOT / "asaf_bdi" / "data" / "thesis_index.yaml").read_text())
    files = sorted({p for pattern in _CITING for p in ROOT.glob(pattern)
                    if "build" not in p.parts and ".venv" not in p.parts})
    assert len(files) > 50
    seen, wrong = 0, []
    for path in files:
        found = list(_citations(path.read_text(encoding="utf-8")))
        seen += len(found)
        wrong += [f"{path.relative_to(ROOT)}:{n}: {what}" for n, what in _unknown(found, index)]
    assert seen > 200 and wrong == []
    # the check itself: a table past its chapter's last, a section the thesis lacks
    assert _unknown(_citations("Table 3.4, Sec. 3.2.4; Tables 6.59-6.65"), index) == \
        [(1, "Table 3.4"), (1, "Sec. 3.2.4")]
