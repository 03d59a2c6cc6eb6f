"""The NAO's faults benchmark (``asaf-bdi bench faults``; the safety benchmark is the
framework's, asaf_bdi/safety.py).

Faults: seeded dangerous pushes with each fault of robots/nao/faults.py injected, and
how the mind classified it (SMP 3.1 temporary, 3.2 damaged), how soon, and how the run
went on. Link faults: seeded dangerous pushes with the link to the robot frozen, dropped
or rebooted at several moments of the push, for seeded durations, and whether the arm
entered its faulty region where the link was back in time to protect it (at least
PROTECT_LEAD_S before the same push without the mind enters), and what the mind said
where it was not.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

from asaf_bdi.safety import NOISE_STD  # the benchmarks' sensor noise

from .faults import FAULTS, LINK_FAULTS
from .scenario import Context, Episode, draw_push, run_episode

MODELS = ("spd", "pain_matrix")
# Link faults: when the link fails, as a fraction of the way from the push's start to the
# moment the push without the mind enters the region; how long the robot does not answer
# (s, drawn per episode); and how long before that entry the link must be back for
# protection to count as possible.
LINK_MOMENTS = (0.0, 0.25, 0.5, 0.75)
LINK_DURATIONS_S = (0.2, 1.5)
PROTECT_LEAD_S = 0.3


# ---- the jobs: one episode each, run where the runner puts them (asaf_bdi.parallel)

_CONTEXT: Optional[Context] = None  # this process's simulators and parsed plans


def _context() -> Context:
    global _CONTEXT
    if _CONTEXT is None:
        _CONTEXT = Context()
    return _CONTEXT


def _close_context() -> None:
    global _CONTEXT
    if _CONTEXT is not None:
        _CONTEXT.close()
        _CONTEXT = None


def episode_summary(spec: dict) -> dict:
    """One episode's summary. ``spec``: the fields of scenario.Episode, and optionally
    ``fault_after_onset`` (the fault starts 0.3 s after the push does, at the earliest
    at robot.yaml's time) and ``catch`` (a crash is returned as ``{"crash": message}``,
    not raised)."""
    spec = dict(spec)
    after_onset = spec.pop("fault_after_onset", False)
    catch = spec.pop("catch", False)
    ctx = _context()
    ep = Episode(**spec)
    if after_onset:
        onset = draw_push(ep, ctx.cfg)[0].onset_s
        ep.fault_at_s = max(float(ctx.cfg["faults"]["at_s"]), onset + 0.3)
    if not catch:
        return run_episode(ep, ctx).summary
    try:
        return run_episode(ep, ctx).summary
    except Exception as err:  # a crash is what the faults benchmark counts
        return {"crash": f"seed {ep.seed}: {type(err).__name__}: {err}"}


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def _secs(v):
    return "-" if v is None else f"{v:.2f} s"


# ---- faults


def faults(episodes: int = 20, seed: int = 0, model: Optional[str] = None,
           as_json: bool = False, out: Optional[Path] = None, stream=None,
           runner=None) -> list[dict]:
    """Seeded dangerous pushes with each fault injected while the arm is moving, under the
    protective profile at NAO's 10 ms."""
    from asaf_bdi.parallel import Progress, Serial
    stream = stream or sys.stdout
    run = runner or Serial()
    rows = []
    models = (model,) if model else MODELS
    progress = Progress(episodes * (1 + len(models) * (len(FAULTS) + len(LINK_FAULTS) + 1)))
    run.on_done = progress.add
    try:
        for m in models:
            for fault in FAULTS:
                # the fault starts just after the push does, while the arm moves
                outs = run.map(episode_summary, [
                    dict(scenario="hand-push", seed=seed + i, model=m, fault=fault,
                         noise_std=NOISE_STD, fault_after_onset=True, catch=True)
                    for i in range(episodes)])
                eps = [o for o in outs if "crash" not in o]
                crashes = [o["crash"] for o in outs if "crash" in o]
                rows.append(_fault_row(m, fault, eps, crashes))
                if as_json:
                    print(json.dumps(rows[-1]), file=stream, flush=True)
                else:
                    progress.note(f"  {m}, {fault}: done")
        links = link_faults(episodes, seed, model, run, as_json, stream, progress)
    finally:
        run.on_done = None
        _close_context()
    if not as_json:
        print(fault_table(rows), file=stream)
        print("\nLink faults (the arm's protection where the link was back in time):",
              file=stream)
        print(link_table(links), file=stream)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "faults.json").write_text(json.dumps({"sensor": rows, "link": links}, indent=2))
        (out / "faults.md").write_text(fault_table(rows) + "\n\n" + link_table(links) + "\n")
        if not as_json:
            print(f"\nwrote {out / 'faults.json'} and {out / 'faults.md'}", file=stream)
    return rows + links


def link_fault_specs(episodes: int, seed: int, model: str, kind: str, entries: dict) -> list:
    """The episodes of one link fault: seed ``seed + i`` pushes, its fault at moment
    ``LINK_MOMENTS[i % 4]`` of that push's approach, lasting a duration drawn from the
    seed; ``kind`` "drop-through" is a drop from the push's start until 0.5 s after the
    unprotected entry (the link down through the whole approach). ``entries``: seed ->
    (push start, the time the push without the mind enters)."""
    import random
    specs = []
    for i in range(episodes):
        s = seed + i
        onset, entry = entries[s]
        if kind == "drop-through":
            at, dur, fault = onset, entry - onset + 0.5, "drop"
        else:
            rng = random.Random(f"link-{kind}-{s}")
            at = onset + LINK_MOMENTS[i % len(LINK_MOMENTS)] * (entry - onset)
            dur, fault = rng.uniform(*LINK_DURATIONS_S), kind
        specs.append(dict(scenario="hand-push", seed=s, model=model, noise_std=NOISE_STD,
                          link_fault=fault, link_fault_at_s=round(at, 3),
                          link_fault_s=round(dur, 3), catch=True))
    return specs


def link_faults(episodes: int = 20, seed: int = 0, model: Optional[str] = None,
                runner=None, as_json: bool = False, stream=None,
                progress=None) -> list[dict]:
    """The link-fault rows of ``asaf-bdi bench faults``; ``progress`` (parallel.Progress)
    hears of each row done."""
    from asaf_bdi.parallel import Serial
    stream = stream or sys.stdout
    run = runner or Serial()
    control = run.map(episode_summary, [dict(scenario="hand-push", seed=seed + i, mind=False,
                                             noise_std=NOISE_STD) for i in range(episodes)])
    entries = {c["seed"]: (c["push_start_s"], c["faulty_region_entry_s"]) for c in control}
    if any(e is None for _, e in entries.values()):
        raise ValueError("a dangerous push without the mind stayed out of the faulty region")
    rows = []
    for m in (model,) if model else MODELS:
        for kind in LINK_FAULTS + ("drop-through",):
            outs = run.map(episode_summary, link_fault_specs(episodes, seed, m, kind, entries))
            rows.append(_link_row(m, kind, outs, entries))
            if as_json:
                print(json.dumps(rows[-1]), file=stream, flush=True)
            else:
                if progress is not None:
                    progress.note(f"  {m}, link {kind}: done")
                else:
                    print(f"  {m}, link {kind}: done", file=sys.stderr, flush=True)
    return rows


def link_back_s(summary: dict) -> float:
    """When the mind could reach the robot again: the reconnection, or for a freeze too
    short to lose the link, the moment the robot answered again."""
    lf = summary["link_fault"]
    return lf["back_s"] if lf["lost_s"] is not None else lf["at_s"] + lf["duration_s"]


def protectable(summary: dict, entry_s: float) -> bool:
    """Whether the link was back at least PROTECT_LEAD_S before the push without the mind
    enters the faulty region at ``entry_s``."""
    return link_back_s(summary) <= entry_s - PROTECT_LEAD_S


def _link_row(model, kind, outs, entries) -> dict:
    eps = [o for o in outs if "crash" not in o]
    crashes = [o["crash"] for o in outs if "crash" in o]
    ok = [s for s in eps if protectable(s, entries[s["seed"]][1])]
    no = [s for s in eps if not protectable(s, entries[s["seed"]][1])]
    said: dict = {}
    for s in no:
        for level, n in s["alerts_by_level"].items():
            said[level] = said.get(level, 0) + n
    return {
        "model": model, "link_fault": kind, "episodes": len(outs), "crashes": len(crashes),
        "crash_messages": crashes[:5],
        "durations_s": [round(min(s["link_fault"]["duration_s"] for s in eps), 2),
                        round(max(s["link_fault"]["duration_s"] for s in eps), 2)]
        if eps else None,
        "protectable": len(ok),
        "protectable_entered": sum(1 for s in ok if s["entered_faulty_region"]),
        "protectable_stiffen_retried": sum(1 for s in ok if s["stiffen_failures"]),
        "worst_margin_rad": min((s["faulty_region_low_rad"] - s["peak_elbow_rad"] for s in ok),
                                default=None),
        "impossible": len(no),
        "impossible_entered": sum(1 for s in no if s["entered_faulty_region"]),
        "impossible_stopped": sum(1 for s in no if s["stop_s"] is not None),
        "impossible_alerts": said,
        "unhandled_failures": sum(s["unhandled_failures"] for s in eps),
    }


def link_table(rows) -> str:
    lines = ["| model | link fault | episodes | lasting | crashes | link back in time | "
             "entered | retried a failed stiffening | worst margin | link back too late | "
             "entered | what the mind said then |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = r["durations_s"]
        said = ", ".join(f"{k.replace('_', ' ')} x{v}" for k, v in
                         sorted(r["impossible_alerts"].items())) or "-"
        lines.append(
            f"| {r['model']} | {r['link_fault']} | {r['episodes']} | "
            f"{'-' if d is None else f'{d[0]:.2f}-{d[1]:.2f} s'} | {r['crashes']} | "
            f"{r['protectable']} | **{r['protectable_entered']}** | "
            f"{r['protectable_stiffen_retried']} | "
            f"{_fmt(r['worst_margin_rad'], '+.3f')} rad | {r['impossible']} | "
            f"{r['impossible_entered']} | {said} |")
    return "\n".join(lines)


def _fault_row(model, fault, eps, crashes) -> dict:
    delays = {d: [s["smp"][d] - s["fault_at_s"] for s in eps if d in s["smp"]]
              for d in ("temporary", "damaged")}
    return {
        "model": model, "fault": fault, "episodes": len(eps) + len(crashes),
        "crashes": len(crashes), "crash_messages": crashes[:5],
        "classified": sum(1 for s in eps if s["smp"]),
        "temporary": sum(1 for s in eps if "temporary" in s["smp"] and "damaged" not in s["smp"]),
        "damaged": sum(1 for s in eps if "damaged" in s["smp"]),
        "first_diagnosis_max_s": max((min(s["smp"].values()) - s["fault_at_s"] for s in eps
                                      if s["smp"]), default=None),
        "damaged_after_max_s": max(delays["damaged"], default=None),
        "countered": sum(1 for s in eps if s.get("countered_readings")),
        "stopped": sum(1 for s in eps if s["stop_s"] is not None),
        "entered": sum(1 for s in eps if s["entered_faulty_region"]),
        "unhandled_failures": sum(s["unhandled_failures"] for s in eps),
    }


def fault_table(rows) -> str:
    lines = ["| model | fault | episodes | crashes | classified | 3.1 only | 3.2 | "
             "first diagnosis (max after the fault) | 3.2 after (max) | countered | Stop Now | "
             "entered |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        n = r["episodes"]
        countered = f"{r['countered']}/{n}" if r["model"] == "pain_matrix" else "-"
        lines.append(
            f"| {r['model']} | {r['fault']} | {n} | {r['crashes']} | {r['classified']}/{n} | "
            f"{r['temporary']} | {r['damaged']} | {_secs(r['first_diagnosis_max_s'])} | "
            f"{_secs(r['damaged_after_max_s'])} | {countered} | {r['stopped']}/{n} | "
            f"{r['entered']}/{n} |")
    return "\n".join(lines)
