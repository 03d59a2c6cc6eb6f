"""The compiled core (asaf_bdi/compiled.py): built and in use where Cython and a C compiler
are there, and its Python source, which runs where they are not, does the same."""

from __future__ import annotations

import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import warnings
from pathlib import Path

import pytest

from asaf_bdi import compiled

ROOT = Path(__file__).resolve().parent.parent
# the reference tests of what is compiled: the fused loop against the named steps,
# conditions, the AND/OR semantics and failures, the thesis's tables, the ASAF kernels and
# their properties, and the trace's records against their dicts
REFERENCE_TESTS = ("tests/test_fast_path.py", "tests/test_conditions.py",
                   "tests/test_interpreter.py", "tests/test_golden.py",
                   "tests/test_asaf_kernels.py", "tests/test_pain_matrix.py",
                   "tests/test_asaf_properties.py", "tests/test_trace.py")


def _in_use(pure: bool) -> list:
    """compiled.in_use() in a fresh interpreter that imported every compiled module."""
    env = dict(os.environ, ASAF_BDI_PURE="1" if pure else "")
    code = "import asaf_bdi.compiled as c; print(' '.join(c.load_all()))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True, cwd=ROOT)
    return out.stdout.split()


def _can_build() -> bool:
    if importlib.util.find_spec("Cython") is None:
        return False
    cc = (sysconfig.get_config_var("CC") or "cc").split()[0]
    return shutil.which(cc) is not None


def test_the_core_runs_compiled_where_it_could_be_built():
    if not _can_build():
        pytest.skip("no Cython or no C compiler here: the core runs as Python")
    assert _in_use(pure=False) == list(compiled.MODULES), (
        "a compiled module is missing or older than its source: build it again with "
        "make test, or pip install -e .")


def test_asaf_bdi_pure_runs_the_source():
    assert _in_use(pure=True) == []


def test_the_reference_tests_pass_on_the_python_source():
    env = dict(os.environ, ASAF_BDI_PURE="1")
    # they take some 15 s; a hang fails here with what the run printed (its stacks after
    # 5 minutes: pyproject.toml's faulthandler_timeout) instead of stopping the suite
    try:
        run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              *REFERENCE_TESTS], env=env, capture_output=True, text=True,
                             cwd=ROOT, timeout=420)
    except subprocess.TimeoutExpired as err:
        pytest.fail(f"the reference tests on the Python source ran past 7 minutes:\n"
                    f"{(err.stdout or b'')[-6000:]!r}\n{(err.stderr or b'')[-6000:]!r}")
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]


def _built(folder: Path, recorded: str) -> tuple:
    """A folder with agent.py, a file named as its extension, and a build record that
    says the extension was built from ``recorded`` ("this": the source as it is)."""
    source = folder / "agent.py"
    built = folder / ("agent" + importlib.machinery.EXTENSION_SUFFIXES[0])
    source.write_text("x = 1\n")
    built.write_bytes(b"not really built")
    digest = compiled.source_digest(str(source)) if recorded == "this" else "0" * 64
    (folder / compiled.RECORD).write_text(json.dumps({"asaf_bdi.core.agent": digest}))
    return source, built


def test_a_source_changed_since_its_build_runs_and_says_so(tmp_path):
    finder = compiled._SourceWhenAsked()
    finder.warned = set()
    source, built = _built(tmp_path, recorded="another")
    assert compiled.built_file(str(source)) == str(built)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = finder.find_spec("asaf_bdi.core.agent", [str(tmp_path)])
        again = finder.find_spec("asaf_bdi.core.agent", [str(tmp_path)])
    assert spec.origin == str(source) and again.origin == str(source)
    assert len(caught) == 1 and "not the one its compiled module" in str(caught[0].message)


def test_a_build_of_the_source_as_it_is_is_left_to_the_standard_finders(tmp_path):
    finder = compiled._SourceWhenAsked()
    source, _ = _built(tmp_path, recorded="this")
    later = 2_000_000_000  # the source's file time says nothing (a wheel's are unpacked)
    os.utime(source, (later, later))
    assert finder.find_spec("asaf_bdi.core.agent", [str(tmp_path)]) is None
    assert finder.find_spec("asaf_bdi.core.trace", [str(tmp_path)]) is None  # not compiled


def _tree(root: Path, stale=(), unbuilt=()) -> Path:
    """asaf_bdi/core under ``root`` with agent (its .pxd cimports the intentions' types),
    intentions (its .pxd the bodies') and bodies: each a source, a file named as its
    extension (but those ``unbuilt``) and a build record, wrong for those ``stale``."""
    folder = root / "asaf_bdi" / "core"
    folder.mkdir(parents=True)
    pxd = {"agent": "cimport cython\nfrom asaf_bdi.core.intentions cimport Intention\n",
           "intentions": "from asaf_bdi.core.bodies cimport Leaf\n", "bodies": ""}
    record = {}
    for leaf, text in pxd.items():
        source = folder / f"{leaf}.py"
        source.write_text(f"{leaf} = 1\n")
        (folder / f"{leaf}.pxd").write_text(text)
        if leaf not in unbuilt:
            (folder / (leaf + importlib.machinery.EXTENSION_SUFFIXES[0])).write_bytes(b"")
        record[f"asaf_bdi.core.{leaf}"] = "0" * 64 if leaf in stale else \
            compiled.source_digest(str(source))
    (folder / compiled.RECORD).write_text(json.dumps(record))
    return folder


def _found(folder: Path) -> dict:
    """What the finder gives each of the tree's modules: "build" (left to the standard
    finders), else the source's spec's origin; and the warnings it gave."""
    finder = compiled._SourceWhenAsked()
    finder.warned = set()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = {leaf: finder.find_spec(f"asaf_bdi.core.{leaf}", [str(folder)])
               for leaf in ("agent", "intentions", "bodies")}
    return ({leaf: "build" if spec is None else Path(spec.origin).name
             for leaf, spec in got.items()}, [str(w.message) for w in caught])


def test_a_module_built_with_the_types_of_one_that_runs_as_source_runs_as_source(tmp_path):
    found, said = _found(_tree(tmp_path / "a", stale={"bodies"}))
    assert found == {"agent": "agent.py", "intentions": "intentions.py", "bodies": "bodies.py"}
    assert any(m.startswith("asaf_bdi.core.agent: it was built with the types of "
                            "asaf_bdi.core.intentions, which runs as its source") for m in said)
    assert any(m.startswith("asaf_bdi.core.bodies: its source is not the one") for m in said)
    # the modules it was built with are not the ones built with it
    found, _ = _found(_tree(tmp_path / "b", stale={"agent"}))
    assert found == {"agent": "agent.py", "intentions": "build", "bodies": "build"}
    found, said = _found(_tree(tmp_path / "c"))
    assert found == {"agent": "build", "intentions": "build", "bodies": "build"} and not said
    # one whose build failed: the ones built with its types run as source
    found, _ = _found(_tree(tmp_path / "d", unbuilt={"intentions"}))
    assert found == {"agent": "agent.py", "intentions": "build", "bodies": "build"}


def test_editing_a_module_whose_types_another_was_built_with_leaves_both_importable(tmp_path):
    """A clone's edited intentions.py: the agent, built with its Intention, runs as its
    source too (compiled, its import failed on the struct's size)."""
    if compiled.built_file(str(ROOT / "asaf_bdi" / "core" / "intentions.py")) is None:
        pytest.skip("the core is not compiled here")
    shutil.copytree(Path(compiled.__file__).parent, tmp_path / "asaf_bdi",
                    ignore=shutil.ignore_patterns("__pycache__", "*.c"))
    with open(tmp_path / "asaf_bdi" / "core" / "intentions.py", "a") as f:
        f.write("\n# an edit\n")
    code = ("import asaf_bdi.compiled as c; from asaf_bdi.core import agent; "
            "print(' '.join(c.load_all()))")
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(tmp_path),
                                             ASAF_BDI_PURE=""))
    assert run.returncode == 0, run.stderr[-3000:]
    in_use = run.stdout.split()
    assert "asaf_bdi.core.agent" not in in_use and "asaf_bdi.core.intentions" not in in_use
    assert "asaf_bdi.core.bodies" in in_use and "asaf_bdi.asaf.mind" in in_use
    assert "asaf_bdi.core.agent: it was built with the types of asaf_bdi.core.intentions" \
        in run.stderr
