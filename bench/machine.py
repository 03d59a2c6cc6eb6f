"""What the benchmarks print about the machine they ran on, and how they find the
project's interpreter when started with another."""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def use_project_python(script: str) -> None:
    """Run ``script`` again with the project's venv when this Python lacks asaf_bdi."""
    try:
        import asaf_bdi  # noqa: F401
    except ImportError:
        venv_python = REPO / ".venv" / "bin" / "python"
        if venv_python.exists() and Path(sys.executable).resolve() != venv_python.resolve():
            os.execv(str(venv_python), [str(venv_python), script, *sys.argv[1:]])
        sys.exit(f"{Path(script).name}: asaf_bdi is not importable; run `make test` first")


def machine() -> str:
    """CPU model, cores, system and Python, on one line."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"CPython {platform.python_version()}")
