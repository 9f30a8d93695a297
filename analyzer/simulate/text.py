"""The replay as text for a terminal (``analyzer simulate PART``).  Degrees."""
from __future__ import annotations

import math

from ..table_speed import MIN_RAMP_T0
from .results import ReplayResult


def _face(f) -> str:
    return "none" if f is None else str(f)


def _per_step(r: ReplayResult) -> str:
    if r.wobbles_per_step is not None:
        return f"{r.wobbles_per_step} wobbles per step"
    return "wobbles per step " + ", ".join(map(str, r.step_wobbles))


def replay_text(r: ReplayResult, engine_version: str = "") -> str:
    tilts = ", ".join(f"{math.degrees(t):.2f}°" for t in r.tilts)
    what = "random drops" if r.starts and r.starts[0].start is None else "resting faces"
    lines = [f"{r.part}: strategy {' '.join(f'A{a}' for a in r.actions)} (tilts {tilts}) onto "
             f"{{{', '.join(map(str, r.outcome))}}}, model {r.model}",
             f"  {len(r.starts)} starts ({what}), {_per_step(r)}, seed {r.seed}, "
             f"{r.engine} {engine_version}".rstrip()]
    if r.ramp_s is not None:
        slow = ""
        if r.model == "dynamic" and r.ramp_t0 < MIN_RAMP_T0 * (1 - 1e-9):
            slow = f"; faster than the {MIN_RAMP_T0:.3g} the dynamic model's plans are validated at"
        lines.append(f"  ramps of {r.ramp_s:g} s for the part scaled to {r.size_m:g} m across: "
                     f"{r.ramp_t0:.3g} natural times sqrt(size/g){slow}")
    if not r.complete:
        lines.append("  stopped by the time limit before every start ran")
    n = len(r.starts)
    if n:
        expects = "" if r.model_success_rate is None else \
            f"; the plan's {r.model} model expects {100 * r.model_success_rate:.0f} % ({r.model_success_rate * n:.1f})"
        lines.append(f"  ended as planned: {r.n_success}/{n} ({100 * r.n_success / n:.0f} %){expects}")
    for i, (t, rate) in enumerate(zip(r.tilts, r.step_success())):
        settled = sorted(s.settled_in[i] for s in r.starts)
        if settled:
            lines.append(f"  step {i + 1} at {math.degrees(t):.2f}°: on a promised face after it {round(rate * n)}/{n}; "
                         f"wobbles until the face stopped changing: median {settled[len(settled) // 2]}, "
                         f"max {settled[-1]}")
    wob = r.all_wobbles()
    outside = r.outside()
    total = sum(outside.values())
    share = f" ({100 * total / len(wob):.1f} %)" if wob else ""
    lines.append(f"  wobbles outside the plan's model: {total} of {len(wob)}{share}")
    for (step, a, b), c in sorted(outside.items(), key=lambda kv: -kv[1])[:8]:
        lines.append(f"    step {step + 1}: {_face(a)} -> {_face(b)} x{c}")
    if r.outside_kernel is not None:
        off = sum(c for *_, c in r.outside_kernel)
        lines.append(f"  wobbles to a face the kernel gives no probability at the step's tilt: {off} of {len(wob)}")
        for step, a, b, c in sorted(r.outside_kernel, key=lambda x: -x[3])[:8]:
            lines.append(f"    step {step + 1}: {a} -> {b} x{c}")
    not_rest = sum(not w.at_rest for w in wob)
    lines.append(f"  wobbles after which the part was still moving: {not_rest}; "
                 f"simulator health: {r.n_unhealthy()} wobbles gained energy or reset")
    lines.append("  per start: " + "; ".join(
        f"{_face(s.start if s.start is not None else s.placed)} -> {_face(s.step_faces[-1] if s.step_faces else s.placed)}"
        f"{'' if s.success else ' (missed)'}" for s in r.starts))
    return "\n".join(lines) + "\n"


def scan_text(rows) -> str:
    """``run.scan_tilts``' rows, one line per replayed tilt."""
    if not rows:
        return ""
    lines = ["  tilt scan (one step's tilt moved across its window, the other steps at the plan's; "
             "the same starts and seed):"]
    for r in rows:
        expects = "" if r.model_success_rate is None else \
            f" (the model expects {r.model_success_rate * r.starts:.1f})"
        lines.append(f"    step {r.step + 1} at {math.degrees(r.tilt):.2f}°: ended as planned {r.success}/{r.starts}"
                     f"{expects}; wobbles outside the model {r.outside_model} of {r.wobbles}")
    return "\n".join(lines) + "\n"
