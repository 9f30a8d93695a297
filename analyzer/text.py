"""Readable plain-text tables of a plan (``analyzer plan`` without --json)."""
from __future__ import annotations

import math

import numpy as np

from .analyze import PartPlan
from .strategy import Strategy


def _deg(x: float) -> str:
    return "-inf" if not math.isfinite(x) else f"{math.degrees(x):.3f}"


def _ids(faces) -> str:
    faces = list(faces)
    return "{" + ", ".join(map(str, faces)) + "}" if len(faces) <= 12 else "{" + ", ".join(map(str, faces[:12])) + f", … ({len(faces)} faces)}}"


def _steps(plan: PartPlan, s: Strategy) -> str:
    sp = plan.spectrum
    if not s.actions:
        return "no wobble needed"
    return ", ".join(f"A{k} tilt {math.degrees(sp.tilt[k]):.2f}° (window {math.degrees(sp.window_lo[k]):.2f}–{math.degrees(sp.window_hi[k]):.2f}°)" for k in s.actions)


def plan_table(plan: PartPlan, name: str) -> str:
    f, t, sp, h = plan.faces, plan.transitions, plan.spectrum, plan.hierarchy
    out = [f"Part {name}: {f.n} hull faces, {int(h.recurrent[0].sum())} resting, model {plan.params.model}",
           f"Centre of mass ({plan.com_source}): " + ", ".join(f"{x:.6g}" for x in plan.com)]
    out += [f"WARNING: {w}" for w in plan.warnings]
    out.append("")
    out.append("Faces (outward normal, area, resting):")
    for i in range(f.n):
        n = f.normals[i]
        out.append(f"  {i:4d}  ({n[0]: .4f}, {n[1]: .4f}, {n[2]: .4f})  {f.areas[i]:.6g}  {'resting' if h.recurrent[0, i] else 'unstable'}")
    out.append("")
    out.append("Transition angles (from -> to: degrees):")
    for a, b, x in zip(t.src.tolist(), t.dst.tolist(), t.angle.tolist()):
        out.append(f"  {a:4d} -> {b:<4d} {_deg(x)}")
    out.append("")
    out.append("Actions (window of tilts that performs it, recommended tilt, recurrent classes):")
    for k in range(sp.m + 1):
        label = "flat" if k == 0 else f"above {_deg(sp.levels[k - 1])}°"
        classes = " ".join(_ids(c) for c in h.classes[k][:8]) + (" …" if len(h.classes[k]) > 8 else "")
        out.append(f"  A{k:<3d} {label:>16}  window {_deg(sp.window_lo[k])}–{_deg(sp.window_hi[k])}°  "
                   f"tilt {_deg(sp.tilt[k])}°  {len(h.classes[k])} classes: {classes}")
    out.append("")
    out.append("Minimal outcomes (smallest face sets the part can be forced onto):")
    for s in plan.outcomes:
        out.append(f"  {_ids(s.outcome)}: {len(s)} wobble(s){'' if s.exact else ' (best found, not proven shortest)'}: {_steps(plan, s)}")
    out.append("")
    if plan.orientable:
        out.append("Orientable faces: " + ", ".join(str(face) for face, _ in plan.orientable))
    else:
        out.append("Orientable faces: none (no single face can be forced)")
    if plan.target is not None:
        tr = plan.target
        if tr.strategy is None:
            out.append(f"Target {_ids(tr.faces)}: cannot be reached")
        else:
            out.append(f"Target {_ids(tr.faces)}: reached on {_ids(tr.strategy.outcome)} by {_steps(plan, tr.strategy)}")
    return "\n".join(out) + "\n"
