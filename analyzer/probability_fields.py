"""The probabilities' fields of the per-part document (docs/catalog.md, "Probabilities"):
per face, per pose, per strategy and for the part, from a ``probability.PartProbabilities``
(None where the drop model could not be built: every field null).  Probabilities rounded to
1e-9, expected wobbles and seconds to 1e-6; tilts in degrees."""
from __future__ import annotations

import math

import numpy as np

from .drop import DROP_MODEL
from .feeder import Feeder
from .probability import PartProbabilities, StrategyOdds


def _p(x: float) -> float:
    return round(float(x), 9) + 0.0


def face_columns(probs: PartProbabilities | None, n: int) -> dict:
    """``face_fields`` as columns, for the document's ``face_table``."""
    if probs is None:
        return {"drop_probability": None, "solid_angle_probability": None, "settles_on": None}
    d = probs.drop
    return {"drop_probability": [_p(x) for x in d.probability.tolist()],
            "solid_angle_probability": [_p(x) for x in d.solid_angle.tolist()],
            "settles_on": d.settles_on.tolist()}


def pose_drop(probs: PartProbabilities | None, faces) -> float | None:
    """A pose's drop probability: the sum over its faces."""
    return None if probs is None else _p(probs.drop.probability[list(faces)].sum())


def face_fields(probs: PartProbabilities | None, i: int) -> dict:
    """A face's fields in the document: its drop probability (quasi-static, exact), trimesh's
    solid-angle figure, and the face the part rolls to from it with the table flat."""
    if probs is None:
        return {"drop_probability": None, "solid_angle_probability": None, "settles_on": None}
    d = probs.drop
    return {"drop_probability": _p(d.probability[i]), "solid_angle_probability": _p(d.solid_angle[i]),
            "settles_on": int(d.settles_on[i])}


def document_fields(probs: PartProbabilities | None) -> dict:
    """The part-level fields: the drop and wobble models' names, the distribution parts arrive with
    (the drop distribution, or conditioned on the initial faces) and the kernel check."""
    if probs is None:
        return {"drop_model": None, "wobble_model": None, "start_distribution": None, "kernel_check": None}
    c = probs.check
    return {"drop_model": DROP_MODEL, "wobble_model": probs.wobble_model, "start_distribution": _distribution(probs.start),
            "kernel_check": {"outside_graph": [list(x) for x in c.outside_graph],
                             "differs": [[k, f, list(g), list(p)] for k, f, g, p in c.differs]}}



def disagreements(doc: dict, entry: dict) -> list:
    """Where the wobble physics and a strategy entry's plan part ways (the document's
    ``kernel_check.differs`` at the entry's actions): per step, per (plan, physics) pair,
    {"step", "tilt_deg", "faces": the faces a part may be on before the step that go
    differently, "share": the parts on them then (probability), "plan": the faces the
    planner's graph leaves a part on from there, "physics": those the kernel's chain does}.
    Empty without probabilities, or where they agree: this is what a yield below one on a
    strategy that forces its faces comes from."""
    check, steps = doc.get("kernel_check"), entry.get("steps")
    if not check or not steps:
        return []
    differs = {}
    for k, f, plan, physics in check["differs"]:
        differs.setdefault(k, []).append((f, tuple(plan), tuple(physics)))
    before = dict(doc["start_distribution"])
    out = []
    for number, (k, step) in enumerate(zip(entry["strategy"], steps), start=1):
        groups: dict = {}
        for f, plan, physics in differs.get(k, ()):
            if before.get(f, 0.0) > 0:
                groups.setdefault((plan, physics), []).append(f)
        for (plan, physics), faces in sorted(groups.items(), key=lambda g: -sum(before[f] for f in g[1])):
            out.append({"step": number, "tilt_deg": step["tilt_deg"], "faces": faces,
                        "share": sum(before[f] for f in faces), "plan": list(plan), "physics": list(physics)})
        before = dict(step["distribution"])
    return out

def strategy_fields(probs: PartProbabilities | None, actions, faces, feeder: Feeder) -> dict:
    """A strategy's fields: per step {tilt_deg, repetitions, expected_wobbles,
    distribution [[face, p], ...]}, the yield on ``faces``, the total repetitions and
    expected wobbles, and the cycle time in seconds per part."""
    if probs is None:
        return {"steps": None, "yield": None, "repetitions": None, "expected_wobbles": None, "cycle_s": None}
    return odds_fields(probs.odds(actions), faces, feeder)


def odds_fields(o: StrategyOdds, faces, feeder: Feeder, distributions: bool = True) -> dict:
    """``strategy_fields`` of the odds ``o`` (without the steps' distributions unless
    ``distributions``)."""
    reps = o.repetitions
    return {
        "steps": [{"tilt_deg": round(math.degrees(s.tilt), 9) + 0.0, "repetitions": s.repetitions,
                   "expected_wobbles": round(s.expected_wobbles, 6) + 0.0,
                   **({"distribution": _distribution(s.distribution)} if distributions else {})}
                  for s in o.steps],
        "yield": _p(o.yield_on(faces)),
        "repetitions": reps,
        "expected_wobbles": round(o.expected_wobbles, 6) + 0.0,
        "cycle_s": None if reps is None else round(reps * feeder.wobble_s, 6) + 0.0,
    }


def best_yield_fields(best, spectrum, deg) -> dict | None:
    """The document's ``best_yields`` (docs/catalog.md, "Best yields") of a
    ``yields.BestYields`` (None: no probabilities): per pose, and for a declared target, its
    best strategy with its steps' tilts and windows (from the plan's ``spectrum``), its
    settled yield, the fields of every strategy's odds (without the steps' distributions: a
    CAD part has dozens of poses), the feeder's probability flags, its worst start face and
    the strategy that does best from the worst start face; ``deg`` rounds degrees as the
    document does."""
    if best is None:
        return None
    feeder = best.feeder

    def entry(b) -> dict:
        return {"faces": list(b.faces), "strategy": list(b.actions), "length": len(b.actions),
                "tilts_deg": [deg(s.tilt) for s in b.odds.steps],
                "windows_deg": [[deg(spectrum.window_lo[k]), deg(spectrum.window_hi[k])] for k in b.actions],
                "settled_yield": _p(b.settled), **odds_fields(b.odds, b.faces, feeder, distributions=False),
                "forced": b.forced, "proven": b.proven,
                "flags": [code for code, _ in feeder.settle_problems(b.odds.repetitions, b.odds.yield_on(b.faces))],
                "worst_start": None if b.worst_face is None else {"face": b.worst_face,
                                                                  "settled_yield": _p(b.worst_settled)},
                "worst_start_strategy": None if b.worst_start_actions is None else {
                    "strategy": list(b.worst_start_actions), "length": len(b.worst_start_actions),
                    "tilts_deg": [deg(t) for t in b.worst_start_tilts],
                    "windows_deg": [[deg(spectrum.window_lo[k]), deg(spectrum.window_hi[k])]
                                    for k in b.worst_start_actions],
                    "face": b.worst_start_face, "settled_yield": _p(b.worst_start_settled),
                    "proven": b.worst_start_proven}}
    return {"actions_searched": list(best.actions), "note": best.note,
            "poses": [{"pose": b.pose, **entry(b)} for b in best.poses],
            "target": None if best.target is None else entry(best.target), "start_faces": list(best.starts),
            "worst_start_note": best.worst_note}


def cycle_yield_fields(budget, spectrum, deg) -> dict | None:
    """``best_yields.fixed_cycle`` (docs/catalog.md, "Best yields") of a ``yields.CycleYields``
    (None: no search): the wobbles a step, and per pose (and a declared target) its front of best
    strategies within it, each with its steps' tilts and windows, its yield within the cycle,
    its settled yield, its wobbles and cycle time and its worst start face; a forced pose also
    the planner's strategy within the same cycle; and the same front for the worst start
    face's yield."""
    if budget is None:
        return None
    b, wobble_s = budget.wobbles, budget.feeder.wobble_s

    def strategy(e) -> dict:
        return {"strategy": list(e.actions), "length": len(e.actions), "tilts_deg": [deg(t) for t in e.tilts],
                "windows_deg": [[deg(spectrum.window_lo[k]), deg(spectrum.window_hi[k])] for k in e.actions],
                "yield": _p(e.yield_), "settled_yield": _p(e.settled), "wobbles": b * len(e.actions),
                "cycle_s": round(b * len(e.actions) * wobble_s, 6) + 0.0,
                "worst_start": None if e.worst_face is None else {"face": e.worst_face, "yield": _p(e.worst_yield)}}

    def entry(y) -> dict:
        return {"faces": list(y.faces), "front": [strategy(e) for e in y.front],
                "planner": None if y.planner is None else strategy(y.planner), "forced": y.forced,
                "proven": y.proven, "worst_start_front": [strategy(e) for e in y.worst_front],
                "worst_start_proven": y.worst_proven}
    return {"wobbles_per_step": b, "actions_searched": list(budget.actions), "moves_searched": budget.moves,
            "note": budget.note, "poses": [{"pose": y.pose, **entry(y)} for y in budget.poses],
            "target": None if budget.target is None else entry(budget.target),
            "start_faces": list(budget.starts), "worst_start_note": budget.worst_note}


def cycle_ranked(fixed_cycle: dict) -> list:
    """The poses of a document's ``best_yields.fixed_cycle`` that some strategy within the
    cycle serves (a front), the highest best yield within the cycle first (its last front
    entry's), then the lowest pose: the one ranking the text, the page and the summary use."""
    return sorted((b for b in fixed_cycle["poses"] if b["front"]), key=lambda b: (-b["front"][-1]["yield"], b["pose"]))


def searched_worst_start(fixed_cycle: dict) -> bool:
    """Whether a document's ``best_yields.fixed_cycle`` searched the worst start face (not an
    older document, nor a part with too many start faces)."""
    return "start_faces" in fixed_cycle and not fixed_cycle["worst_start_note"].startswith("not searched")


def worst_start_best(fixed_cycle: dict, entry: dict) -> float:
    """The best yield within the cycle from the worst start face of a pose (or target)
    ``entry`` of a document's ``best_yields.fixed_cycle`` whose worst start was searched: its
    ``worst_start_front``'s last entry, or with none lying as dropped (certain only if every
    start face is the pose's): the one rule the summary and the page use."""
    front = entry["worst_start_front"]
    return front[-1]["worst_start"]["yield"] if front else float(set(fixed_cycle["start_faces"]) <= set(entry["faces"]))


def _distribution(p: np.ndarray) -> list:
    return [[f, _p(p[f])] for f in np.flatnonzero(np.round(p, 9) > 0).tolist()]
