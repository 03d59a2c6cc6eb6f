"""Thesis-style reports of a stored run (Ch. 6): the tables as Markdown and HTML, and PNG
plots of the joint data against the predictions (like Figs. 6.1-6.25).

Tables:
1. Joint and prediction data: one column per prediction cycle k, the H predictions made
   at k standing in the rows of the readings they predict (the layout of Table 6.59).
2. Prediction error: 100 * |p - d| per prediction (the thesis prints it with a "%",
   Table 6.14), one row a prediction cycle; by reading, with the thesis's Std D(σ), in
   the timing tables (interval_tables).
3. Pain activation: belief, synthetic pain, warning; for the Pain Matrix, its values.
4. The Robot Mind's recommendation: mind state, CDV and region, goals and intentions.
"""

from __future__ import annotations

import html
import json
import statistics
from pathlib import Path
from typing import Optional

from .asaf.actions import reassessment_text
from .asaf.config import thesis_figures
from .plot import figure, label


def _f(v, digits: int = 5) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


class Table:
    def __init__(self, title: str, header: list, rows: list, note: str = ""):
        self.title, self.header, self.rows, self.note = title, header, rows, note

    def markdown(self) -> str:
        out = [f"## {self.title}", ""]
        if self.note:
            out += [self.note, ""]
        out.append("| " + " | ".join(self.header) + " |")
        out.append("|" + "|".join("---" for _ in self.header) + "|")
        for r in self.rows:
            out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
        return "\n".join(out) + "\n"

    def html(self) -> str:
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in self.header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                       for r in self.rows)
        note = f"<p>{html.escape(self.note)}</p>" if self.note else ""
        return f"<h2>{html.escape(self.title)}</h2>{note}<table><tr>{head}</tr>{body}</table>"


MAX_ROWS = 60  # a longer run shows its eventful readings and the ones just before them


def _gather(db, run: dict):
    """What the tables and the plot show, read from the database: all of a short run; of
    a long one, the readings with a warning, pain or an action (the first MAX_ROWS) and
    the ten before the first of them. Only those are read, so a report of any length
    fits in memory. A run that monitored several joints shows its own joint's readings
    (runs.joint) and says which others it stored."""
    run_id = run["id"]
    joints = db.joints(run_id)
    joint = run.get("joint") if len(joints) > 1 else None
    total, last = db.readings(run_id, joint)
    seqs, omitted = None, ""
    if total > MAX_ROWS:
        eventful = db.eventful(run_id, MAX_ROWS, joint)
        first = eventful[0] if eventful else last
        seqs = set(eventful) | set(range(first - 10, first + 1))
    beliefs = db.rows("beliefs", run_id, seqs, joint)
    if seqs is not None:
        omitted = (f"{total - len(beliefs)} of {total} readings without warning, pain or "
                   f"action are left out.")
    if joint is not None:
        others = ", ".join(j for j in joints if j != joint)
        omitted = (omitted + " " if omitted else "") + (
            f"The run also monitored {others}; these tables show {joint}.")
    preds: dict = {}
    for p in db.rows("predictions", run_id, seqs, joint):
        preds.setdefault(p["seq"], []).append(p)
    pain: dict = {}
    for p in db.rows("pain", run_id, seqs, joint):
        pain.setdefault(p["seq"], []).append(f"{p['class']} {p['code']} {p['level']}")
    recs = {r["seq"]: r for r in db.rows("recommendations", run_id, seqs, joint)}
    goals: dict = {}
    for g in db.rows("goals", run_id, seqs, joint):
        goals.setdefault(g["seq"], []).append(g["goal"])
    actions: dict = {}
    for a in db.rows("actions", run_id, seqs, joint):
        if a["status"] != "dispatched":
            args = ", ".join(json.dumps(x) for x in json.loads(a["args"]))
            actions.setdefault(a["seq"], []).append(f"{a['name']}({args})")
    return beliefs, preds, pain, recs, goals, actions, omitted


def _ahead(beliefs, preds):
    """A function (cycle k, prediction) -> the seq of the reading it predicts: k plus its
    time ahead in sampling intervals (one prediction period is one reading at the thesis's
    0.52 s, several at 10 ms)."""
    times = {b["seq"]: b["time_s"] for b in beliefs}
    gaps = [times[q] - times[q - 1] for q in times if q - 1 in times]
    dt = statistics.median(gaps) if gaps else None

    def seq_of(k, p):
        if dt is None or dt <= 0 or k not in times:
            return k + p["step"]
        return k + max(1, round((p["time_s"] - times[k]) / dt))
    return seq_of


def tables(db, run: dict, data=None) -> list[Table]:
    """``data``: what _gather read, when the caller has it already."""
    beliefs, preds, pain, recs, goals, actions, omitted = data or _gather(db, run)
    shown = {b["seq"] for b in beliefs}
    preds = {k: v for k, v in preds.items() if k in shown}
    data = {b["seq"]: b["value"] for b in beliefs}
    cycles = sorted(preds)
    seq_of = _ahead(beliefs, preds)
    aimed = {(k, seq_of(k, p)): p for k in cycles for p in preds[k]}
    targets = {q for _, q in aimed}
    rows = []
    for seq in sorted(shown | targets):
        row = [seq, _f(data.get(seq))]
        for k in cycles:
            p = aimed.get((k, seq))
            row.append(_f(p["value"]) if p else "")
        rows.append(row)
    t1 = Table("Joint and prediction data", ["N", "Data"] + [str(k) for k in cycles], rows,
               "Each column k holds the predictions made at reading k, in the rows they predict.")

    err_rows = []
    for k in cycles:
        errs = [100 * abs(p["value"] - data[seq_of(k, p)]) for p in preds[k]
                if data.get(seq_of(k, p)) is not None]
        err_rows.append([k] + [f"{e:.2f}%" for e in errs] + [""] * (len(preds[k]) - len(errs)))
    horizon = max((len(v) for v in preds.values()), default=4)
    t2 = Table("Prediction error", ["cycle"] + [f"p{j}" for j in range(1, horizon + 1)],
               err_rows,
               "100 * |prediction - reading| in radians, printed with a % as the thesis does; "
               "blank where no reading came. The thesis's Std D(σ) is by reading: see the "
               "prediction error by reading.")

    pm = run["model"] == "pain_matrix"
    head = ["N", "Data", "Belief", "Pain", "Warning", "Danger interval"]
    if pm:
        head += ["PainOrg", "SigDist", "Consciousness Modifier", "Response", "Danger"]
    rows = []
    for b in beliefs:
        seq = b["seq"]
        r = recs.get(seq, {})
        row = [seq, _f(b["value"]), b["state"] + (f" ({b['special']})" if b["special"] else ""),
               "; ".join(pain.get(seq, [])) or "-", (r.get("warning") or "").replace("_", " "),
               r.get("interval") or ""]
        if pm:
            row += [_f(r.get("painorg"), 7), _f(r.get("sigdist"), 9),
                    r.get("consciousness_modifier") or "-", r.get("response") or "-",
                    ", ".join(p["danger"] for p in preds.get(seq, [])) or "-"]
        rows.append(row)
    t3 = Table(("Pain Matrix" if pm else "SPD") + " activation", head, rows, omitted)

    rows = []
    for b in beliefs:
        seq = b["seq"]
        r = recs.get(seq, {})
        notes = json.loads(r["reassessment"]) if r.get("reassessment") else []
        rows.append([seq, r.get("mind_state", ""), r.get("cdv", ""), r.get("region", ""),
                     "; ".join(goals.get(seq, [])) or "-", "; ".join(actions.get(seq, [])) or "-",
                     "; ".join(map(reassessment_text, notes)) or "-",
                     "Stop Now" if r.get("stop_now") else ""])
    t4 = Table("Robot Mind recommendation (Goals and Intentions)",
               ["N", "Mind state", "CDV", "Region", "Goals", "Intentions (actions)",
                "First recommendation", ""], rows,
               (omitted + " " if omitted else "") + "First recommendation: what the plans "
               "held of a model's recommendation without acting on it, and how a later "
               "reading reassessed it (Sec. 4.1.3).")
    printed = thesis_figures()
    return [t1, t2, t3, t4] + interval_tables(beliefs, preds, run.get("trial_id"), printed)


def interval_tables(beliefs, preds, trial_id, printed: dict) -> list:
    """The thesis's timing measures (Tables 6.10-6.11): each reading's interval time, and
    per reading the prediction errors of the cycles that predicted it with the standard
    deviation of its predicted times. The thesis's own figures stand beside them for the
    trials it printed them for."""
    times = {b["seq"]: b["time_s"] for b in beliefs}
    values = {b["seq"]: b["value"] for b in beliefs}
    thesis_int = (printed.get("interval_s") or {}).get(trial_id)
    rows, intervals = [], []
    for seq in sorted(times):
        if seq - 1 not in times:
            continue
        dt = times[seq] - times[seq - 1]
        intervals.append(dt)
        row = [seq, _f(dt, 2)]
        if thesis_int is not None:
            k = seq - 2
            row.append(_f(thesis_int[k], 2) if 0 <= k < len(thesis_int) else "")
        rows.append(row)
    if not rows:
        return []
    # the joint data's change from the reading before and the interval time (Tables
    # 6.12-6.13, Interval Joint Data and Time), beside the thesis's where it printed them
    thesis_joint = ((printed.get("interval_joint") or {}).get(trial_id) or {})
    joint_rows = []
    for seq in sorted(times):
        if seq - 1 not in times:
            continue
        a, b = values.get(seq), values.get(seq - 1)
        change = abs(a - b) if a is not None and b is not None else None
        row = [seq, _f(change, 2), _f(times[seq] - times[seq - 1], 2)]
        if thesis_joint:
            k = seq - 2
            got = thesis_joint["values"][k] if 0 <= k < len(thesis_joint["values"]) else None
            row += [_f(got[0], 2), _f(got[1], 2)] if got else ["", ""]
        joint_rows.append(row)
    joint_head = ["N", "Joint data (rad)", "Time (s)"] + (
        [f"thesis, {thesis_joint['table']}: joint data", "time"] if thesis_joint else [])
    t_joint = Table("Interval joint data and time", joint_head, joint_rows,
                    "How far the joint moved since the reading before, and the time between "
                    "them (Tables 6.12-6.13).")
    avg = ["Average", _f(statistics.fmean(intervals), 2)]
    if thesis_int is not None:
        avg.append(_f(statistics.fmean(thesis_int), 2))
    rows.append(avg)
    head = ["N", "Interval time (s)"] + (["thesis, Table 6.10"] if thesis_int else [])
    t_int = Table("Interval time", head, rows,
                  "The time between a reading and the one before it (Table 6.10).")
    # by reading: the predictions made for it at earlier cycles (each at the reading it
    # predicts, as the other tables place it), and the reading itself
    made: dict = {}  # seq -> [(cycle, value, time)]
    seq_of = _ahead(beliefs, preds)
    for k, ps in preds.items():
        for p in ps:
            made.setdefault(seq_of(k, p), []).append((k, p["value"], p["time_s"]))
    cycles = sorted(preds)
    thesis_sd = {int(k): v for k, v in ((printed.get("time_std_s") or {}).get(trial_id)
                                        or {}).items()}
    thesis_err = (printed.get("error_std_rad") or {}).get(trial_id) or {}
    thesis_err_sd = {int(k): v for k, v in (thesis_err.get("values") or {}).items()}
    depth = max((len(v) + 1 for v in made.values()), default=1)
    wide = len(cycles) > 12
    rows = []
    for seq in sorted(s for s in times if s in preds or s in made):
        got = {k: (v, t) for k, v, t in made.get(seq, [])}
        if seq in preds:  # a cycle of its own: the reading, with no error
            got[seq] = (values[seq], times[seq])
        errs = {k: 100 * abs(v - values[seq]) for k, (v, _) in got.items()
                if values.get(seq) is not None}
        # Std D(σ) as the thesis computes it: the sample standard deviation of the signed
        # errors in radians, the reading's own cycle (an error of 0) among them
        signed = [v - values[seq] for v, _ in got.values() if values.get(seq) is not None]
        ts = [t for _, t in got.values()]
        if wide:  # too many cycles for a column each: the nearest first
            ranked = sorted(errs, reverse=True)
            row = [seq] + [f"{errs[k]:.2f}%" if k in errs else ""
                           for k in (ranked + [None] * depth)[:depth]]
        else:
            row = [seq] + [f"{errs[k]:.2f}%" if k in errs else "" for k in cycles]
        row.append(_f(statistics.stdev(signed), 2) if len(signed) > 1 else "")
        if thesis_err_sd:
            row.append(_f(thesis_err_sd.get(seq), 2) if seq in thesis_err_sd else "")
        row.append(_f(statistics.stdev(ts), 2) if len(ts) > 1 else "")
        if thesis_sd:
            row.append(_f(thesis_sd.get(seq), 2) if seq in thesis_sd else "")
        rows.append(row)
    columns = ([("its own cycle" if j == 0 else f"earlier prediction {j}")
                for j in range(depth)] if wide else [str(k) for k in cycles])
    head = (["Data"] + columns + ["Std D(σ)"]
            + ([f"thesis, {thesis_err['table']}"] if thesis_err_sd else []) + ["Time Std D(σ)"]
            + (["thesis, Table 6.11"] if thesis_sd else []))
    t_pred = Table("Prediction error and predicted-time deviation by reading", head, rows,
                   "Each row is a reading; each column a prediction cycle that predicted it "
                   "(and its own cycle, the reading itself). Std D(σ): the sample standard "
                   "deviation of the predictions' signed errors in radians, its own cycle's 0 "
                   "among them (the thesis's, Tables 6.14-6.18). Time Std D(σ): the sample "
                   "standard deviation of the reading's time and the times predicted for it "
                   "(Table 6.11).")
    return [t_int, t_joint, t_pred]


def plot(db, run: dict, path: Path, data=None) -> Path:
    """The joint data and predictions above the mind's attention (its CDV and region after
    each shown reading, the constrained ones marked)."""
    beliefs, preds, _pain, recs, *_ = data or _gather(db, run)
    with figure(path, nrows=2, figsize=(8, 6.5), sharex=True,
                gridspec_kw={"height_ratios": [2.2, 1]}) as (_, (ax, att)):
        _draw_run(ax, db, run, beliefs, preds)
        ax.set_xlabel("")
        shown = [(seq, r) for seq, r in sorted(recs.items()) if r.get("cdv") is not None]
        if shown:
            att.step([q for q, _ in shown], [r["cdv"] for _, r in shown], where="post",
                     color="tab:blue", label="CDV")
            tight = [(q, r["cdv"]) for q, r in shown if r["mind_state"] == "constrained"]
            if tight:
                att.plot(*zip(*tight), "v", color="tab:red", ms=4, ls="none",
                         label="constrained")
        att.set_ylim(0, 150)
        att.set_yticks([12 + 24 * k for k in range(6)], [f"{k + 1}" for k in range(6)])
        label(att, "sequence (reading)", "awareness region", "attention", legend=7)
    return path


def _draw_run(ax, db, run: dict, beliefs, preds) -> None:
    seqs = [b["seq"] for b in beliefs if b["value"] is not None]
    vals = [b["value"] for b in beliefs if b["value"] is not None]
    ax.plot(seqs, vals, "o-", color="black", label="joint data", zorder=3)
    value = {b["seq"]: b["value"] for b in beliefs}
    seq_of = _ahead(beliefs, preds)
    for i, k in enumerate(sorted(preds)):
        xs = [k] + [seq_of(k, p) for p in preds[k]]
        d_k = value.get(k)
        ys = [d_k] + [p["value"] for p in preds[k]]
        ax.plot(xs, ys, "--", marker=".", alpha=0.7, label="predictions" if i == 0 else None)
    sign = -1 if vals and min(vals) < 0 and abs(min(vals)) > abs(max(vals)) else 1
    rows = db.conn.execute("SELECT side, low, medium, high FROM faulty_regions WHERE model = ? "
                           "AND joint = ?", (run["model"], run["joint"])).fetchall()
    for side, low, medium, _high in rows:
        if (side == "negative") == (sign < 0):
            ax.axhline(low, color="orange", lw=1, label=f"faulty region: low {low:g}")
            ax.axhline(medium, color="red", lw=1, label=f"medium {medium:g}")
    if run.get("stop_seq"):
        ax.axvline(run["stop_seq"], color="grey", ls=":", label=f"Stop Now (seq {run['stop_seq']})")
    label(ax, "sequence (reading)", f"{run['joint']} (rad)",
          f"Run {run['id']}: {run['source']}, {run['model'].replace('_', ' ')} model", legend=8)


def plan_library_table(db, run: dict) -> Optional["Table"]:
    """The plans the run ran with (Sec. 4.1.4, Table 4.1): each source file and its
    SHA-256, then every event-goal pair; None for a run that stored none."""
    library = db.plan_library(run["id"])
    if not library["files"]:
        return None
    rows = [["file", f, f"{lines} lines", h[:16]] for f, h, lines in library["files"]]
    rows += [["pair", text, at, f"priority {priority:g}"]
             for text, at, priority in library["pairs"]]
    note = (f"The whole program (SHA-256 {library['sha256'][:16]}) is stored with the run: "
            f"`asaf-bdi replay SOURCE --plan-of {run['id']}` reruns it.")
    return Table("Plan library and event-goal pairs", ("", "what", "where", "hash"), rows, note)


def write_report(db, run: dict, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    data = _gather(db, run)  # read once for the tables and the plot
    ts = tables(db, run, data)
    title = f"Run {run['id']}: {run['source']}"
    meta = (f"model {run['model']}, predictor {run['predictor']}, plan {run['plan']}, seed "
            f"{run['seed']}, initial CDV {run['initial_cdv']}, status {run['status']}"
            + (f", Stop Now at seq {run['stop_seq']}" if run["stop_seq"] else ""))
    png = plot(db, run, out / "joint_predictions.png", data)
    library = plan_library_table(db, run)
    if library is not None:
        ts.append(library)
    md = out / "report.md"
    md.write_text(f"# {title}\n\n{meta}\n\n![joint data and predictions]({png.name})\n\n"
                  + "\n".join(t.markdown() for t in ts))
    page = out / "report.html"
    style = ("body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin-bottom:2em}"
             "td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}th{background:#eee}")
    page.write_text(f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
                    f"</title><style>{style}</style></head><body><h1>{html.escape(title)}</h1>"
                    f"<p>{html.escape(meta)}</p><img src='{png.name}' alt='joint data and "
                    f"predictions'>" + "".join(t.html() for t in ts) + "</body></html>")
    return [md, page, png]


# ---- the internal states over the thesis's trials (Tables 6.30-6.31)

def trial_summary(profile: str = "thesis") -> Table:
    """The Robot Mind's internal state at the end of each of the thesis's 20 SPD trials
    (offline and online, rest and push, trials 1-5), replayed with ``profile``'s plans:
    where prediction started, its first Future Pain, the reading it said Stop Now on and
    why, and its last reading's belief, pain, mind state and awareness region; beside it
    the reading the thesis halted on, where it printed one (Table 6.31)."""
    from .plugins.replay_episode import replay, shipped_trials
    halts = thesis_figures().get("halt_seq") or {}
    rows = []
    for trial_id, trial in shipped_trials().items():
        if trial["model"] != "spd" or trial["scenario"] not in ("offline", "online"):
            continue
        if trial["interaction"] not in ("none", "push") or trial["joint"] != "RElbowRoll":
            continue  # the empathy runs' and the Mediator's own shoulder trials
        records = replay(trial_id, profile=profile).records
        last = records[-1]
        started = next((r["seq"] for r in records if r["predictions"]), None)
        future = next((r["seq"] for r in records if r["warning"] == "future_pain"), None)
        stop = next((r for r in records if r["stop_now"]), None)
        pain = ", ".join(f"{p['class']} {p['code']} {p['level']}" for p in last["pain"])
        printed = halts.get(trial_id, "")
        rows.append([trial_id, len(records), _f(started), "none" if future is None else future,
                     f"{stop['seq']} ({stop['warning']})" if stop else "none",
                     "none" if printed is None else _f(printed),
                     _f(last["value"]), last["belief"], pain or "none",
                     last["mind_state"], _f(last["region"])])
    return Table(f"Internal states over the thesis's SPD trials ({profile} profile)",
                 ["trial", "readings", "prediction start", "first Future Pain", "Stop Now",
                  "thesis halted at (Table 6.31)", "last reading", "belief", "pain",
                  "mind state", "region"], rows,
                 "Each trial replayed until it halts on Stop Now (or its readings end): the "
                 "state of the mind at its last reading. The thesis's halting reading is "
                 "given where the golden tests know it; blank where this project has no "
                 "printed value.")

