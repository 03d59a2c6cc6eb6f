"""The peer benchmark's input and its plain-loop reference counts.

Shared by both sides of the benchmark so they see the same 20,000 readings.
"""

from __future__ import annotations

import random

N = 20_000
PROTECT_LIMIT = 1.5621  # RElbowRoll medium threshold (docs/rules.md, section 5)
ALERT_LIMIT = 1.3857


def readings(n: int = N) -> list[float]:
    rng = random.Random(42)
    return [2.0 * (i % 200) / 199 + rng.gauss(0.0, 0.005) for i in range(n)]


def plain_loop(values) -> dict:
    counts = {"protect": 0, "alert": 0, "set_stiffness": 0, "say": 0}
    prev = 0.0
    for v in values:
        p = v + (v - prev)
        prev = v
        if p > PROTECT_LIMIT:
            counts["protect"] += 1
            counts["set_stiffness"] += 1
            counts["say"] += 1
        elif p > ALERT_LIMIT:
            counts["alert"] += 1
    return counts
