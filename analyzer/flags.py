"""Hard-to-orient flags: what a plan means for a real feeder, as machine-readable codes
with a sentence a designer can act on; and notices, facts worth knowing that flag nothing.

A part is hard to orient when no *pose* can be forced (poses.py): a symmetric part that
ends in one pose is oriented even if it may rest on any of the pose's faces.  So
``no_single_pose`` flags it, and the face-level ``no_single_face`` (whose condition and
sentence are unchanged) is a flag only for such a part too; when a pose can be forced
but no face, it is a notice.  The same holds for a declared target: ``target_unreachable``
flags a target whose poses cannot be reached, and is a notice when only its own faces
cannot (the strategy reaches a face related to them by the part's symmetry).

Pure functions of a part document (``serialize.plan_to_dict``, which holds the feeder
the part was planned for and its recommended strategy, ``recommend.py``).  Degrees
throughout, as in the document.
"""
from __future__ import annotations

from .feeder import Feeder
from .margins import percent
from .recommend import pose_target, problems
from .table_speed import speed_problems

#: Every flag code, in the order flags are listed.  Extend, never rename.
CODES = ("analysis_failed", "no_single_face", "target_unreachable", "window_too_narrow",
         "tilt_too_steep", "too_many_wobbles", "com_estimated", "search_inexact", "no_single_pose", "fragile_com",
         "slow_to_settle", "low_yield", "table_too_fast", "fails_in_simulation")


def _faces(ids) -> str:
    ids = list(ids)
    return "{" + ", ".join(map(str, ids[:10])) + (", …" if len(ids) > 10 else "") + "}"


def _no_single_face(doc: dict) -> tuple | None:
    if doc["orientable_faces"]:
        return None
    smallest = min((o["faces"] for o in doc["outcomes"]), key=len, default=[])
    return ("no_single_face", f"no single face can be forced: the smallest set of faces the part can be driven onto "
                              f"has {len(smallest)} faces {_faces(smallest)}")


def _target_faces_unreachable(t: dict) -> tuple | None:
    if t["reachable"]:
        return None
    if t["faces"]:
        return ("target_unreachable",
                f"the declared target {_faces(t['faces'])} cannot be reached from the initial faces by any strategy")
    return ("target_unreachable", "no resting face matches the declared target direction (the nearest is face "
                                  f"{t['nearest_face']}, {t['nearest_angle_deg']:.2f}° from it)")


def part_flags(doc: dict) -> list:
    """Flags of an ok part document: [{"code", "reason"}] in CODES order."""
    flags = []
    if not doc["orientable_poses"]:
        smallest = min((o for o in doc["outcomes"]), key=lambda o: (len(o["poses"]), len(o["faces"])), default=None)
        poses, faces = (smallest["poses"], smallest["faces"]) if smallest else ([], [])
        flags.append(_no_single_face(doc))
        flags.append(("no_single_pose",
                      f"no single pose can be forced, even up to the part's symmetry: the smallest set of poses the "
                      f"part can be driven onto has {len(poses)} poses {_faces(poses)} (faces {_faces(faces)})"))
    if "target" in doc and not pose_target(doc)["reachable"]:
        t, pt = doc["target"], pose_target(doc)
        code, why = _target_faces_unreachable(t)
        if t["faces"] and pt["faces"] != t["faces"]:
            why += f", nor any face of its poses {_faces(pt['poses'])}"
        flags.append((code, why))
    best = doc.get("recommended")
    if best is not None:
        onto = _faces(best["faces"])
        feeder = Feeder(**doc["feeder"])
        planar = bool(doc.get("planar"))  # (its steps are tilts: it never wobbles)
        found = problems(best, feeder, planar)
        flags += [(code, f"the recommended strategy (onto {onto}): {reason}") for code, reason in found]
        fragile = _fragile(doc, best)
        # A window the tilt accuracy does not fit is already flagged: the COM cannot make it worse.
        if fragile and "window_too_narrow" not in {code for code, _ in found}:
            flags.append(("fragile_com", f"the recommended strategy (onto {onto}) {fragile}"))
        flags += [(code, f"the recommended strategy (onto {onto}): {reason}")
                  for code, reason in feeder.settle_problems(best.get("repetitions"), best.get("yield"))]
        # A strategy with no wobble asks nothing of the table's speed.
        if best["length"]:
            flags += [(code, f"the recommended strategy (onto {onto}): {reason}")
                      for code, reason in speed_problems(doc.get("table_speed"), feeder.wobble_s)]
        if not best["exact"]:
            flags.append(("search_inexact",
                          f"the strategy search ran out of its step budget: the recommended strategy onto {onto} "
                          f"({best['length']} {'tilts' if planar else 'wobbles'}) is the best found, not proven shortest"))
    if doc["com_source"] == "hull":
        why = next((w for w in doc["warnings"] if "centre of mass" in w), "the mesh does not enclose a volume")
        flags.append(("com_estimated", f"{why}; give 'com' in catalog.toml for a trustworthy plan"))
    flags = [f for f in flags if f is not None]
    flags.sort(key=lambda f: CODES.index(f[0]))
    return [{"code": c, "reason": r} for c, r in flags]


def simulation_flag(doc: dict) -> dict | None:
    """The flag of a document whose ``simulation`` (a catalog run's ``--simulate``) ended as
    planned from a smaller share of its starts than the feeder's ``min_yield``, or None."""
    sim = doc.get("simulation")
    if not sim or sim.get("success_rate") is None:
        return None
    min_yield = doc["feeder"]["min_yield"]
    if sim["success_rate"] >= min_yield:
        return None
    failed = [s["start"] for s in sim["per_start"] if not s["success"]]
    outside = f"; {sim['wobbles_outside_model']} of its {sim['wobbles']} wobbles left the model's transitions" \
        if sim["wobbles_outside_model"] else ""
    # A part rolling like a wheel (a coin on its rim) never stops in the simulator: its
    # contacts have no rolling resistance (validation/README.md, "The table's speed").
    if sim.get("wobbles_not_at_rest"):
        outside += (f"; {sim['wobbles_not_at_rest']} wobbles left it still moving after the wait, as a part rolling "
                    "like a wheel does in the simulator, whose contacts have no rolling resistance")
    # What a quasi-static plan misses on a real table is mostly the falls' momentum, which
    # the dynamic model follows (validation/README.md: its plans held where these failed).
    if sim["wobbles_outside_model"] and doc.get("model") != "dynamic":
        outside += ("; the quasi-static model leaves out the momentum of the part's falls: plan it with the dynamic "
                    "model (--model dynamic)")
    return {"code": "fails_in_simulation",
            "reason": f"replayed in {sim['engine']} ({sim['wobbles_per_step']} wobbles a step), the recommended "
                      f"strategy ended as planned from {sim['success']} of {sim['starts']} starts "
                      f"({percent(sim['success_rate'])}), below the feeder's minimum yield of {percent(min_yield)}; "
                      f"it failed from faces {_faces(failed)}{outside}"}


def _fragile(doc: dict, best: dict) -> str | None:
    """Why the recommended strategy does not survive the catalog's COM tolerance together
    with the feeder's tilt error (margins.py), or None if it does."""
    m, tol = best.get("com_margin"), doc.get("com_tolerance")
    if m is None or tol is None or m["radius_with_tilt_error"] >= tol["radius"]:
        return None
    error = doc["feeder"]["tilt_accuracy_deg"] / 2
    exact = "" if m["radius"] == m["radius_with_tilt_error"] else \
        f" ({m['radius']:.3g}, {percent(m['relative'])}, with exact tilts)"
    return (f"keeps working only for a centre of mass within {m['radius_with_tilt_error']:.3g} of the nominal one "
            f"({percent(m['relative_with_tilt_error'])} of the part's size) with the feeder's tilt error of "
            f"±{error:g}°{exact}, less than com_tolerance {tol['setting']} ({tol['radius']:.3g}): "
            f"{m['limit_with_tilt_error']['text']}")


def part_notices(doc: dict) -> list:
    """Face-level facts that flag nothing because the part's symmetry answers them (see
    the module docstring): [{"code", "reason"}] in CODES order."""
    notices = []
    if doc["orientable_poses"]:
        face = _no_single_face(doc)
        if face is not None:
            poses = [o["pose"] for o in doc["orientable_poses"]]
            notices.append((face[0], f"{face[1]}; up to the part's symmetry it is oriented: it can be forced into "
                                     f"{'pose ' + str(poses[0]) if len(poses) == 1 else 'poses ' + _faces(poses)} "
                                     f"(faces {_faces(doc['orientable_poses'][0]['faces'])}"
                                     f"{'' if len(poses) == 1 else ', …'})"))
    if "target" in doc and pose_target(doc)["reachable"]:
        t, pt = doc["target"], pose_target(doc)
        miss = _target_faces_unreachable(t)
        if miss is not None:
            notices.append((miss[0], f"{miss[1]}; up to the part's symmetry it can: the strategy into its poses "
                                     f"{_faces(pt['poses'])} leaves the part on {_faces(pt['outcome'])}"))
    return [{"code": c, "reason": r} for c, r in notices]


def failure_flags(error: str) -> list:
    """Flags of a part whose analysis failed."""
    return [{"code": "analysis_failed", "reason": f"analysis failed: {error}"}]
