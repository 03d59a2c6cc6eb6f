"""asaf-bdi bench naoqi: the NAOqi link on loopback, measured against a virtual NAO in a
process of its own (``asaf-bdi sim serve``).

- the round trip of ``ALMotion.getAngles`` and of ``ALMotion.setStiffnesses``: median, p99;
- the schedule with no call in it, on this machine, as the baseline of the two below: how
  late a thread that sleeps to each 10 ms slot wakes up (the operating system's part of
  the jitter), and the slots it would have lost;
- the sampler alone on its 10 ms schedule (the backend's: an absolute schedule, one
  ``getAngles`` per slot): how late each sample was read (median, p99, the largest), and
  samples lost (a slot skipped, or a read that failed);
- the whole backend with the protective mind for the same time, on the rest scenario:
  late, skipped and missing samples, and the largest period error;
- a camera frame through ``ALVideoDevice.getImageRemote`` on the Observer of the empathy
  scene (``sim serve --robots 2``): 320 x 240 RGB, rendered and sent per call.

Targets (issue 12): p99 of a sensor round trip <= 2 ms; sample jitter p99 <= 1 ms at
10 ms; 0 lost samples over 60 s.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from typing import Optional

from .naoqi import Link, realtime, wait_until
from .naoqi_server import Served


def _pct(values: list, q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def camera(frames: int = 200) -> dict:
    """ALVideoDevice.getImageRemote on the Observer of `sim serve --robots 2`: a 320 x 240
    RGB frame rendered and sent per call."""
    import qi
    with Served("--robots", "2", "--start-now") as scene:
        session = qi.Session()
        session.connect(scene.observer_url)
        video = session.service("ALVideoDevice")
        handle = video.subscribeCamera("asaf-bench", 0, 1, 11, 30)
        times, size = [], 0
        for _ in range(frames):
            t0 = time.perf_counter()
            image = video.getImageRemote(handle)
            times.append((time.perf_counter() - t0) * 1e3)
            size = len(image[6])
        video.unsubscribe(handle)
        session.close()
    return {"frames": frames, "bytes": size, "median_ms": statistics.median(times),
            "p99_ms": _pct(times, 0.99), "max_ms": max(times)}


def round_trips(link: Link, n: int) -> dict:
    out = {}
    for name, call in (("getAngles", lambda: link.call("motion", "getAngles", ["RElbowRoll"], True)),
                       ("setStiffnesses", lambda: link.call("motion", "setStiffnesses", "RArm",
                                                            0.15))):
        for _ in range(50):  # warm up
            call()
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            call()
            times.append((time.perf_counter() - t0) * 1e3)
        out[name] = {"median_ms": statistics.median(times), "p99_ms": _pct(times, 0.99),
                     "max_ms": max(times), "calls": n}
    return out


def sampler(link: Optional[Link], seconds: float, period: float = 0.01) -> dict:
    """The backend's schedule: one getAngles per slot (none when ``link`` is None)."""
    start = time.monotonic()
    slots = int(seconds / period)
    late, lost, seq = [], 0, 0
    while seq < slots:
        seq += 1
        due = start + seq * period
        now = time.monotonic()
        if now > due + period:
            missed = int((now - due) // period)
            lost += missed
            seq += missed
            continue
        wait_until(due)
        t = time.monotonic()
        late.append((t - due) * 1e3)
        if link is None:
            continue
        try:
            link.call("motion", "getAngles", ["RElbowRoll"], True)
        except ConnectionError:
            lost += 1
    return {"slots": slots, "samples": len(late), "lost": lost,
            "late_median_ms": statistics.median(late), "late_p99_ms": _pct(late, 0.99),
            "late_max_ms": max(late)}


def bench(seconds: float = 60.0, calls: int = 2000, as_json: bool = False,
          stream=None) -> dict:
    stream = stream or sys.stdout
    with Served("--scenario", "rest", "--start-now") as nao:
        url = nao.url
        link = Link(url)
        link.connect()
        realtime()  # settled as the backend settles itself for its loop
        trips = round_trips(link, calls)
        baseline = sampler(None, seconds)
        alone = sampler(link, seconds)
        link.close()
        from asaf_bdi.plugins.episode import remote
        said: list = []
        full = remote("nao", url, duration_s=seconds, say=said.append, until_done=False,
                      keep=False).summary
    frame = camera()
    report = {"url": url, "round_trips": trips, "schedule": baseline, "sampler": alone, "camera": frame,
              "with_mind": {k: full[k] for k in ("readings", "late_samples", "skipped_samples",
                                                 "outage_readings", "largest_period_error_ms",
                                                 "interval_ms_median")},
              "seconds": seconds}
    if as_json:
        print(json.dumps(report), file=stream)
    else:
        print(table(report), file=stream)
    return report


def table(r: dict) -> str:
    t, s, m = r["round_trips"], r["sampler"], r["with_mind"]
    lines = [f"NAOqi on loopback ({r['url']}), the virtual NAO in its own process",
             "", "| call | median | p99 | max | calls |", "|---|---:|---:|---:|---:|"]
    for name, v in t.items():
        lines.append(f"| ALMotion.{name} round trip | {v['median_ms']:.3f} ms | "
                     f"{v['p99_ms']:.3f} ms | {v['max_ms']:.3f} ms | {v['calls']} |")
    c = r.get("camera")
    if c:
        lines.append(f"| ALVideoDevice.getImageRemote, {c['bytes']:,} bytes | "
                     f"{c['median_ms']:.3f} ms | {c['p99_ms']:.3f} ms | {c['max_ms']:.3f} ms | "
                     f"{c['frames']} |")
    lines += ["", f"| {r['seconds']:g} s at 10 ms | samples | lost | late median | late p99 | "
              "late max / largest period error |", "|---|---:|---:|---:|---:|---:|"]
    for label, v in (("the schedule, no call (this machine's baseline)", r.get("schedule")),
                     ("the sampler alone", s)):
        if v:
            lines.append(f"| {label} | {v['samples']} of {v['slots']} | {v['lost']} | "
                         f"{v['late_median_ms']:.3f} ms | {v['late_p99_ms']:.3f} ms | "
                         f"{v['late_max_ms']:.3f} ms |")
    lines.append(f"| the backend with the protective mind | {m['readings']} | "
              f"{m['skipped_samples'] + m['outage_readings']} | - | - | "
              f"{m['largest_period_error_ms']:.3f} ms ({m['late_samples']} late) |")
    return "\n".join(lines)
