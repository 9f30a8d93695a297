"""The per-part JSON document (a public interface: extend it, never rename a field).

Degrees for every angle, the mesh's own units and coordinates for lengths.  Floats are
rounded (12 significant digits for geometry, 1e-9 degree for angles) so that the same
inputs give byte-identical files on any machine, number of workers or backend.

Size stays linear in the hull: ``class_tree`` (always) is the merge tree the recurrent
classes of every level are read from.  A part with at most ``FULL_LISTS_MAX_FACES`` hull
faces also has the record lists ``faces`` and ``transitions``, and ``classes`` if that
holds at most ``CLASSES_MAX_IDS`` face ids (it is quadratic in the hull); a larger part
has the same data as the columns ``face_table`` and ``transition_table`` instead, unless
``full_lists`` asks for all three lists.
``face_records``, ``transition_records`` and ``level_classes`` read either form.
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import __version__
from .advice import advice
from .analyze import PartPlan
from .flags import part_flags, part_notices
from .margins import Event, StrategyMargin
from .probability_fields import (best_yield_fields, cycle_yield_fields, document_fields, face_columns, face_fields,
                                 pose_drop, strategy_fields)
from .recommend import recommended
from .strategy import Strategy
from .table_speed import table_speed
from .symmetry import rotation_axes
from .vectors import unique_rows
from .yields import best_yields, cycle_yields

SCHEMA_VERSION = 1
#: Parts with more hull faces get the columns instead of the record lists (docs/catalog.md).
FULL_LISTS_MAX_FACES = 2000
#: ``classes`` is written only when it holds at most this many face ids (else: class_tree).
CLASSES_MAX_IDS = 200_000


def _g(x: float) -> float:
    return float(f"{float(x):.12g}")


def _deg(x: float) -> float | None:
    if not math.isfinite(x):
        return None
    return round(math.degrees(x), 9) + 0.0


def _vec(v, decimals: int = 12) -> list:
    """Rounded to a fixed number of decimals, so that noise far below the part's size
    (a normal's -4e-17) prints as 0; + 0.0 turns -0.0 into 0.0."""
    return [round(x, decimals) + 0.0 for x in np.asarray(v, dtype=float).tolist()]


def _strategy(plan: PartPlan, s: Strategy, faces=None) -> dict:
    """A strategy's fields; ``faces``: where it should leave the part (its yield's faces;
    default its outcome)."""
    sp = plan.spectrum
    out = {
        "strategy": list(s.actions),
        "tilts_deg": [_deg(sp.tilt[k]) for k in s.actions],
        "windows_deg": [[_deg(sp.window_lo[k]), _deg(sp.window_hi[k])] for k in s.actions],
        "min_window_deg": _deg(s.min_window),
        "length": len(s.actions),
        "exact": s.exact,
        "feasible": s.feasible,
        **strategy_fields(plan.probabilities, s.actions, s.outcome if faces is None else faces, plan.feeder),
    }
    if plan.margins is not None:
        m = plan.margins.of(s)
        out["robust_window_deg"] = [None if w is None else [_deg(w[0]), _deg(w[1])] for w in m.robust_windows]
        out["com_margin"] = _com_margin(m, plan.margins.size)
        alt = plan.margins.alternative(s)
        if alt is not None:
            out["robust_alternative"] = _strategy(plan, alt)
    return out


def _event(ev: Event) -> dict:
    out = {"event": ev.kind, "distance": _g(ev.distance), "direction": _vec(ev.direction), "from": ev.src}
    if ev.dst is not None:
        out["to"] = ev.dst
    if ev.kind == "tilt":
        out.update(step=ev.step + 1, tilt_deg=_deg(ev.tilt), angle_deg=_deg(ev.angle))
    out["text"] = ev.text()
    return out


def _com_margin(m: StrategyMargin, size: float) -> dict:
    """A strategy's COM margin (margins.py): lengths in mesh units, ``relative`` to the
    part's diameter, the worst direction a unit vector, ``step`` 1-based."""
    return {
        "radius": _g(m.radius),
        "relative": _g(m.radius / size),
        "direction": _vec(m.limit.direction),
        "limit": _event(m.limit),
        "radius_with_tilt_error": _g(m.radius_with_tilt_error),
        "relative_with_tilt_error": _g(m.radius_with_tilt_error / size),
        "limit_with_tilt_error": _event(m.limit_with_tilt_error),
        "tilt_margin_deg": None if m.tilt_margin is None else _deg(m.tilt_margin),
    }


def _pose_fields(plan: PartPlan) -> dict:
    """The part's symmetry, its poses and the poses it can be forced into (poses.py).
    Rotations are about the centre of mass, in the mesh frame: x -> R (x - com) + com."""
    P, f = plan.poses, plan.faces
    sym = P.symmetry
    return {
        "symmetry": {
            "order": sym.order,
            "rotations": [[_vec(row) for row in r] for r in sym.rotations],
            "axes": [{"axis": _vec(axis), "fold": fold} for axis, fold in rotation_axes(sym.rotations)],
            "mirror": sym.mirror,
            "tol": sym.tol,
            "used_order": len(P.used),
            "declared": P.declared.as_dict(),
        },
        "poses": [
            {"id": p, "faces": list(faces), "area": _g(f.areas[faces[0]]), "normal": _vec(f.normals[faces[0]]),
             "mirror_pose": P.mirror_of[p] if P.mirror_of[p] >= 0 else None,
             "drop_probability": pose_drop(plan.probabilities, faces)}
            for p, faces in enumerate(P.members)
        ],
        "orientable_poses": [
            {"pose": p, "faces": list(P.members[p]), "outcome": list(s.outcome), **_strategy(plan, s)}
            for p, s in P.orientable
        ],
    }


def plan_to_dict(plan: PartPlan, part: str | None = None, full_lists: bool | None = None,
                 advise: bool = True) -> dict:
    """The JSON contract of ``analyzer plan --json`` and of ``parts/<part>.json``: the
    plan, the feeder it was made for, its recommended strategy (``recommend.py``), its
    flags (``flags.py``) and, with ``advise``, what would fix them (``advice.py``).
    ``full_lists``: the record lists ``faces``, ``transitions`` and ``classes`` (True),
    the columns and the tree alone (False), or by the part's size (None: see the
    module's docstring)."""
    f, t, sp, P = plan.faces, plan.transitions, plan.spectrum, plan.poses
    with_classes = full_lists or (full_lists is None and plan.hierarchy.class_entries() <= CLASSES_MAX_IDS)
    if full_lists is None:
        full_lists = f.n <= FULL_LISTS_MAX_FACES
    with_classes = with_classes and full_lists
    # Lengths to 1e-12 of the part's size, whatever its units.
    dec = 12 - int(math.floor(math.log10(f.size)))
    orientable = {face for face, _ in plan.orientable}
    resting = plan.hierarchy.resting.tolist()
    stable = t.stable.tolist()
    doc = {
        "schema_version": SCHEMA_VERSION,
        "analyzer_version": __version__,
        "part": part,
        "model": plan.params.model,
        "params": plan.params.as_dict(),
        "feeder": plan.feeder.as_dict(),
        "com": _vec(plan.com, dec),
        "com_source": plan.com_source,
        "warnings": list(plan.warnings),
        "n_triangles": plan.n_triangles,
        "watertight": plan.watertight,
    }
    if full_lists:
        doc["faces"] = [
            {
                "id": i,
                "normal": _vec(f.normals[i]),
                "area": _g(f.areas[i]),
                "centroid": _vec(f.centroids[i], dec),
                "stable": stable[i],
                "resting": resting[i],
                "orientable": i in orientable,
                "pose": int(P.pose_of[i]) if P.pose_of[i] >= 0 else None,
                "com_height": _g(t.height[i]),
                "vertices": [_vec(p, dec) for p in f.polygons[i]],
                **face_fields(plan.probabilities, i),
            }
            for i in range(f.n)
        ]
        doc["transitions"] = [
            {"from": int(a), "to": int(b), "angle_deg": _deg(x), "action": int(k)}
            for a, b, x, k in zip(t.src.tolist(), t.dst.tolist(), t.angle.tolist(), sp.level_of.tolist())
        ]
    else:
        doc["face_table"] = _face_table(plan, dec, orientable)
        doc["transition_table"] = {
            "from": t.src.tolist(), "to": t.dst.tolist(), "angle_deg": [_deg(x) for x in t.angle.tolist()],
            "action": sp.level_of.tolist()}
    doc.update({
        "actions": [
            {
                "index": k,
                "angle_deg": None if k == 0 else _deg(sp.levels[k - 1]),
                "window_deg": [_deg(sp.window_lo[k]), _deg(sp.window_hi[k])],
                "tilt_deg": _deg(sp.tilt[k]),
            }
            for k in range(sp.m + 1)
        ],
        # The dynamic model's classes are not nested in the tilt: no merge tree, always the list.
        "class_tree": _class_tree(plan.hierarchy) if plan.wobbles is None else None,
        **({"classes": [[list(c) for c in level] for level in plan.hierarchy.classes]}
           if with_classes or plan.wobbles is not None else {}),
        "initial": list(plan.initial),
        **document_fields(plan.probabilities),
    })
    if plan.wobbles is not None:
        doc.update(_dynamic(plan))
    doc.update((k, v) for k, v in judged(plan).items() if k not in doc)
    doc["best_yields"] = best_yield_fields(best_yields(plan), sp, _deg)
    if doc["best_yields"] is not None:
        doc["best_yields"]["fixed_cycle"] = cycle_yield_fields(cycle_yields(plan), sp, _deg)
    if advise:
        doc["advice"] = advice(plan, doc, judged)
    return doc


def judged(plan: PartPlan) -> dict:
    """What the recommendation, the flags and the notices read of a plan's document, with
    them: the feeder, the COM's source and warnings, the strategies, the symmetry and poses,
    the COM tolerance, the target, the recommended strategy, the flags and the notices, in
    the document's order (cheap: no faces, transitions or classes)."""
    P = plan.poses
    doc = {
        "feeder": plan.feeder.as_dict(),
        "com_source": plan.com_source,
        "warnings": list(plan.warnings),
        "outcomes": [{"faces": list(s.outcome), "poses": list(P.of(s.outcome)), **_strategy(plan, s)}
                     for s in plan.outcomes],
        "orientable_faces": [{"face": face, "pose": int(P.pose_of[face]), **_strategy(plan, s)}
                             for face, s in plan.orientable],
        "feasible_outcomes": [{"faces": list(s.outcome), "poses": list(P.of(s.outcome)), **_strategy(plan, s)}
                              for s in plan.feasible_outcomes],
        **_pose_fields(plan),
    }
    if plan.margins is not None:
        doc["com_tolerance"] = {"setting": plan.params.com_tolerance, "radius": _g(plan.margins.tolerance),
                                "relative": _g(plan.margins.tolerance / plan.margins.size),
                                "part_size": _g(plan.margins.size)}
    if plan.params.model == "dynamic":
        doc["table_speed"] = table_speed(plan.faces.size, plan.params.units)
    if plan.target is not None:
        doc["target"] = target_record(plan.target, lambda s: _strategy(plan, s, plan.target.faces))
        ps = P.target_strategy
        doc["target"]["pose_target"] = {
            "poses": list(P.target), "faces": list(P.faces_of(P.target)), "reachable": ps is not None,
            **({"outcome": list(ps.outcome), "outcome_poses": list(P.of(ps.outcome)), **_strategy(plan, ps)}
               if ps is not None else {}),
        }
    doc["recommended"] = recommended(doc)
    doc["flags"] = part_flags(doc)
    doc["notices"] = part_notices(doc)
    return doc



def target_record(target, strategy_fields) -> dict:
    """The document's ``target``: the declared faces, whether they are reachable, the
    shortest strategy into them (``strategy_fields(strategy)``: its per-strategy fields),
    and the resting face nearest a target direction no face matched (degrees)."""
    s = target.strategy
    out = {"faces": list(target.faces), "reachable": s is not None,
           **({"outcome": list(s.outcome), **strategy_fields(s)} if s is not None else {})}
    if target.nearest is not None:
        out.update(nearest_face=target.nearest[0], nearest_angle_deg=_deg(target.nearest[1]))
    return out

def _dynamic(plan: PartPlan) -> dict:
    """The dynamic model's extra fields: the inertia it used and, per action, the
    one-wobble transitions over its window ([from, to] face pairs; ``rolls_away``: the
    faces from which the part may roll away, ending anywhere) and the hazard tilts inside
    the window."""
    w = plan.wobbles
    size2 = plan.faces.size**2
    actions = []
    for k in range(w.m + 1):
        pairs = [[f, o] for f, o in w.edges[k] if o >= 0]
        away = sorted({f for f, o in w.edges[k] if o < 0})
        actions.append({"index": k, "transitions": pairs, "rolls_away": away,
                        "hazards_deg": [_deg(x) for x in w.hazards[k]]})
    return {
        "inertia": [[_g(x) if abs(x) > 1e-12 * size2 else 0.0 for x in row] for row in np.asarray(plan.gyration).tolist()],
        "inertia_source": plan.inertia_source,
        "wobbles": actions,
    }


def _face_table(plan: PartPlan, dec: int, orientable: set) -> dict:
    """The faces as columns: per face its outward normal, area and centre of mass height;
    the ids of the stable, resting and orientable faces; per face its pose (or None); the
    hull's distinct corners once (``vertices``) and per face its corners as indices into
    them, counter-clockwise seen from outside (``corners``)."""
    f, t, P = plan.faces, plan.transitions, plan.poses
    polys = np.concatenate(f.polygons)
    points, index = unique_rows(polys)
    cuts = np.cumsum([len(p) for p in f.polygons])[:-1]
    return {
        "normal": [_vec(v) for v in f.normals],
        "area": [_g(a) for a in f.areas.tolist()],
        "com_height": [_g(h) for h in t.height.tolist()],
        "stable": np.flatnonzero(t.stable).tolist(),
        "resting": np.flatnonzero(plan.hierarchy.resting).tolist(),
        "orientable": sorted(orientable),
        "pose": [int(p) if p >= 0 else None for p in P.pose_of.tolist()],
        "vertices": [_vec(p, dec) for p in points],
        "corners": [c.tolist() for c in np.split(index.ravel(), cuts)],
        **face_columns(plan.probabilities, f.n),
    }


def _class_tree(hier) -> dict:
    """The merge tree of the transition graphs' components (``classes.ClassHierarchy``):
    node f < n is face f, larger nodes are merged components; ``parent`` per node (-1 at a
    root); ``recurrent``: [node, k0, k1] for every node that is a recurrent class of G_k
    for k0 <= k < k1 (every class of every level is one)."""
    return {"parent": hier.parent.tolist(),
            "recurrent": np.stack([hier.span_node, hier.span_lo, hier.span_hi], axis=1).tolist()}


def face_records(doc: dict) -> list:
    """The document's ``faces`` records, built from ``face_table`` when it has no list
    (each ``centroid`` then computed as its polygon's area centroid)."""
    if "faces" in doc:
        return doc["faces"]
    ft = doc["face_table"]
    stable, resting, orientable = set(ft["stable"]), set(ft["resting"]), set(ft["orientable"])
    points = np.asarray(ft["vertices"], dtype=float).reshape(-1, 3)
    out = []
    for i, corners in enumerate(ft["corners"]):
        poly = points[corners]
        a, b, c = poly[0], poly[1:-1], poly[2:]
        w = np.linalg.norm(np.cross(b - a, c - a), axis=1)
        centroid = (w @ ((a + b + c) / 3)) / w.sum()
        out.append({"id": i, "normal": ft["normal"][i], "area": ft["area"][i], "centroid": centroid.tolist(),
                    "stable": i in stable, "resting": i in resting, "orientable": i in orientable,
                    "pose": ft["pose"][i], "com_height": ft["com_height"][i], "vertices": poly.tolist(),
                    **{k: ft[k][i] for k in ("drop_probability", "solid_angle_probability", "settles_on")
                       if ft.get(k) is not None}})
    return out


def transition_records(doc: dict) -> list:
    """The document's ``transitions`` records, built from ``transition_table`` if need be."""
    if "transitions" in doc:
        return doc["transitions"]
    tt = doc["transition_table"]
    return [{"from": a, "to": b, "angle_deg": x, "action": k}
            for a, b, x, k in zip(tt["from"], tt["to"], tt["angle_deg"], tt["action"])]


def level_classes(doc: dict) -> list:
    """Per action k, the recurrent classes of G_k (sorted face-id lists, sorted by smallest
    face), from ``classes`` or read off ``class_tree``."""
    if "classes" in doc:
        return doc["classes"]
    tree = doc["class_tree"]
    parent = tree["parent"]
    n = len(face_records(doc)) if "faces" in doc else len(doc["face_table"]["area"])
    kids: dict = {}
    for child, p in enumerate(parent):
        kids.setdefault(p, []).append(child)
    faces: dict = {}

    def leaves(t):
        if t not in faces:
            stack, out = [t], []
            while stack:
                u = stack.pop()
                if u < n:
                    out.append(u)
                stack.extend(kids.get(u, ()))
            faces[t] = sorted(out)
        return faces[t]

    levels = [[] for _ in doc["actions"]]
    for node, k0, k1 in tree["recurrent"]:
        for k in range(k0, k1):
            levels[k].append(leaves(node))
    return [sorted(level) for level in levels]


def _compact(value) -> str:
    return json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(",", ":"))


_COLUMNS = {"face_table", "transition_table", "class_tree"}


def dumps(doc: dict) -> str:
    """Canonical text of a document: one top-level key per line, and one element per line
    for lists of records (faces, transitions, actions, classes, outcomes), each compact.

    Readable with a pager or a diff, and fast (json's C encoder only serves compact
    output; indenting a big part's 1.5 million class entries took seconds)."""
    lines = []
    for key, value in doc.items():
        head = f" {_compact(key)}:"
        if isinstance(value, list) and value and isinstance(value[0], (dict, list)):
            body = ",\n  ".join(_compact(v) for v in value)
            lines.append(f"{head} [\n  {body}\n ]")
        elif isinstance(value, dict) and key in _COLUMNS:  # one column per line
            body = ",\n  ".join(f"{_compact(k)}: {_compact(v)}" for k, v in value.items())
            lines.append(f"{head} {{\n  {body}\n }}")
        else:
            lines.append(f"{head} {_compact(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
