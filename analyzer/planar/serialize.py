"""The planar part's JSON document: the 3-D document's shape (``analyzer.serialize``)
where it applies, with ``"planar": true``, extended, never renamed.

* ``faces`` are the hull's edges, counter-clockwise from the bottom edge as drawn:
  ``normal`` is the 2-D outward normal, ``area`` the edge's length (also ``length``),
  ``centroid`` its midpoint, ``vertices`` its two ends (left end first as it rests).
* Tilts and windows in ``actions`` and in every strategy are **signed**: positive to the
  right (the part turns clockwise as drawn), negative to the left; a left window is
  [-hi, -lo].  Each strategy adds ``directions`` ("right"/"left"), ``beliefs`` (the
  edges the part may rest on after each tilt) and ``com_margin``.
* ``transitions`` add ``direction``; ``actions`` add ``direction``, ``rests`` (False
  for a window above every angle of its side: the part rolls on, never planned with)
  and ``map``: per edge, the edge the part rests on once the table is flat again (the
  action's deterministic transition graph; null where it rolls on; flat: settling).
* Added: ``profile`` (the material's outline: its boundary counter-clockwise, then its
  holes clockwise), ``symmetry``, ``poses``, ``orientable_poses``, ``simple_strategy`` (the seed's
  section-12 strategy), ``search_complete`` and, for a mesh section, ``section``.
* As in 3-D: ``feeder``, ``feasible`` per strategy, ``feasible_outcomes``, and the
  ``recommended`` strategy (``analyzer/recommend.py``) and ``flags``.

Rounded as the 3-D document is, so the same inputs give byte-identical files.
"""
from __future__ import annotations

import math

import numpy as np

from .. import __version__
from ..flags import part_flags, part_notices
from ..recommend import recommended
from ..serialize import SCHEMA_VERSION, _deg, _g, _vec, target_record
from ..strategy import Strategy
from .angles import LEFT, RIGHT
from .analyze import PlanarPlan
from .planner import stops

_SIDE = {RIGHT: "right", LEFT: "left", 0: "flat"}


def _signed_deg(direction: int, x: float) -> float | None:
    return _deg(-x if direction == LEFT else x)


def _window(plan: PlanarPlan, a: int) -> list:
    act = plan.actions
    d, lo, hi = int(act.direction[a]), float(act.window_lo[a]), float(act.window_hi[a])
    if a == 0:  # the flat table: every tilt below the first angle of its side
        first = {d: act.spectra[d].levels[0] if act.spectra[d].m else math.pi / 2 for d in (RIGHT, LEFT)}
        return [_deg(-first[LEFT]), _deg(first[RIGHT])]
    return [_deg(-hi), _deg(-lo)] if d == LEFT else [_deg(lo), _deg(hi)]


def _margin(plan: PlanarPlan, s: Strategy, dec: int) -> dict:
    m = plan.margin(s)
    return {"radius": round(m.radius, dec) + 0.0, "relative": _g(m.relative), "direction": _vec(m.direction),
            "limit": m.limit}


def _strategy(plan: PlanarPlan, s: Strategy, dec: int) -> dict:
    act = plan.actions
    return {
        "strategy": list(s.actions),
        "tilts_deg": [_signed_deg(int(act.direction[a]), act.tilt[a]) for a in s.actions],
        "windows_deg": [_window(plan, a) for a in s.actions],
        "min_window_deg": _deg(s.min_window),
        "length": len(s.actions),
        "exact": s.exact,
        "feasible": s.feasible,
        "directions": [_SIDE[int(act.direction[a])] for a in s.actions],
        "beliefs": [list(b) for b in plan.beliefs(s)],
        "com_margin": _margin(plan, s, dec),
    }


def _classes(plan: PlanarPlan, a: int) -> list:
    if a == 0:
        return [[int(i)] for i in np.flatnonzero(plan.angles.stable)]
    return [list(c) for c in stops(plan.actions, a, plan.edges.n)]


def planar_plan_to_dict(plan: PlanarPlan, part: str | None = None) -> dict:
    """The JSON contract of ``analyzer plan --polygon ... --json`` and of a planar part's
    ``parts/<part>.json`` (see the module docstring)."""
    e, ang, act = plan.edges, plan.angles, plan.actions
    n = e.n
    dec = 12 - int(math.floor(math.log10(e.size)))
    orientable = {face for face, _ in plan.orientable}
    transitions = []
    for i in range(n):
        for d in (RIGHT, LEFT):
            transitions.append({"from": i, "to": (i + d) % n, "angle_deg": _deg(float(ang.towards(d)[i])),
                                "action": int(act.transition_action[d][i]), "direction": _SIDE[d]})
    transitions.sort(key=lambda t: (t["from"], t["to"]))
    doc = {
        "schema_version": SCHEMA_VERSION,
        "analyzer_version": __version__,
        "part": part,
        "model": "physical",
        "params": plan.params.as_dict(),
        "feeder": plan.feeder.as_dict(),
        "com": _vec(plan.com, dec),
        "com_source": plan.com_source,
        "warnings": list(plan.warnings),
        "n_triangles": plan.source.n_triangles,
        "watertight": plan.source.watertight,
        "planar": True,
        "source_kind": plan.source.kind,
        "profile_area": _g(plan.profile.area),
        "profile": [[_vec(p, dec) for p in ring] for ring in plan.profile.outline],
        "faces": [
            {
                "id": i,
                "normal": _vec(e.normals[i]),
                "area": _g(e.lengths[i]),
                "length": _g(e.lengths[i]),
                "centroid": _vec(e.midpoints[i], dec),
                "stable": bool(ang.stable[i]),
                "resting": bool(ang.stable[i]),
                "orientable": i in orientable,
                "com_height": _g(ang.height[i]),
                "vertices": [_vec(p, dec) for p in e.ends(i)],
            }
            for i in range(n)
        ],
        "transitions": transitions,
        "actions": [
            {
                "index": a,
                "angle_deg": None if a == 0 else _signed_deg(int(act.direction[a]), act.angle[a]),
                "window_deg": _window(plan, a),
                "tilt_deg": _signed_deg(int(act.direction[a]), act.tilt[a]),
                "direction": _SIDE[int(act.direction[a])],
                "rests": bool(act.rests[a]),
                "map": [None if x < 0 else int(x) for x in plan.maps[a].tolist()],
            }
            for a in range(act.count)
        ],
        "classes": [_classes(plan, a) for a in range(act.count)],
        "initial": list(plan.initial),
        "outcomes": [{"faces": list(s.outcome), "poses": _poses_of(plan, s.outcome), **_strategy(plan, s, dec)}
                     for s in plan.outcomes],
        "orientable_faces": [{"face": face, **_strategy(plan, s, dec)} for face, s in plan.orientable],
        "feasible_outcomes": [{"faces": list(s.outcome), "poses": _poses_of(plan, s.outcome), **_strategy(plan, s, dec)}
                              for s in plan.feasible_outcomes],
        "symmetry": {
            "order": plan.symmetry.order,
            "rotations": [[_vec(row) for row in r] for r in plan.symmetry.rotations],
            "mirror": plan.symmetry.mirror,
            "mirror_axes": [_vec(u) for u in plan.symmetry.mirror_axes],
        },
        "poses": [{"id": p.id, "faces": list(p.faces), "area": _g(e.lengths[p.faces[0]]),
                   "normal": _vec(e.normals[p.faces[0]])} for p in plan.poses],
        "orientable_poses": [{"pose": p.id, "faces": list(p.faces), "outcome": list(s.outcome),
                              **_strategy(plan, s, dec)} for p, s in plan.orientable_poses],
        "simple_strategy": _simple(plan, dec),
        "search_complete": plan.search_complete,
    }
    if plan.source.section is not None:
        doc["section"] = {k: _vec(v) for k, v in plan.source.section.items()}
    if plan.target is not None:
        doc["target"] = target_record(plan.target, lambda s: _strategy(plan, s, dec))
    doc["recommended"] = recommended(doc)
    doc["flags"] = part_flags(doc)
    doc["notices"] = part_notices(doc)
    return doc


def _poses_of(plan: PlanarPlan, faces) -> list:
    return sorted({p.id for p in plan.poses for f in faces if f in p.faces})


def _simple(plan: PlanarPlan, dec: int) -> dict:
    s = plan.simple
    if not s.applies:
        return {"applies": False, "reason": s.reason}
    return {"applies": True, "reason": s.reason, "edge": s.edge, "direction": _SIDE[s.direction],
            "angle_deg": _signed_deg(s.direction, s.angle), "face": s.outcome,
            **_strategy(plan, plan.simple_strategy, dec)}
