"""The replay sensor: recorded joint readings from a CSV file, fed as percepts.

A CSV needs the columns ``seq,time_s,value_rad``; ``trial`` and ``joint`` are used when
present and every other column is ignored. An empty ``time_s`` means the nominal 0.52 s
period (Table 6.10). A reading the sensor could not have produced (not a number, empty,
infinite) becomes a *special* belief, not an error. A malformed file is an error with
its ``file:line``.
"""

from __future__ import annotations

import csv
import io
import math
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional

from ..resources import shipped
from .manifest import declare, load_manifest

NOMINAL_PERIOD_S = 0.52  # Table 6.10: the thesis's average sampling interval
REQUIRED = ("seq", "time_s", "value_rad")
MAX_SEQ = 2 ** 63 - 1  # what the database (SQLite's INTEGER) can store
MANIFEST = Path(__file__).with_name("replay.yaml")


class ReplayError(Exception):
    """A CSV that cannot be replayed; the message starts with ``file:line``."""


@dataclass(frozen=True)
class Reading:
    seq: int
    time: float
    value: float
    joint: str
    line: int

    @property
    def special(self) -> bool:
        return not math.isfinite(self.value)


def _number(text: str, what: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ReplayError(f"{where}: {what} {text!r} is not a number") from None


def nominal_time(seq: int, anchor: Optional[tuple]) -> float:
    """The sensing time of a reading recorded without one: nominal periods (Table 6.10)
    after the last reading that had a time, ``anchor = (seq, time)``; from 0 at seq 1
    when none had."""
    anchor_seq, anchor_time = anchor if anchor is not None else (1, 0.0)
    return anchor_time + NOMINAL_PERIOD_S * (seq - anchor_seq)


def readings_from_rows(rows, joint: str) -> list[Reading]:
    """Readings from (seq, time or None, value) rows, e.g. a trial from the database."""
    out, anchor = [], None
    for seq, t, v in rows:
        if t is None:
            t = nominal_time(seq, anchor)
        else:
            anchor = (seq, t)
        out.append(Reading(seq, t, math.nan if v is None else v, joint, 0))
    return out


def load_readings(path, trial: Optional[str] = None, joint: Optional[str] = None,
                  default_joint: str = "joint") -> list[Reading]:
    """Readings of a CSV. The joint is ``joint``, else the row's joint column, else
    ``default_joint``."""
    path = Path(path)
    try:
        if not stat.S_ISREG(path.stat().st_mode):
            raise ReplayError(f"{path}: not a regular file (a folder, FIFO or device is not "
                              f"read); expected a CSV file")
        data = path.read_bytes()
    except (OSError, ValueError) as err:
        raise ReplayError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") \
            from None
    try:
        text = data.decode("utf-8-sig")  # a byte order mark is not part of the header
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise ReplayError(f"{path}:{line}: not UTF-8 text (byte {err.start}); save the CSV "
                          f"as UTF-8") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    rows = []
    try:
        for row in reader:
            rows.append(row)
    except csv.Error as err:
        raise ReplayError(f"{path}:{reader.line_num}: not a readable CSV line: {err}") from None
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise ReplayError(f"{path}:1: the file is empty; expected a header with "
                          f"{','.join(REQUIRED)}")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise ReplayError(f"{path}:1: missing column(s) {', '.join(missing)}; "
                          f"expected at least {','.join(REQUIRED)}")
    col = {name: header.index(name) for name in header}
    body = [(n, r) for n, r in enumerate(rows[1:], start=2) if any(c.strip() for c in r)]
    if "trial" in col:
        trials = list(dict.fromkeys(r[col["trial"]] for _, r in body if len(r) > col["trial"]))
        if trial is None and len(trials) > 1:
            raise ReplayError(f"{path}:1: the file holds {len(trials)} trials; choose one with "
                              f"--trial ({', '.join(trials[:6])}{', ...' if len(trials) > 6 else ''})")
        if trial is not None:
            if trial not in trials:
                raise ReplayError(f"{path}: no trial {trial!r} in the file")
            body = [(n, r) for n, r in body if r[col["trial"]] == trial]
    elif trial is not None:
        raise ReplayError(f"{path}:1: --trial given but the file has no trial column")
    if not body:
        raise ReplayError(f"{path}:2: the file has a header but no readings")
    out: list[Reading] = []
    last_seq, last_time, anchor = None, None, None
    for lineno, row in body:
        where = f"{path}:{lineno}"
        if len(row) < len(header):
            raise ReplayError(f"{where}: {len(row)} field(s), the header has {len(header)}")
        seq_text = row[col["seq"]].strip()
        try:
            seq = int(seq_text) if len(seq_text) <= 20 else None
        except ValueError:
            raise ReplayError(f"{where}: seq {seq_text!r} is not a whole number") from None
        if seq is None or not 0 <= seq <= MAX_SEQ:
            raise ReplayError(f"{where}: seq {seq_text[:24]!r} is out of range: a seq is a "
                              f"whole number from 0 to {MAX_SEQ}")
        if last_seq is not None and seq <= last_seq:
            word = "repeats" if seq == last_seq else "goes back from"
            raise ReplayError(f"{where}: seq {seq} {word} seq {last_seq}; seq must increase")
        t_text = row[col["time_s"]].strip()
        if t_text:
            t = _number(t_text, "time_s", where)
            if not math.isfinite(t) or (last_time is not None and t < last_time):
                raise ReplayError(f"{where}: time_s {t_text} goes back in time or is not finite")
            anchor = (seq, t)
        else:
            t = nominal_time(seq, anchor)
        v_text = row[col["value_rad"]].strip()
        value = _number(v_text, "value_rad", where) if v_text else math.nan
        name = joint or (row[col["joint"]].strip() if "joint" in col else "") or default_joint
        out.append(Reading(seq, t, value, name, lineno))
        last_seq, last_time = seq, t
    return out


def feed(agent, readings: Iterable[Reading], max_cycles: int = 10_000, on_reading=None) -> int:
    """The offline scenario: each reading becomes a percept, then the mind runs until idle.
    Returns the number of cycles run."""
    cycles = 0
    for r in readings:
        state = "special" if r.special else "current"
        agent.push_percept("joint", (r.joint, r.value, r.time), state=state, time=r.time)
        cycles += agent.run_until_idle(max_cycles)
        if on_reading is not None:
            on_reading(r)
    return cycles


def default_data() -> Path:
    """The embedded example: online push trial 1 of the thesis (Table 6.11)."""
    return shipped("plans", "examples", "online-push-1.csv")


class ReplayPlugin:
    name = "replay"
    manifest_path = MANIFEST

    def declare(self, registry) -> None:
        declare(registry, load_manifest(self.manifest_path))

    def bind(self, registry) -> None:
        """The replay robot has no motors: a stiffness command is recorded as a belief
        (and in the trace). Its sensor is driven by :func:`feed`."""
        registry.bind("body.set_stiffness", _set_stiffness)


def _set_stiffness(ctx, chain, stiffness):
    from ..plugins.registry import ActionError
    if not 0.0 <= stiffness <= 1.0:
        raise ActionError(f"stiffness must be from 0 to 1, not {stiffness}")
    ctx.agent.believe("stiffness", (chain, float(stiffness)))


plugin = ReplayPlugin()
