"""The replay sensor: recorded joint readings from a CSV file, fed as percepts.

A CSV needs the columns ``seq,time_s,value_rad``; ``trial`` and ``joint`` are used when
present and every other column is ignored. An empty ``time_s`` means the nominal 0.52 s
period (Table 6.10). A reading the sensor could not have produced (not a number, empty,
infinite) becomes a *special* belief, not an error. A malformed file is an error with
its ``file:line``.
"""

from __future__ import annotations

import csv
import math
import stat
from pathlib import Path
from typing import Iterable, NamedTuple, Optional

from ..resources import shipped
from .manifest import declare, load_manifest

NOMINAL_PERIOD_S = 0.52  # Table 6.10: the thesis's average sampling interval
REQUIRED = ("seq", "time_s", "value_rad")
MAX_SEQ = 2 ** 63 - 1  # what the database (SQLite's INTEGER) can store
MAX_COLUMNS = 64  # a header wider than this is refused (a recording has 3 to 5 columns)
MANIFEST = Path(__file__).with_name("replay.yaml")


class ReplayError(Exception):
    """A CSV that cannot be replayed; the message starts with ``file:line``."""


class Reading(NamedTuple):
    seq: int
    time: float
    value: float
    joint: str
    line: int
    # what a protocol.Reading has besides: a recorded reading says nothing of the motor's
    # motion, and goes to the episode's (one) mind
    moving = None
    mind = ""

    @property
    def special(self) -> bool:
        return not math.isfinite(self.value)


def _blank(cell: str, what: str, path, lineno: int) -> None:
    """Nothing for a cell of spaces only (a missing number); for any other cell that
    ``float()`` refused, a ReplayError."""
    text = cell.strip()
    if text:
        raise _not_a_number(text, what, path, lineno) from None


def _not_a_number(text: str, what: str, path, lineno: int) -> ReplayError:
    """The error for a cell that ``float()`` refused."""
    return ReplayError(f"{path}:{lineno}: {what} {text!r} is not a number")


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


# the joint of a CSV that names none, for every command and the API alike: the thesis's
# non-empathy trials' (`run --sensor replay`, `replay`, `test`)
DEFAULT_JOINT = "RElbowRoll"


def load_readings(path, trial: Optional[str] = None, joint: Optional[str] = None,
                  default_joint: str = DEFAULT_JOINT) -> list[Reading]:
    """Readings of a CSV. The joint is ``joint``, else the row's joint column, else
    ``default_joint``. Every error names its ``file:line``."""
    return list(CsvReadings(path, trial, joint, default_joint))


class CsvReadings:
    """The readings of a CSV, read as a stream: memory stays flat however long the file.
    Creating it reads the file to check it whole (every error is raised before the first
    reading is used) and to count it, once more first for its trial ids when it has a
    trial column; iterating reads it again."""

    SAMPLE = 10_000  # readings whose intervals give the sampling period

    def __init__(self, path, trial: Optional[str] = None, joint: Optional[str] = None,
                 default_joint: str = DEFAULT_JOINT):
        self.path = Path(path)
        self.trial, self.joint, self.default_joint = trial, joint, default_joint
        try:
            if not stat.S_ISREG(self.path.stat().st_mode):
                raise ReplayError(f"{self.path}: not a regular file (a folder, FIFO or device "
                                  f"is not read); expected a CSV file")
        except (OSError, ValueError) as err:
            raise ReplayError(f"{self.path}: cannot read: "
                              f"{getattr(err, 'strerror', None) or err}") from None
        trials = self._trials()
        if trial is None and len(trials) > 1:
            names = list(trials)
            raise ReplayError(f"{self.path}:1: the file holds {len(trials)} trials; choose one "
                              f"with --trial ({', '.join(names[:6])}"
                              f"{', ...' if len(trials) > 6 else ''})")
        if trial is not None and trial not in trials:
            raise ReplayError(f"{self.path}: no trial {trial!r} in the file")
        count, sample, most = 0, [], self.SAMPLE
        for r in self:
            count += 1
            if count <= most:
                sample.append(r.time)
        self.count = count
        if not count:
            raise ReplayError(f"{self.path}:2: the file has a header but no readings")
        self.sampling_s = median_interval(sample)

    def __len__(self) -> int:
        return self.count

    def _lines(self):
        """(line number, row) of the body, after the header; and the column map first."""
        try:
            handle = self.path.open(newline="", encoding="utf-8-sig")  # a BOM is no header
        except OSError as err:
            raise ReplayError(f"{self.path}: cannot read: {err.strerror or err}") from None
        with handle:
            reader = csv.reader(handle)
            try:
                header = next(reader, None)
                if header is None or not any(cell.strip() for cell in header):
                    raise ReplayError(f"{self.path}:1: the file is empty; expected a header "
                                      f"with {','.join(REQUIRED)}")
                if len(header) > MAX_COLUMNS:
                    raise ReplayError(f"{self.path}:1: the header has {len(header)} columns; "
                                      f"a readings file has at most {MAX_COLUMNS} (it needs "
                                      f"{','.join(REQUIRED)}, and trial and joint if it "
                                      "holds several)")
                header = [h.strip() for h in header]
                missing = [c for c in REQUIRED if c not in header]
                if missing:
                    raise ReplayError(f"{self.path}:1: missing column(s) {', '.join(missing)}; "
                                      f"expected at least {','.join(REQUIRED)}")
                yield None, header
                for row in reader:
                    # a blank line is skipped: csv gives [] for it, or cells of spaces
                    if row and ((row[0] and not row[0].isspace())
                                or any(c.strip() for c in row)):
                        yield reader.line_num, row
            except UnicodeDecodeError as err:
                raise ReplayError(f"{self.path}:{_bad_line(self.path)}: not UTF-8 text "
                                  f"({err.reason}); save the CSV as UTF-8") from None
            except csv.Error as err:
                raise ReplayError(f"{self.path}:{reader.line_num}: not a readable CSV line: "
                                  f"{err}") from None

    def _trials(self) -> dict:
        lines = self._lines()
        _, header = next(lines)
        if "trial" not in header:
            if self.trial is not None:
                raise ReplayError(f"{self.path}:1: --trial given but the file has no trial "
                                  f"column")
            return {}  # the counting pass reads the rest, and raises what is wrong in it
        k = header.index("trial")
        return dict.fromkeys(r[k] for _, r in lines if len(r) > k)

    def __iter__(self):
        lines = self._lines()
        _, header = next(lines)
        col: dict = {}
        for i, name in enumerate(header):  # a name given twice: its first column
            col.setdefault(name, i)
        k = col.get("trial")
        i_seq, i_time, i_value = col["seq"], col["time_s"], col["value_rad"]
        i_joint = col.get("joint")
        width, path, trial, joint = len(header), self.path, self.trial, self.joint
        last_seq, last_time, anchor = None, None, None
        isfinite, make = math.isfinite, tuple.__new__  # a Reading without its __new__ call
        for lineno, row in lines:
            if trial is not None and (len(row) <= k or row[k] != trial):
                continue
            if len(row) < width:
                raise ReplayError(f"{path}:{lineno}: {len(row)} field(s), the header has "
                                  f"{width}")
            text = row[i_seq]
            if len(text) < 19 and text.isdigit() and text.isascii():  # the usual: 0-9 only
                seq = int(text)
            else:  # spaces, signs, other digits, or too long: checked there
                seq = _seq(text.strip(), path, lineno)
            if last_seq is not None and seq <= last_seq:
                word = "repeats" if seq == last_seq else "goes back from"
                raise ReplayError(f"{path}:{lineno}: seq {seq} {word} seq {last_seq}; seq "
                                  f"must increase")
            # float() reads a number with spaces around it as strip() would leave it; a
            # blank cell (empty, or spaces only) is a missing time or value
            cell, t = row[i_time], None
            if cell:
                try:
                    t = float(cell)
                except ValueError:
                    _blank(cell, "time_s", path, lineno)
            if t is not None:
                if not isfinite(t) or (last_time is not None and t < last_time):
                    raise ReplayError(f"{path}:{lineno}: time_s {cell.strip()} goes back in "
                                      f"time or is not finite")
                anchor = (seq, t)
            else:
                t = nominal_time(seq, anchor)
            cell, value = row[i_value], math.nan
            if cell:
                try:
                    value = float(cell)
                except ValueError:
                    _blank(cell, "value_rad", path, lineno)
            name = joint or (row[i_joint].strip() if i_joint is not None else "") \
                or self.default_joint
            yield make(Reading, (seq, t, value, name, lineno))
            last_seq, last_time = seq, t


def median_interval(times) -> Optional[float]:
    """The median interval between successive times that move on (the sampling period of
    a recording); None with fewer than two."""
    gaps, last = [], None
    for t in times:
        if last is not None and t > last:
            gaps.append(t - last)
        last = t
    gaps.sort()
    return gaps[len(gaps) // 2] if gaps else None


def _seq(text: str, path, lineno: int) -> int:
    try:
        seq = int(text) if len(text) <= 20 else None
    except ValueError:
        raise ReplayError(f"{path}:{lineno}: seq {text!r} is not a whole number") from None
    if seq is None or not 0 <= seq <= MAX_SEQ:
        raise ReplayError(f"{path}:{lineno}: seq {text[:24]!r} is out of range: a seq is a "
                          f"whole number from 0 to {MAX_SEQ}")
    return seq


def _bad_line(path: Path) -> int:
    """The line of the first byte that is not UTF-8 (read in binary, line by line)."""
    with path.open("rb") as fh:
        for n, raw in enumerate(fh, start=1):
            try:
                raw.decode("utf-8")
            except UnicodeDecodeError:
                return n
    return 1


def to_csv(rows) -> str:
    """Readings as the CSV this module reads: ``(seq, time, value, joint)`` rows; a value
    that is None or not finite (a special reading) is left empty, numbers are written
    exactly (repr), and the joint column is there only when the rows name more than one."""
    rows = list(rows)
    many = len({r[3] for r in rows}) > 1
    lines = [",".join(REQUIRED + (("joint",) if many else ()))]
    for seq, t, v, joint in rows:
        cell = "" if v is None or not math.isfinite(v) else repr(float(v))
        lines.append(f"{seq},{float(t)!r},{cell}" + (f",{joint}" if many else ""))
    return "\n".join(lines) + "\n"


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
    """The embedded example: online push trial 1 of the thesis (its readings: Table 6.8)."""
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
    from ..core.registry import ActionError
    if not 0.0 <= stiffness <= 1.0:
        raise ActionError(f"stiffness must be from 0 to 1, not {stiffness}")
    ctx.agent.believe("stiffness", (chain, float(stiffness)))


plugin = ReplayPlugin()
