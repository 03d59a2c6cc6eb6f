"""What the benchmarks share: the line they print about the machine, how they find the
project's interpreter when started with another, and instruction counts by valgrind's
callgrind (which the machine's speed does not move)."""

from __future__ import annotations

import os
import platform
import re
import shutil
import subprocess
import sys
import time
from contextlib import contextmanager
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
            f"CPython {platform.python_version()}, {core_build()}")


def core_build() -> str:
    """How the modules asaf_bdi/compiled.py lists run here: how many of them compiled."""
    from asaf_bdi import compiled
    n, total = len(compiled.load_all()), len(compiled.MODULES)
    return f"{n} of {total} modules compiled" + ("" if n == total else
                                                  ", the rest running as Python source")


def have_callgrind() -> bool:
    """Whether valgrind is installed; when not, say how to get it."""
    if shutil.which("valgrind") is not None:
        return True
    print("counting instructions needs valgrind (its callgrind tool); install it "
          "(Debian/Ubuntu: apt install valgrind)", file=sys.stderr)
    return False


# The environment a count runs in: str hashes seeded, and numpy's OpenBLAS with no
# threads of its own. At numpy's import OpenBLAS starts a thread a core that spins a
# while; callgrind counts its spinning, and how much it spins follows the threads'
# timing: a replay of 2 readings counted 1,733.5 and 1,739.5 million instructions in two
# runs, and 1,703.2 million both times with OPENBLAS_NUM_THREADS=1 (2026-12-21).
COUNT_ENV = {"PYTHONHASHSEED": "0", "OPENBLAS_NUM_THREADS": "1"}


def _valgrind(argv: list, children: bool, out_file: str) -> tuple:
    """Run ``argv`` under callgrind in COUNT_ENV, its profiles to ``out_file``: (what
    valgrind printed, the pid of the command's own process)."""
    env = dict(os.environ, **COUNT_ENV)
    out = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}",
                          f"--trace-children={'yes' if children else 'no'}", *argv],
                         capture_output=True, text=True, env=env)
    first = re.search(r"==(\d+)==", out.stderr)
    if out.returncode != 0 or first is None:
        raise SystemExit(f"callgrind failed on {' '.join(argv)}:\n{out.stderr[-2000:]}")
    return out.stderr, first.group(1)


def callgrind(argv: list, children: bool = False) -> list:
    """The instructions callgrind counts running ``argv`` (in COUNT_ENV): the command's
    own process first, then, with ``children``, each process it started, in the order
    they ended."""
    printed, own = _valgrind(argv, children, "/dev/null")
    counts = re.findall(r"==(\d+)== Collected\s*:\s*(\d+)", printed)
    if not counts:
        raise SystemExit(f"callgrind counted nothing of {' '.join(argv)}:\n{printed[-2000:]}")
    return [int(n) for pid, n in counts if pid == own] + \
        [int(n) for pid, n in counts if pid != own]


def callgrind_split(argv: list, parts: dict, children: bool = False) -> dict:
    """Run ``argv`` under callgrind (in COUNT_ENV) and return, for each ``name:
    regex`` of ``parts``, the instructions of the C functions of the command's own
    process whose names match it, each inclusive of what it calls, summed (so a
    pattern is to match functions that do not call one another); "all": the whole of
    the command's own process; with ``children``, "children": every process it started,
    summed. A compiled module's function is named after its Python name
    (``MindCore.perceive`` in ``__pyx_pw_..._MindCore_21perceive``); a function that
    ran as Python source has no name of its own here and counts in no part."""
    import tempfile
    if shutil.which("callgrind_annotate") is None:
        raise SystemExit("splitting a count needs callgrind_annotate (it comes with valgrind)")
    with tempfile.TemporaryDirectory() as tmp:
        _, own = _valgrind(argv, children, f"{tmp}/cg.%p")
        got = dict.fromkeys(parts, 0)
        got["all"], got["children"] = 0, 0
        for f in Path(tmp).glob("cg.*"):
            text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100",
                                   str(f)], capture_output=True, text=True).stdout
            rows = [(int(m.group(1).replace(",", "")), m.group(2)) for m in re.finditer(
                r"^\s*([\d,]+) \([^)]*\)\s+(\S+)", text, re.M)]
            total = next((n for n, name in rows if name == "PROGRAM"), 0)
            if not f.name.endswith("." + own):
                got["children"] += total
                continue
            got["all"] = total
            for name, pattern in parts.items():
                # one figure a function: its outermost level when it recursed ('2, ...)
                best: dict = {}
                for n, fn in rows:
                    base = fn.split(":")[-1].split("'")[0]
                    if re.search(pattern, base):
                        best[base] = max(best.get(base, 0), n)
                got[name] = sum(best.values())
    return got


def counted_per(commands: dict, more: int, fewer: int, children: bool = False,
                count=callgrind) -> dict:
    """For each ``name: argv_for(n)`` of ``commands``, its instructions per unit of n:
    a run of ``more`` less a run of ``fewer`` (the set-up cancels out), divided by the
    difference. ``count(argv, children)`` counts a run: by default ``callgrind``, a list,
    the command's own process first; a dict (``callgrind_split``) is subtracted key by
    key. The runs go two at a time, a core each."""
    from concurrent.futures import ThreadPoolExecutor
    runs = [(name, n) for name in commands for n in (more, fewer)]
    print(f"counting {len(runs)} runs under callgrind ...", file=sys.stderr, flush=True)
    with ThreadPoolExecutor(max_workers=2) as pool:
        got = dict(zip(runs, pool.map(lambda r: count(commands[r[0]](r[1]), children),
                                      runs)))
    per = {}
    for name in commands:
        a, b = got[(name, more)], got[(name, fewer)]
        per[name] = ({k: (a[k] - b[k]) / (more - fewer) for k in a} if isinstance(a, dict)
                     else [(x - y) / (more - fewer) for x, y in zip(a, b)])
    return per


@contextmanager
def watching(cls, name: str, note):
    """``cls.name`` wrapped for the ``with`` block: ``note(start, end)`` after each call.
    (bench/asaf_cycle.py: RobotMind.perceive gives each reading's decision, Database.flush
    when the writer had committed every reading; bench/sim_run.py: where a reading's
    time goes)."""
    method, clock = getattr(cls, name), time.perf_counter

    def watched(obj, *args, **kw):
        t = clock()
        out = method(obj, *args, **kw)
        note(t, clock())
        return out
    setattr(cls, name, watched)
    try:
        yield
    finally:
        setattr(cls, name, method)
