"""The pre-defined values a new database holds (thesis Sec. 5.1, the ASAF's tables): the
pain dictionary, the faulty and awareness regions and the parameters of the thesis's two
models, and the primitive actions of the mind and of the thesis's robot, the NAO.

They are data (``asaf_bdi/data/predefined.json``), so that creating a database reads one
file and runs neither the parser, the compiler nor plugin discovery. This module makes
that file from the shipped plans; a test makes it again and compares, so the two cannot
drift apart: ``python -m asaf_bdi.predefined`` writes it after a plan changed.
"""

from __future__ import annotations

import json
import sys

from .resources import shipped

FILE = "predefined.json"
MODELS = (("spd", "spd.plan"), ("pain_matrix", "pain_matrix.plan"))


def rows() -> dict:
    """Every table's rows, made from the shipped plans and the registry."""
    from .core.compile import compile_program
    from .plugins.discovery import build_registry
    from .program import load
    registry = build_registry(["replay", "nao"], bind=False)
    out: dict = {"pain_definitions": [], "faulty_regions": [], "awareness_regions": [],
                 "parameters": [], "primitive_actions": []}
    for model, plan in MODELS:
        program = load(shipped("plans", plan), registry).raise_on_errors()
        compiled, _ = compile_program(program.items, registry, program.sources)
        for code, cls, levels, meaning in compiled.pains:
            row = [code, cls, ",".join(levels), meaning]
            if row not in out["pain_definitions"]:
                out["pain_definitions"].append(row)
        for joint, side, lo, me, hi in compiled.faulty_regions:
            for s in (("positive", "negative") if side == "both" else (side,)):
                sign = -1 if s == "negative" else 1  # stored with the side's sign
                out["faulty_regions"].append([model, joint, s, sign * abs(lo), sign * abs(me),
                                              sign * abs(hi)])
        for a in compiled.awareness:
            if list(a) not in out["awareness_regions"]:
                out["awareness_regions"].append(list(a))
        for name, value in compiled.params.items():
            out["parameters"].append([model, name, str(value)])
    for spec in registry.actions.values():
        out["primitive_actions"].append([spec.name, json.dumps(spec.params), spec.doc,
                                         spec.plugin])
    return out


def load_rows() -> dict:
    """The rows as the package ships them."""
    return json.loads(shipped("data", FILE).read_text())


def main() -> int:
    path = shipped("data", FILE)
    path.write_text(json.dumps(rows(), indent=1) + "\n")
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
