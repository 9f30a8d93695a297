"""The recommended strategy of a part: the one plan the summary, the flags, the index,
the part page, the booklet and ``analyzer plan`` all show.  This module is the only
place that chooses it.

The rule, on a part document (``serialize.plan_to_dict``):

1. A part that declares a target: the strategy into the target's poses (the target up to
   the part's symmetry, ``target.pose_target``: the target's own strategy when the target
   is already a union of poses; a planar part's own target), or none if it cannot be
   reached.
2. Otherwise the candidates are the strategies forcing a single pose (orientable poses,
   poses.py: a part oriented up to its symmetry is oriented); if there are none, those
   reaching the minimal outcomes with the fewest poses, then the fewest faces.
3. Among the candidates: the fewest feeder problems (``Feeder.strategy_problems``: a step
   the table cannot perform, more wobbles than it may spend), then the fewest wobbles,
   then the largest COM margin on this feeder (``com_margin.radius_with_tilt_error``,
   margins.py; a planar part's ``com_margin.radius``; compared to 6 significant digits so
   that float noise between symmetric faces does not decide), then the fewest expected
   wobbles (repetitions included: ``probability.py``, also to 6 significant digits; a
   strategy without probabilities counts as none), then the widest narrowest window, then
   the lowest face ids.  (A plan that keeps working when the part's COM is off beats a
   faster one; where the margins tie, as between symmetric faces, the faster wins.)

Every candidate comes with the more robust alternative the document may hold for it
(``robust_alternative``: no more wobbles into the same faces, a larger COM margin; the
target's strategy too), and the same ranking decides between them; ``"alternative":
true`` says the alternative was chosen.

The planner already prefers strategies the feeder can perform (``Strategy.feasible``), so
a candidate with problems is one for which no better strategy exists.  A pose strategy
is never longer than a face strategy inside the pose (the search stops on any face of
the pose), so orientable faces are no candidates of their own.
"""
from __future__ import annotations

from .feeder import Feeder

#: Where a recommended strategy comes from in the document ("orientable_faces" is kept
#: for documents written before poses existed; the rule no longer picks it).
SOURCES = ("target", "orientable_faces", "outcomes", "orientable_poses")


def reached(entry: dict) -> list:
    """Face ids a strategy entry of a document leaves the part on."""
    if "face" in entry:
        return [entry["face"]]
    return list(entry["outcome"] if "outcome" in entry else entry["faces"])


def poses_of(doc: dict, faces) -> list:
    """The poses of some faces of a document (sorted)."""
    faces = set(faces)
    return [p["id"] for p in doc["poses"] if faces & set(p["faces"])]


def pose_target(doc: dict) -> dict:
    """The declared target up to the part's symmetry (a planar document's target is its own)."""
    return doc["target"].get("pose_target", doc["target"])


def problems(entry: dict, feeder: Feeder, planar: bool = False) -> list:
    """The feeder problems [(code, reason)] of a strategy entry (``planar``: of a planar
    part, whose steps are tilts)."""
    # Magnitudes: a planar part's left tilts and windows are negative, [-hi, -lo].
    windows = [sorted((abs(lo), abs(hi))) for lo, hi in entry["windows_deg"]]
    return feeder.strategy_problems(windows, entry["length"], planar)


def recommended(doc: dict) -> dict | None:
    """The recommended strategy of an ok part document (see the module docstring), as
    {"from": one of SOURCES, "index": its position in that list (None for the target),
    "alternative": whether it is that entry's robust_alternative, "faces": the faces it
    leaves the part on, "poses": their poses, "reason": why it was chosen, and the strategy
    entry's own fields}; None if a declared target cannot be reached or there is no
    strategy at all."""
    feeder = Feeder(**doc["feeder"])

    def rank(item):
        s = item[1]
        m = s.get("com_margin", {})
        margin = float(f"{m.get('radius_with_tilt_error', m.get('radius', 0.0)):.6g}")
        expected = float(f"{s.get('expected_wobbles') or 0.0:.6g}")
        return (len(problems(s, feeder)), s["length"], -margin, expected, -s["min_window_deg"], reached(s), item[2])

    if "target" in doc:
        t = pose_target(doc)
        if not t["reachable"]:
            return None
        why = ("it reaches the declared target" if t["faces"] == doc["target"]["faces"] else
               f"it reaches the declared target up to the part's symmetry (poses {_ids(t['poses'])})")
        return _entry(doc, min(_choices(None, t), key=rank), "target", why)
    source, pool = "orientable_poses", list(enumerate(doc["orientable_poses"]))
    why = "it forces a single pose"
    if len(doc["poses"]) == 1 and pool:
        why = "the part has one pose only: it is oriented however it lands"
    if not pool:
        fewest = min(((len(o["poses"]), len(o["faces"])) for o in doc["outcomes"]), default=None)
        source = "outcomes"
        pool = [(i, o) for i, o in enumerate(doc["outcomes"]) if (len(o["poses"]), len(o["faces"])) == fewest]
        why = (f"no single pose can be forced; it reaches one of the smallest sets of poses ({fewest[0]} poses, "
               f"{fewest[1]} faces)") if fewest else ""
    if not pool:
        return None

    choices = sorted((c for i, s in pool for c in _choices(i, s)), key=rank)
    best = choices[0]
    if best[1]["length"] == 0 and len(doc["poses"]) > 1:
        why = "the part starts in a single pose (its initial faces)"
    elif len(pool) > 1:
        runner_up = next(c for c in choices if c[0] != best[0])
        why += f"; of {len(pool)} such strategies, {_decided(rank(best), rank(runner_up), doc.get('planar', False))}"
    return _entry(doc, best, source, why)


def _decided(best: tuple, other: tuple, planar: bool) -> str:
    """Which criterion of the ranking (module docstring, 3.) put ``best`` ahead of the
    next candidate, in words."""
    move = "tilts" if planar else "wobbles"
    words = ("the one with the fewest feeder problems", f"the one with the fewest {move}",
             "the one with the largest centre-of-mass margin on this feeder",
             "the one with the fewest expected wobbles", "the one with the widest narrowest window",
             "the one onto the lowest face ids")
    k = next((k for k, (a, b) in enumerate(zip(best, other)) if a != b), len(words) - 1)
    return words[min(k, len(words) - 1)]


def _ids(ids) -> str:
    return "{" + ", ".join(map(str, ids)) + "}"


#: The keys of a strategy entry that say where it leads, not how.
_IDENTITY = ("face", "faces", "outcome", "reachable", "pose", "poses", "outcome_poses")


def _choices(index: int | None, entry: dict) -> list:
    """[(index, entry, False)] and, if the entry holds a more robust alternative,
    (index, the alternative with the entry's identity, True)."""
    out = [(index, entry, False)]
    if "robust_alternative" in entry:
        ident = {k: entry[k] for k in _IDENTITY if k in entry}
        out.append((index, {**ident, **entry["robust_alternative"]}, True))
    return out


def _entry(doc: dict, choice: tuple, source: str, reason: str) -> dict:
    index, s, alternative = choice
    if alternative:
        reason += "; of the strategies this long into these faces, the one with the larger centre-of-mass margin"
    strategy = {k: v for k, v in s.items() if k not in _IDENTITY + ("robust_alternative",)}
    faces = reached(s)
    return {"from": source, "index": index, "alternative": alternative, "faces": faces, "poses": poses_of(doc, faces),
            "reason": reason, **strategy}
