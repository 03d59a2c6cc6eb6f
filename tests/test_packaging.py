"""The wheel carries everything a user needs: grammar, plans, schema, manifests, data.

Installed outside the source tree, the package finds its grammar and plans by itself.
"""

from __future__ import annotations

import importlib.machinery
import os
import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

NEEDED = ["asaf_bdi/grammar/asaf.lark", "asaf_bdi/plans/examples/elbow_guard.plan",
          "asaf_bdi/plans/examples/online-push-1.csv", "asaf_bdi/schema/trace.schema.json",
          "asaf_bdi/plugins/replay.yaml", "asaf_bdi/data/thesis_trials.csv",
          "asaf_bdi/data/predefined.json"]


def test_wheel_installs_and_works_outside_the_source_tree(tmp_path):
    import shutil
    wheels = tmp_path / "wheels"
    egg_info = REPO / "asaf_bdi.egg-info"
    made_egg_info = not egg_info.exists()
    try:
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                        "--no-build-isolation", "-w", str(wheels), str(REPO)], check=True,
                       capture_output=True)
    finally:
        # the build's metadata in the checkout would stand before the editable install's
        # for a process started there (its entry points, from this moment on)
        if made_egg_info:
            shutil.rmtree(egg_info, ignore_errors=True)
    (wheel,) = wheels.glob("asaf_bdi-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for needed in NEEDED:
        assert needed in names, needed
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(wheel)], check=True, capture_output=True)
    probe = ("import asaf_bdi, sys\n"
             "from asaf_bdi.resources import shipped\n"
             "from asaf_bdi.cli import main\n"
             "assert asaf_bdi.__file__.startswith(sys.argv[1]), asaf_bdi.__file__\n"
             "assert str(shipped('grammar', 'asaf.lark')).startswith(sys.argv[1])\n"
             "sys.exit(main(['check', str(shipped('plans', 'examples', 'elbow_guard.plan'))]))\n")
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run([sys.executable, "-c", probe, str(target)], cwd=tmp_path, env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "ok:" in proc.stdout
    # the compiled core, where this machine built it into the wheel, runs as installed
    built = [n for n in names if n.startswith("asaf_bdi/core/agent.") and n.endswith(
        tuple(importlib.machinery.EXTENSION_SUFFIXES))]
    if built:
        probe = "import asaf_bdi.compiled as c; print(len(c.load_all()), len(c.MODULES))"
        proc = subprocess.run([sys.executable, "-W", "error", "-c", probe], cwd=tmp_path,
                              env=env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        used, total = proc.stdout.split()
        assert used == total, proc.stdout


def _tracked(*suffixes):
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True,
                           check=True).stdout.split()
    return [REPO / f for f in files if f.endswith(suffixes) and (REPO / f).is_file()]


def test_no_doc_or_docstring_points_outside_the_repository():
    import re
    outside = re.compile(r"\.\./(shared|spec|seed|data)\b|asaf-rules|ASAF rules|"
                         r"\bof the rules\b")
    found = [f"{p.relative_to(REPO)}:{n}: {line.strip()}"
             for p in _tracked(".py", ".md", ".plan", ".yaml", ".json", ".lark", ".toml")
             for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if outside.search(line) and p.name != "test_packaging.py"]
    assert found == []


def test_every_relative_link_in_the_docs_leads_to_a_file_in_the_repository():
    import re
    link = re.compile(r"\]\(([^)#\s]+)(#[^)]*)?\)")
    broken = []
    for page in _tracked(".md"):
        for target, _ in link.findall(page.read_text(encoding="utf-8")):
            if "://" in target or target.startswith("mailto:"):
                continue
            path = (page.parent / target).resolve()
            if not path.exists() or REPO not in path.parents and path != REPO:
                broken.append(f"{page.relative_to(REPO)}: {target}")
    assert broken == []
