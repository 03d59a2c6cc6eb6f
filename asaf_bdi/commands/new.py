"""``asaf-bdi new NAME``: a new pain response to start from, a plan and its properties, that
checks clean, passes its tests and protects the robot's joint as written."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from asaf_bdi.commands import SUMMARIES
from asaf_bdi.commands.common import UserError

NAME = re.compile(r"[a-z_][a-z0-9_]*\Z")

PLAN = '''\
# {name}.plan: a pain response of your own for the {robot} robot's {joint}, written by
# `asaf-bdi new`. The Robot Mind predicts the joint's next positions and believes a
# warning(Joint, Kind, Interval) for every reading; this plan answers the warnings:
#  - Future Pain: the robot says "Careful" and half-stiffens its arm;
#  - Next Pain or In Pain: it constrains its mind, says "Stop now" and holds the arm stiff.
#
#   asaf-bdi check {name}.plan
#   asaf-bdi test {name}.plan --properties {name}_properties.py
#   asaf-bdi run {name}.plan{robot_option}
#
# docs/first-response.md walks through it; docs/plan-language.md is the language.

include "asaf:asaf.plan";  # the pain dictionary, the awareness regions and the params
{reflex}
param model = spd;  # the pain model: spd, or pain_matrix
param prediction_period_s = 0.05;  # predictions spaced as the shipped plans space them

# Where the joint starts to hurt (low), hurts (medium) and is damaged (high), in rad: the
# {robot} robot's own region for it (asaf-bdi actions --robot {robot} lists them).
faulty_region "{joint}" {side} low {low:g} medium {medium:g} high {high:g};

goal soften(Joint);
goal hold(Joint);

on +warning(J, future_pain, _) if not speaking(future_pain, _) => soften(J);  # not again while saying it
on +warning(J, W, _) if W == next_pain or W == in_pain => hold(J) priority 10;

plan soften(J) {{
    mind.alert(future_pain, "Careful: my arm is near its limit");
    body.set_stiffness("{chain}", 0.6);
}}

plan hold(J) {{
    mind.constrain();
    mind.alert(stop_now, "Stop now");
    body.set_stiffness("{chain}", 1.0);
}}
'''

REFLEX = '''
# The {robot} robot's AND-OR reflex (Sec. 4.1.3): it stiffens {chain} at once when the
# joint could reach its region before the next reading, which on this robot's fast
# control loop comes before the predictions warn; its own plan names the chain.
include "{robot}:{robot}.plan";
include "{robot}:{robot}_reflex.plan";
'''

PROPERTIES = '''\
"""Properties of {name}.plan (written by `asaf-bdi new`): what its pain response must do
on every run of readings hypothesis draws. When one fails, `asaf-bdi test` writes the
smallest run it found as a CSV and prints the command that replays it.

    asaf-bdi test {name}.plan --properties {name}_properties.py
"""

from asaf_bdi import testing as t

JOINT = "{joint}"
FULL = 1.0


def stiffenings(run, level):
    """The stiffening actions of a run to ``level`` or more."""
    return [a for a in run.actions("body.set_stiffness") if a["args"][1] >= level]


@t.prop(t.rest(at=({rest_low:g}, {rest_high:g}), joint=JOINT))
def never_stiffens_at_rest(run):
    """At rest the arm stays as compliant as the person left it."""
    acts = stiffenings(run, 0.0)
    assert not acts, f"stiffened to {{acts[0]['args'][1]}} at seq {{acts[0]['seq']}}, at rest"


@t.prop(t.readings(joint=JOINT))
def says_stop_before_it_holds(run):
    """The arm is never held stiff before the robot said "Stop now"."""
    for a in stiffenings(run, FULL):
        said = run.alerts("stop_now", within=(0.0, a["time"]))
        assert said, f"held stiff at {{a['time']:.2f}} s (seq {{a['seq']}}) with no Stop Now yet"
{push}'''

PUSH = '''

@t.prop(t.push(speed=(0.5, 3.0), joint=JOINT))
def holds_within_50_ms_of_next_pain(run):
    """Once the mind predicts Next Pain, the arm is held stiff within 50 ms."""
    first = run.first("next_pain")
    if first is None:
        return
    held = [a for a in stiffenings(run, FULL) if a["time"] <= first["time"] + 0.05]
    assert held, f"Next Pain at {{first['time']:.2f}} s, the arm not held by " \\
                 f"{{first['time'] + 0.05:.2f}} s"
'''


def add(sub) -> None:
    n = sub.add_parser("new", help=SUMMARIES["new"],
                       description="Writes NAME.plan, a pain response for a robot's joint "
                                   "with the right includes and the robot's own faulty "
                                   "region, and NAME_properties.py, its property tests. As "
                                   "written, the plan checks clean, its properties hold and "
                                   "it keeps the joint out of its faulty region; then make "
                                   "it yours.")
    n.add_argument("name", metavar="NAME", help="the response's name: lower case letters, "
                                                "digits and _ (my_guard)")
    n.add_argument("--robot", default="nao", metavar="NAME",
                   help="the robot it is for (default nao; asaf-bdi actions lists each "
                        "robot's joints)")
    n.add_argument("--joint", metavar="J", help="the joint it protects (default: the one "
                                                "the robot's scenario pushes)")
    n.add_argument("--chain", metavar="C", help="the chain of joints it stiffens (default: "
                                                "the robot's own, as its plans name it)")
    n.add_argument("--dir", metavar="DIR", default=".", help="where to write (default .)")
    n.add_argument("--force", action="store_true", help="overwrite files that exist")
    n.set_defaults(func=run)


def run(args) -> int:
    if not NAME.match(args.name):
        raise UserError(f"a response's name is lower case letters, digits and _, starting "
                        f"with a letter (my_guard), not {args.name!r}")
    robot, manifest = _robot(args.robot)
    joints = manifest.get("joints") or {}
    joint = args.joint or _pushed_joint(manifest)
    if joint not in joints:
        from asaf_bdi.core.compile import _near
        near = _near(joint, set(joints))
        raise UserError(f"the {args.robot} robot has no joint {joint!r}" +
                        (f"; did you mean {near!r}?" if near else
                         f"; its joints: {', '.join(joints)}"))
    region = joints[joint].get("faulty_region")
    if region is None:
        raise UserError(f"the {args.robot} robot's manifest gives {joint} no faulty region; "
                        f"pick a joint that has one (asaf-bdi actions --robot {args.robot})")
    chain = args.chain or _chain(robot)
    if chain is None:
        raise UserError(f"the {args.robot} robot's plans name no chain to stiffen "
                        f"(protected_chain); give one with --chain")
    folder = Path(args.dir)
    plan, props = folder / f"{args.name}.plan", folder / f"{args.name}_properties.py"
    for path in (plan, props):
        if path.exists() and not args.force:
            raise UserError(f"{path} exists; choose another NAME, or --force to overwrite it")
    folder.mkdir(parents=True, exist_ok=True)
    side = region["side"]
    sign = -1.0 if side == "negative" else 1.0
    lo, hi = joints[joint]["range"]
    rest = _rest(lo, hi, region)
    from asaf_bdi import testing
    from asaf_bdi.lang.loader import plan_roots
    root = plan_roots().get(args.robot)
    reflex = REFLEX.format(robot=args.robot, chain=chain) if root is not None and \
        (root / f"{args.robot}_reflex.plan").is_file() and \
        (root / f"{args.robot}.plan").is_file() else ""
    plan.write_text(PLAN.format(
        name=args.name, robot=args.robot, joint=joint, side=side, chain=chain, reflex=reflex,
        low=sign * region["low"], medium=sign * region["medium"], high=sign * region["high"],
        robot_option="" if args.robot == "nao" else f" --robot {args.robot}"),
        encoding="utf-8")
    props.write_text(PROPERTIES.format(
        name=args.name, joint=joint, rest_low=rest[0], rest_high=rest[1],
        push=PUSH.format() if joint == testing.JOINT else ""), encoding="utf-8")
    print(f"wrote {plan} (a pain response for the {args.robot} robot's {joint}) and {props} "
          f"(its properties)")
    print(f"  asaf-bdi check {plan}")
    print(f"  asaf-bdi test {plan} --properties {props}")
    print(f"  asaf-bdi run {plan}" + ("" if args.robot == "nao" else
                                      f" --robot {args.robot}"))
    return 0


def _robot(name: str):
    from asaf_bdi.plugins.discovery import PluginError, load
    from asaf_bdi.plugins.manifest import ManifestError, load_manifest
    try:
        plugin = load(name)
        return plugin, load_manifest(Path(plugin.manifest_path))
    except (PluginError, ManifestError) as err:
        raise UserError(str(err)) from None


def _pushed_joint(manifest: dict) -> str:
    """The joint the robot's own push folds (its config's ``elbow``, as the Panda's
    names it), else the first joint with a faulty region."""
    joints = manifest.get("joints") or {}
    elbow = (manifest.get("config") or {}).get("elbow")
    if elbow in joints:
        return elbow
    return next((j for j, spec in joints.items() if spec.get("faulty_region")), "")


def _chain(plugin):
    """The chain the robot's own plans stiffen: their ``initial protected_chain(C)``, as
    the loader reads it."""
    from asaf_bdi.api import load_plan
    from asaf_bdi.lang import ast as A
    from asaf_bdi.lang.diagnostics import PlanError
    from asaf_bdi.lang.loader import plan_roots
    roots = plan_roots()
    for folder in (roots.get(plugin.name), roots["asaf"]):
        path = folder / f"{plugin.name}.plan" if folder else None
        if path is None or not path.is_file():
            continue
        try:
            items = load_plan(path).items
        except PlanError:
            continue
        for it in items:
            if isinstance(it, A.Initial) and it.belief.name == "protected_chain" \
                    and it.belief.args:
                return it.belief.args[0].value
    return None


def _rest(lo: float, hi: float, region: dict) -> tuple:
    """An interval of the joint's range well out of its faulty region, to rest in."""
    if region["side"] in ("negative", "both"):
        lo = max(lo, -region["low"] + 0.3)
    if region["side"] in ("positive", "both"):
        hi = min(hi, region["low"] - 0.3)
    mid = (lo + hi) / 2
    width = min(0.45, (hi - lo) / 2)
    if width <= 0:
        print("asaf-bdi: the joint's range leaves no rest out of its region", file=sys.stderr)
        width = 0.0
    return (round(mid - width, 3), round(mid + width, 3))
