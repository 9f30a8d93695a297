"""Plain text of a planar part's document (``analyzer plan`` without --json): the answer
first (the recommended tilts as the operator's steps, the flags, the edges and poses the
part can be forced onto), the tables only with --verbose.

A pure function of the document (``planar.serialize``), so it says exactly what the JSON
says, in the words of the 3-D answer (``analyzer/text.py``).  Degrees; tilts signed
(negative: to the left); edge ids are the document's "faces".
"""
from __future__ import annotations

from ..text import feeder_has_own_outcomes, infeasible_line


def edges_text(ids, limit: int = 12) -> str:
    """'edge 3' for one edge, 'edges {0, 3}' for several (at most ``limit`` listed)."""
    ids = list(ids)
    if len(ids) == 1:
        return f"edge {ids[0]}"
    more = f", … ({len(ids)} edges)" if len(ids) > limit else ""
    return "edges {" + ", ".join(map(str, ids[:limit])) + more + "}"


def _deg(x) -> str:
    return "-inf (rolls with the table flat)" if x is None else f"{x:.3f}"


def _side(t: float) -> str:
    return "left" if t < 0 else "right"


def _tilts(n: int) -> str:
    return "no tilt" if n == 0 else f"{n} tilt" + ("s" if n > 1 else "")


def steps_text(entry: dict) -> list:
    """The operator's steps of a strategy entry."""
    out = []
    for i, (t, w, b) in enumerate(zip(entry["tilts_deg"], entry["windows_deg"], entry["beliefs"]), 1):
        lo, hi = sorted(abs(x) for x in w)
        out.append(f"step {i}: tilt the table {abs(t):.2f}° to the {_side(t)} (any tilt between {lo:.2f}° and "
                   f"{hi:.2f}° to the {_side(t)} works), then set it flat: the part rests on {edges_text(b)}")
    return out


def _summary(entry: dict) -> str:
    tilts = ", ".join(f"{t:+.2f}°" for t in entry["tilts_deg"])
    notes = [] if entry["exact"] else ["best found, not proven shortest"]
    if not entry["feasible"]:
        notes.append("not within the feeder's limits")
    m = entry["com_margin"]
    notes.append(f"COM margin {m['radius']:.4g}")
    return _tilts(entry["length"]) + (f" at {tilts}" if tilts else "") + f" ({'; '.join(notes)})"


def answer(doc: dict, name: str) -> list:
    """The lines that answer "what can this profile be forced onto, and how?"."""
    fd = doc["feeder"]
    resting = sum(f["resting"] for f in doc["faces"])
    com = ", ".join(f"{x:.6g}" for x in doc["com"])
    out = [f"Part {name}: planar profile ({doc['source_kind']}), {len(doc['faces'])} hull edges, {resting} of them "
           f"resting edges; centre of mass ({doc['com_source']}) {com}",
           f"Feeder: tilt accuracy {fd['tilt_accuracy_deg']:g}°, maximum tilt {fd['max_tilt_deg']:g}°, "
           f"at most {fd['max_wobbles']} tilts; the table tilts left or right (negative: left), never wobbles", ""]
    best = doc["recommended"]
    if best is None:
        out.append("Recommended: none (" + ("the declared target cannot be reached" if "target" in doc
                                            else "no strategy") + ")")
    else:
        out.append(f"Recommended: {_tilts(best['length'])} leaving the part on {edges_text(best['faces'])} "
                   f"({best['reason']})")
        out += ["  " + s for s in steps_text(best)] or ["  nothing to do: the part already rests there"]
        if not best["feasible"]:
            out.append(infeasible_line(doc))
        m = best["com_margin"]
        out.append(f"  centre-of-mass margin {m['radius']:.4g} ({100 * m['relative']:.3g}% of the part's size); "
                   f"beyond it {m['limit']}")
    out.append("")
    out += ["Flags:"] + [f"  {f['code']}: {f['reason']}" for f in doc["flags"]] if doc["flags"] else ["Flags: none"]
    out.append("")
    if doc["orientable_faces"]:
        out.append("Edges the part can be forced onto, one at a time:")
        out += [f"  edge {s['face']}: {_summary(s)}" for s in doc["orientable_faces"]]
    else:
        out.append("No single edge can be forced.")
    sym = doc["symmetry"]
    if sym["order"] > 1:
        out.append(f"Poses ({sym['order']} rotations map the part onto itself; their edges cannot be told apart):")
        forced = {p["pose"]: p for p in doc["orientable_poses"]}
        out += [f"  pose {p['id']} {edges_text(p['faces'])}: " + (_summary(forced[p["id"]]) if p["id"] in forced
                                                                  else "cannot be forced") for p in doc["poses"]]
    out.append("Smallest edge sets the part can be forced onto (minimal outcomes):")
    out += [f"  {edges_text(s['faces'])}: {_summary(s)}" for s in doc["outcomes"]]
    if feeder_has_own_outcomes(doc):
        out.append("Within this feeder's limits, the smallest edge sets are:")
        out += [f"  {edges_text(s['faces'])}: {_summary(s)}" for s in doc["feasible_outcomes"]]
    simple = doc["simple_strategy"]
    if simple["applies"]:
        out.append(f"The seed's simple strategy (section 12): the largest angle, {abs(simple['angle_deg']):.3f}° "
                   f"{simple['direction']} from edge {simple['edge']}, is unique; a tilt of {simple['tilts_deg'][0]:+.2f}° "
                   f"leaves the part on edge {simple['face']}"
                   + ("" if simple["exact"] else " (the planner's choice is wider or shorter)"))
    else:
        out.append(f"The seed's simple strategy (section 12) does not apply: {simple['reason']}.")
    if "target" in doc:
        t = doc["target"]
        if not t["faces"]:
            out.append(f"Target: no resting edge matches it (the nearest is edge {t['nearest_face']}, "
                       f"{t['nearest_angle_deg']:.2f}° from the direction)")
        elif t["reachable"]:
            out.append(f"Target {edges_text(t['faces'])}: reached on {edges_text(t['outcome'])} by {_summary(t)}")
        else:
            out.append(f"Target {edges_text(t['faces'])}: cannot be reached by any strategy")
    if doc.get("section"):
        s = doc["section"]
        out.append(f"Section of the mesh by the plane through {s['point']} with normal {s['normal']}: a profile "
                   f"point (x, y) is the mesh point {s['origin']} + x {s['x_axis']} + y {s['y_axis']}")
    out += [f"WARNING: {w}" for w in doc["warnings"]]
    return out


def planar_table(doc: dict, name: str, verbose: bool = False) -> str:
    """The plain-text answer; with ``verbose`` the edges, their angles and the actions."""
    out = answer(doc, name)
    if not verbose:
        out += ["", "(--verbose lists the edges, their tipping angles and the actions; --json gives the full document)"]
        return "\n".join(out) + "\n"
    angle = {(t["from"], t["direction"]): t["angle_deg"] for t in doc["transitions"]}
    out += ["", "Edges (counter-clockwise from the bottom edge as drawn; outward normal, length, angles to tip "
                "right and left, degrees):"]
    for f in doc["faces"]:
        n = f["normal"]
        out.append(f"  edge {f['id']:<4d} ({n[0]: .4f}, {n[1]: .4f})  {f['length']:.6g}  "
                   f"{'resting ' if f['resting'] else 'unstable'}  right {_deg(angle[f['id'], 'right'])}  "
                   f"left {_deg(angle[f['id'], 'left'])}")
    out += ["", "Actions (signed window of tilts that performs it, recommended tilt, where the part ends from each edge):"]
    for a in doc["actions"]:
        lo, hi = a["window_deg"]
        label = "flat" if a["direction"] == "flat" else f"{a['direction']} above {abs(a['angle_deg']):.3f}°"
        ends = ("rolls on, never stops" if not a["rests"] else
                " ".join(f"{i}→{e}" for i, e in enumerate(a["map"][:24])) + (" …" if len(a["map"]) > 24 else ""))
        out.append(f"  A{a['index']:<3d} {label:>20}  window {lo:.3f} to {hi:.3f}°  tilt {a['tilt_deg']:+.3f}°  {ends}")
    if not doc["search_complete"]:
        out += ["", "NOTE: the search ran out of its budget; raise --budget for proven shortest strategies."]
    return "\n".join(out) + "\n"
