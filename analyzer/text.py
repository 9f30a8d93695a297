"""``analyzer plan`` without --json: the answer first (what the part can be forced onto,
the operator's steps, the flags), the full tables only with --verbose.

A part whose symmetry makes several faces one pose (poses.py) is answered in poses first
(the poses, the poses it can be forced into), then in faces; a part whose every pose is
a single face is answered in faces, as the two are the same.

Face ids are always written as "face 3" or "faces {0, 3}", so that an id cannot be read
as a count.  The answer is read from the part document (``serialize.plan_to_dict``), as
the reports read it; the tables from the plan.
"""
from __future__ import annotations

import math

from .advice import advice_lines
from .analyze import PartPlan
from .margins import percent
from .probability_fields import cycle_ranked, disagreements
from .serialize import face_records
from .table_speed import ramp_words


def _deg(x: float) -> str:
    return "-inf (leaves with the table flat)" if not math.isfinite(x) else f"{math.degrees(x):.3f}"


def faces_text(faces, limit: int = 12) -> str:
    """'face 3' for one face, 'faces {0, 3}' for several (at most ``limit`` listed)."""
    faces = list(faces)
    if len(faces) == 1:
        return f"face {faces[0]}"
    shown = ", ".join(map(str, faces[:limit]))
    return "faces {" + shown + (f", … ({len(faces)} faces)" if len(faces) > limit else "") + "}"


def _wobbles(n: int) -> str:
    return "no wobble" if n == 0 else f"{n} wobble" + ("s" if n > 1 else "")


def _times(n) -> str:
    return "more times than can be counted" if n is None else ("once" if n == 1 else f"{n} times")


def _steps(entry: dict) -> list:
    """The operator's steps of a strategy entry of the document (with the repetitions
    where the document has probabilities)."""
    steps = entry.get("steps") or [None] * len(entry["tilts_deg"])
    out = []
    for i, (t, (lo, hi), st) in enumerate(zip(entry["tilts_deg"], entry["windows_deg"], steps)):
        how = ("until the part stops changing faces" if st is None else
               f"{_times(st['repetitions'])} (the part stops changing faces after {st['expected_wobbles']:.3g} "
               "on average)")
        out.append(f"step {i + 1}: tilt the table to {t:.2f}° (any tilt between {lo:.2f}° and {hi:.2f}° works) and "
                   f"wobble {how}, then set the table flat")
    return out


def _percent(p: float) -> str:
    return f"{100 * p:.4g} %"


def ends_on(entry: dict) -> str:
    """'face 3 in 72 % of parts, face 5 in 28 %': where a strategy of the document leaves
    the arriving parts (its last distribution; faces holding under 0.1 % left out)."""
    final = entry["steps"][-1]["distribution"] if entry.get("steps") else None
    if final is None:
        return ""
    shown = sorted((p, f) for f, p in final if p >= 0.001)[::-1]
    parts = [f"face {f} in {_percent(p)}" + (" of parts" if k == 0 else "") for k, (p, f) in enumerate(shown)]
    return ", ".join(parts)


def _poses_text(poses) -> str:
    return f"pose {poses[0]}" if len(poses) == 1 else "poses {" + ", ".join(map(str, poses)) + "}"


def _summary(entry: dict) -> str:
    tilts = ", ".join(f"{t:.2f}°" for t in entry["tilts_deg"])
    margin = entry.get("com_margin", {}).get("relative_with_tilt_error")
    notes = [] if margin is None else [f"COM margin {percent(margin)}"]
    notes += [] if entry["exact"] else ["best found, not proven shortest"]
    if not entry["feasible"]:
        notes.append("not within the feeder's limits")
    if entry.get("yield") is not None:
        notes.insert(0, f"{_repetitions(entry['repetitions'])}, {_percent(entry['yield'])} of parts end there")
    return _wobbles(entry["length"]) + (f" at {tilts}" if tilts else "") + (f" ({'; '.join(notes)})" if notes else "")


def _repetitions(n) -> str:
    return "more than 10¹² repetitions" if n is None else f"{n} repetition" + ("s" if n != 1 else "")


def _vector(v) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in v) + ")"


#: Poses ``best_yield_lines`` shows (the highest yields).
BEST_YIELDS_SHOWN = 5


def best_yield_lines(doc: dict) -> list:
    """The best yield of every pose the planner cannot force, and of a declared target it
    cannot reach (yields.py): how often the best strategy within the feeder's limits leaves
    the part there, against lying as dropped."""
    best = doc.get("best_yields")
    if best is None:
        return []
    if not best["poses"] and best.get("target") is None:
        return [f"Best yields: {best['note']}"] if best["note"] else []
    start = dict(doc["start_distribution"])

    def how(b) -> str:
        dropped = sum(start.get(f, 0.0) for f in b["faces"])
        # (A forced pose listed here: the planner's strategy is beyond the feeder, or its odds
        # fall short of certain where the kernel parts ways with the planner's graph.)
        forced = "; the planner's graphs force it (the poses the part can be forced into)" if b["forced"] else ""
        if not b["strategy"]:
            return f"{_percent(b['settled_yield'])}, as dropped: no wobble within the feeder's limits does better{forced}"
        return (f"{_percent(b['settled_yield'])} with {_wobbles(len(b['strategy']))} at "
                + ", ".join(f"{t:.2f}°" for t in b["tilts_deg"])
                + f" ({_repetitions(b['repetitions'])}, {_percent(b['yield'])} of parts there after them), "
                f"against {_percent(dropped)} as dropped" + _alone(b, _percent, "settled_yield")
                + _settled_worst_start(b)
                + ("" if b["proven"] else "; best found")
                + forced)
    rows = []
    target = best.get("target")
    if target is not None and not (target["forced"] and target["settled_yield"] >= 1 - 1e-9):
        rows.append(f"  the target ({faces_text(target['faces'])}): {how(target)}")
    shown = [b for b in best["poses"] if not (b["forced"] and b["settled_yield"] >= 1 - 1e-9)]
    # (A pose forced for certain is listed with the poses the part can be forced into.)  The
    # highest yields first, a few of them: a CAD part may have dozens of poses.
    shown.sort(key=lambda b: (-b["settled_yield"], b["pose"]))
    for b in shown[:BEST_YIELDS_SHOWN]:
        rows.append(f"  pose {b['pose']} ({faces_text(b['faces'])}): {how(b)}")
    if not rows:
        return []
    more = len(shown) - min(len(shown), BEST_YIELDS_SHOWN)
    rest = len(doc.get("poses", ())) - len(best["poses"])
    return ["Best yields where no strategy is certain (each step repeated until settled, within the "
            "feeder's limits):",
            *rows] + ([f"  … and {more} more pose{'s' if more > 1 else ''} (--json: best_yields)"] if more else []) \
        + ([f"  (no strategy brings the part to the other {f'{rest} poses' if rest > 1 else 'pose'} more often "
            "than it lies there as dropped)"] if rest > 0 else []) \
        + ([f"  ({best['note']})"] if best["note"] else [])


def cycle_yield_lines(doc: dict) -> list:
    """The best yields within the feeder's fixed wobbles a step (yields.py,
    ``cycle_search``): per pose, the best strategy with 1, 2, ... steps where a longer one
    does better, against the planner's strategy for a pose it forces."""
    budget = (doc.get("best_yields") or {}).get("fixed_cycle")
    if budget is None:
        return []
    if not budget["poses"] and budget.get("target") is None:
        return [f"Best yields within {budget['wobbles_per_step']} wobbles a step: {budget['note']}"] \
            if budget["note"] else []
    reps = budget["wobbles_per_step"]

    def pct(p: float) -> str:  # (near certain, more digits: a forced pose's strategies differ there)
        return f"{100 * p:.6g} %" if 0.999 <= p < 1 else _percent(p)

    def how(b) -> str:
        said = "; ".join(f"{pct(e['yield'])} in {e['length']} step{'s' if e['length'] > 1 else ''} at "
                         + ", ".join(f"{t:.2f}°" for t in e["tilts_deg"]) + f" ({e['cycle_s']:g} s)"
                         for e in b["front"]) or "no strategy within the cycle does better than lying as dropped"
        said += _worst_start(b, pct)
        own = b["planner"]
        if own is not None and not any((e["strategy"], e["tilts_deg"]) == (own["strategy"], own["tilts_deg"])
                                       for e in b["front"]):
            said += (f"; the planner's strategy {pct(own['yield'])} within the cycle{_alone(own, pct)} "
                     f"({_percent(own['settled_yield'])} once settled)")
        return said + ("" if b["proven"] else "; best found")
    entries = [(f"the target ({faces_text(budget['target']['faces'])})", budget["target"])] \
        if budget.get("target") is not None else []
    # The highest best yields first, a few of them (a CAD part may have dozens of poses); a
    # forced pose nothing within the cycle serves, last.
    ranked = cycle_ranked(budget) + [b for b in budget["poses"] if not b["front"]]
    entries += [(f"pose {b['pose']} ({faces_text(b['faces'])})", b) for b in ranked[:BEST_YIELDS_SHOWN]]
    more = len(ranked) - min(len(ranked), BEST_YIELDS_SHOWN)
    return [f"Best yields within {reps} wobbles a step (a line with a fixed cycle; the best in each number "
            "of steps where more steps do better):",
            *[f"  {name}: {how(b)}" for name, b in entries]] \
        + ([f"  … and {more} more pose{'s' if more > 1 else ''} (--json: best_yields.fixed_cycle)"] if more else []) \
        + ([f"  ({budget['note']})"] if budget["note"] else [])


def _worst_start(b: dict, pct) -> str:
    """What a pose's fixed cycle leaves from the worst face a part may start on: its best
    strategy's where it is less than the yield (older documents: nothing), and the best for
    that worst start where another strategy does better."""
    last = b["front"][-1] if b["front"] else None
    said = "" if last is None else _alone(last, pct)
    top = (b.get("worst_start_front") or [None])[-1]
    if top is not None and (last is None or (top["strategy"], top["tilts_deg"]) != (last["strategy"], last["tilts_deg"])):
        said += _every_face(top, pct(top["worst_start"]["yield"]),
                            f"in {top['length']} step{'s' if top['length'] > 1 else ''}") + f" ({top['cycle_s']:g} s)"
    return said


def _settled_worst_start(b: dict) -> str:
    """A pose's settled best yield from every face a part may start on, where another
    strategy does better from the worst of them than the best strategy does (older
    documents: nothing)."""
    w = b.get("worst_start_strategy")
    if w is None or w["strategy"] == b["strategy"]:
        return ""
    return _every_face(w, _percent(w["settled_yield"]), f"with {_wobbles(w['length'])}")


def _every_face(e: dict, share: str, steps: str) -> str:
    """'; from every start face at least 44.3 % in 2 steps at 74.45°, 38.94°': a strategy
    ``e`` (its steps ``steps``, its tilts) that leaves ``share`` from the worst start face."""
    return f"; from every start face at least {share} {steps} at " + ", ".join(f"{t:.2f}°" for t in e["tilts_deg"])


def _alone(e: dict, pct, key: str = "yield") -> str:
    """', 86.5 % from face 0 alone': a strategy (its ``key`` yield: within the cycle, or
    settled) from its worst start face, where that reads differently from its yield (else the
    same from every face, as said; older documents: nothing)."""
    worst = e.get("worst_start")
    if worst is None or pct(worst[key]) == pct(e[key]):
        return ""
    return f", {pct(worst[key])} from face {worst['face']} alone"


def margin_lines(doc: dict, entry: dict) -> list:
    """How far the centre of mass may be off before the strategy ``entry`` stops working
    (margins.py): its COM margins, the limiting event, the worst direction and, per step,
    the tilts that work for every centre of mass within the COM tolerance."""
    m, tol = entry.get("com_margin"), doc.get("com_tolerance")
    if m is None or tol is None:
        return []
    error = doc["feeder"]["tilt_accuracy_deg"] / 2
    out = [f"COM margin: {m['radius']:.4g} ({percent(m['relative'], 3)} of the part's size {tol['part_size']:.4g}) "
           f"with exact tilts, {m['radius_with_tilt_error']:.4g} ({percent(m['relative_with_tilt_error'], 3)}) "
           f"with the feeder's tilt error of ±{error:g}°",
           f"  limited by: {m['limit']['text']}; worst direction {_vector(m['direction'])}"]
    for i, w in enumerate(entry["robust_window_deg"]):
        span = "no tilt works" if w is None else f"tilts {w[0]:.2f}°–{w[1]:.2f}° work"
        out.append(f"  step {i + 1}, centre of mass anywhere within com_tolerance {tol['setting']} "
                   f"({tol['radius']:.3g}): {span}")
    if m["tilt_margin_deg"] is not None and entry["length"]:
        out.append(f"  tilt error every step tolerates then: ±{m['tilt_margin_deg']:.2f}°")
    return out


def _axes(sym: dict) -> str:
    """'a 4-fold axis, 4 2-fold axes' from the document's symmetry axes."""
    folds: dict = {}
    for a in sym["axes"]:
        folds[a["fold"]] = folds.get(a["fold"], 0) + 1
    return ", ".join(f"a {k}-fold axis" if c == 1 else f"{c} {k}-fold axes" for k, c in folds.items())


def symmetry_lines(doc: dict) -> list:
    """The part's symmetry and, when they are not single faces, its poses."""
    sym, poses = doc["symmetry"], doc["poses"]
    mirror = "; also mirror-symmetric (mirror images stay different poses)" if sym["mirror"] else ""
    if sym["order"] == 1:
        head = f"Symmetry: no rotation maps the part onto itself{mirror}"
    else:
        head = f"Symmetry: {sym['order']} rotations about the centre of mass ({_axes(sym)}){mirror}"
    declared = sym["declared"]
    if declared["distinct_faces"]:
        head += "; declared distinct_faces: every resting face is a pose of its own"
    elif declared["marked_faces"]:
        marks = "; ".join(faces_text(g) for g in declared["marked_faces"])
        head += f"; marked {marks}: {sym['used_order']} of the rotations make poses the same"
    if declared["same_poses"]:
        head += "; declared the same: " + "; ".join(faces_text(g) for g in declared["same_poses"])
    if all(len(p["faces"]) == 1 for p in poses):
        twins = [f"faces {p['faces'][0]} and {poses[p['mirror_pose']]['faces'][0]}" for p in poses
                 if p["mirror_pose"] is not None and p["mirror_pose"] > p["id"]]
        return [head + " — every resting face is a pose of its own"
                + (f" (mirror images of each other: {'; '.join(twins)})" if twins else "")]
    out = [head, f"{len(poses)} pose{'s' if len(poses) > 1 else ''} (resting states up to the part's symmetry):"]
    for p in poses:
        mirror_of = p["mirror_pose"]
        twin = f", the mirror image of pose {mirror_of}" if mirror_of is not None and mirror_of != p["id"] else ""
        out.append(f"  pose {p['id']}: {faces_text(p['faces'])}{twin}")
    return out


def _in_poses(doc: dict) -> bool:
    return any(len(p["faces"]) > 1 for p in doc["poses"])


def _where(doc: dict, faces, poses) -> str:
    """Where a strategy leaves the part: 'in pose 0, on faces {0, 1}' or 'on face 3'."""
    if not _in_poses(doc):
        return f"on {faces_text(faces)}"
    return f"in {_poses_text(poses)}, on {faces_text(faces)}"



def disagreement_lines(doc: dict, entry: dict) -> list:
    """Where a wobble's physics does not do what the plan counts on (``probability_fields.disagreements``),
    a line per step and group of faces."""
    return [f"at step {d['step']} ({d['tilt_deg']:.2f}°) the wobble physics takes a part from {faces_text(d['faces'])} "
            f"({_percent(d['share'])} of parts then) to {faces_text(d['physics'])}, not to {faces_text(d['plan'])} as the "
            "plan counts on (docs/theory.md, \"Kernel check\")" for d in disagreements(doc, entry)]


def feeder_has_own_outcomes(doc: dict) -> bool:
    """Whether the feeder's own levels force face sets the geometric outcomes do not list
    (the answer's "Within this feeder's limits" block; a planar document's too)."""
    geometric = [o["faces"] for o in doc["outcomes"]]
    return any(o["faces"] not in geometric for o in doc["feasible_outcomes"])


def infeasible_line(doc: dict) -> str:
    """The answer's line under a recommended strategy the feeder cannot perform (the 3-D
    and the planar answer; the page and the booklet say so too)."""
    return ("  not within this feeder's limits: the flags below say which step it cannot perform"
            + ("; what it can do is listed under \"Within this feeder's limits\" below"
               if feeder_has_own_outcomes(doc) else ""))


def answer(doc: dict, name: str) -> list:
    """The lines that answer "what can this part be forced onto, and how?"."""
    fd = doc["feeder"]
    faces = face_records(doc)
    resting = sum(f["resting"] for f in faces)
    out = [f"Part {name}: {len(faces)} hull faces, {resting} of them resting faces (model {doc['model']})",
           *symmetry_lines(doc),
           f"Feeder: tilt accuracy {fd['tilt_accuracy_deg']:g}°, maximum tilt {fd['max_tilt_deg']:g}°, "
           f"at most {fd['max_wobbles']} wobbles", ""]
    best = doc["recommended"]
    if best is None:
        out.append("Recommended: none (" + ("the declared target cannot be reached" if "target" in doc
                                            else "no strategy") + ")")
    else:
        out.append(f"Recommended: {_wobbles(best['length'])} leaving the part {_where(doc, best['faces'], best['poses'])} "
                   f"({best['reason']})")
        out += ["  " + s for s in _steps(best)] or ["  nothing to do: the part already rests there"]
        if not best["feasible"]:
            out.append(infeasible_line(doc))
        if best.get("yield") is not None:
            cycle = "" if best["cycle_s"] is None else f", {best['cycle_s']:.4g} s per part at {fd['wobble_s']:g} s a wobble"
            out.append(f"  ends on {ends_on(best) or faces_text(best['faces'])}; {_repetitions(best['repetitions'])} "
                       f"({best['expected_wobbles']:.3g} wobbles expected){cycle}")
        if best["length"] and "table_speed" in doc:
            out.append("  " + ramp_words(doc["table_speed"]))
        out += ["  " + line for line in disagreement_lines(doc, best)]
        out += ["  " + line for line in margin_lines(doc, best)]
    out.append("")
    if doc["flags"]:
        out.append("Flags:")
        out += [f"  {f['code']}: {f['reason']}" for f in doc["flags"]]
    else:
        out.append("Flags: none")
    if doc["notices"]:
        out.append("Notices (not flags):")
        out += [f"  {f['code']}: {f['reason']}" for f in doc["notices"]]
    fixes = advice_lines(doc)
    if fixes:
        out.append("What would fix it (each checked by planning again):")
        out += [f"  {line}" for line in fixes]
    out.append("")
    if _in_poses(doc):
        if doc["orientable_poses"]:
            out.append("Poses the part can be forced into, one at a time:")
            out += [f"  pose {s['pose']} ({faces_text(s['faces'])}): {_summary(s)}"
                    + ("" if s["outcome"] == s["faces"] else f", leaving it on {faces_text(s['outcome'])}")
                    for s in doc["orientable_poses"]]
        else:
            out.append("No single pose can be forced.")
    out += best_yield_lines(doc)
    out += cycle_yield_lines(doc)
    orientable = doc["orientable_faces"]
    if orientable:
        out.append("Faces the part can be forced onto, one at a time:")
        out += [f"  face {s['face']}: {_summary(s)}" for s in orientable]
    else:
        out.append("No single face can be forced" + (" (a pose can, above)." if doc["orientable_poses"] else "."))
    out.append("Smallest face sets the part can be forced onto (minimal outcomes):")
    out += [f"  {faces_text(s['faces'])}" + (f" ({_poses_text(s['poses'])})" if _in_poses(doc) else "")
            + f": {_summary(s)}" for s in doc["outcomes"]]
    if feeder_has_own_outcomes(doc):
        out.append("Within this feeder's limits, the smallest face sets are:")
        out += [f"  {faces_text(s['faces'])}: {_summary(s)}" for s in doc["feasible_outcomes"]]
    if "target" in doc:
        t = doc["target"]
        pt = t["pose_target"]
        if not t["faces"]:
            out.append(f"Target: no resting face matches it (the nearest is face {t['nearest_face']}, "
                       f"{t['nearest_angle_deg']:.2f}° from the direction)")
        elif t["reachable"]:
            out.append(f"Target {faces_text(t['faces'])}: reached on {faces_text(t['outcome'])} by {_summary(t)}")
        else:
            out.append(f"Target {faces_text(t['faces'])}: cannot be reached by any strategy")
        if t["faces"] and pt["faces"] != t["faces"]:
            out.append(f"Target up to the part's symmetry, {_poses_text(pt['poses'])} ({faces_text(pt['faces'])}): "
                       + (f"reached on {faces_text(pt['outcome'])} by {_summary(pt)}" if pt["reachable"]
                          else "cannot be reached by any strategy"))
    out += [f"WARNING: {w}" for w in doc["warnings"]]
    return out


def plan_table(plan: PartPlan, doc: dict, name: str, verbose: bool = False) -> str:
    """The plain-text answer for ``analyzer plan``; with ``verbose`` the faces, the
    transition angles and the actions with their recurrent classes after it."""
    out = answer(doc, name)
    if not verbose:
        out += ["", "(--verbose lists the faces, transition angles and actions; --json gives the full document)"]
        return "\n".join(out) + "\n"
    f, t, sp, h = plan.faces, plan.transitions, plan.spectrum, plan.hierarchy
    out += ["", f"Centre of mass ({plan.com_source}): " + ", ".join(f"{x:.6g}" for x in plan.com), "",
            "Faces (id, outward normal, area, resting):"]
    for i in range(f.n):
        n = f.normals[i]
        out.append(f"  face {i:<4d} ({n[0]: .4f}, {n[1]: .4f}, {n[2]: .4f})  {f.areas[i]:.6g}  "
                   f"{'resting' if h.resting[i] else 'unstable'}")
    out += ["", "Transition angles (degrees; -inf: the part leaves that face with the table flat):"]
    for a, b, x in zip(t.src.tolist(), t.dst.tolist(), t.angle.tolist()):
        out.append(f"  face {a:>4d} -> face {b:<4d} {_deg(x)}")
    out += ["", "Actions (window of tilts that performs it, recommended tilt, recurrent classes):"]
    for k in range(sp.m + 1):
        label = "flat" if k == 0 else f"above {_deg(sp.levels[k - 1])}°"
        classes = " ".join("{" + ", ".join(map(str, c[:12])) + (", …" if len(c) > 12 else "") + "}"
                           for c in h.classes[k][:8]) + (" …" if len(h.classes[k]) > 8 else "")
        out.append(f"  A{k:<3d} {label:>16}  window {_deg(sp.window_lo[k])}–{_deg(sp.window_hi[k])}°  "
                   f"tilt {_deg(sp.tilt[k])}°  {len(h.classes[k])} classes: {classes}")
    return "\n".join(out) + "\n"
