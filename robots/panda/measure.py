"""The Panda elbow's measured bounds, for the reflex's params (plans/panda_reflex.plan):
``python -m asaf_panda.measure [--pushes N]``.

Seeded dangerous and benign pushes with no mind at the 1 kHz control rate: the elbow's
fastest fold and largest speed-up while it approaches its faulty region (velocities over
5 ms, speed-ups over 10 ms, so that the hand's tremor is not read as acceleration), and,
for the dangerous ones, the time full stiffness takes to hold the elbow once commanded
mid-approach (until it folds slower than 0.01 rad/s).
"""

from __future__ import annotations

import argparse

from . import plugin


def _kinematics(path, until):
    """(fastest fold, largest speed-up) of the (time, angle) path up to ``until``."""
    pts = [(t, a) for t, a in path if until is None or t <= until]
    v = []  # (time, fold speed) over 5 ms
    for (t0, a0), (t1, a1) in zip(pts, pts[5:]):
        v.append(((t0 + t1) / 2, -(a1 - a0) / (t1 - t0)))
    fold = max((x for _, x in v), default=0.0)
    up = max(((v[i + 10][1] - v[i][1]) / (v[i + 10][0] - v[i][0]) for i in range(len(v) - 10)),
             default=0.0)
    return fold, up


def _run(scenario, seed, stiffen_after=None):
    env = plugin.environment(scenario, seed, period_s=0.001)
    env.reset()
    held = None
    commanded = None
    while env.step() is not None:
        if stiffen_after is not None and commanded is None and env.push is not None and \
                env.sim.time >= env.push.onset_s + stiffen_after:
            env.sim.set_stiffness({j: 1.0 for j in env.sim.joints})
            commanded = env.sim.time
        if commanded is not None and held is None and len(env.path) > 5:
            (t0, a0), (t1, a1) = env.path[-6], env.path[-1]
            if -(a1 - a0) / (t1 - t0) < 0.01:  # no longer folding
                held = env.sim.time - commanded
    return env, held


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pushes", type=int, default=60)
    args = ap.parse_args(argv)
    fold = up = 0.0
    entered = 0
    for scenario in ("hand-push", "benign-push"):
        for seed in range(args.pushes):
            env, _ = _run(scenario, seed)
            s = env.summary()
            entered += s["entered_faulty_region"]
            f, u = _kinematics(env.path, s["faulty_region_entry_s"])
            fold, up = max(fold, f), max(up, u)
    holds = [h for h in (_run("hand-push", seed, stiffen_after=1.0)[1]
                         for seed in range(min(args.pushes, 20))) if h is not None]
    plugin.close()
    print(f"{args.pushes} dangerous and {args.pushes} benign pushes, no mind, 1 kHz: "
          f"{entered} entered; the elbow's fastest fold {fold:.3f} rad/s, its largest "
          f"speed-up {up:.2f} rad/s^2; full stiffness held it within {max(holds) * 1000:.0f} ms "
          f"(the most of {len(holds)} pushes stiffened 1 s into the push)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
