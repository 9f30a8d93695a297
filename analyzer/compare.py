"""What changed between two results folders: the nightly regression view.

Parts are matched by id.  A strategy is compared as its wobbles' action indices *and*
their recommended tilts (rounded to 0.01°), since the same indices can mean different
tilts when the part's geometry changed.
"""
from __future__ import annotations

import json
from pathlib import Path

from .results import read_summary


def _doc(folder: Path, row: dict) -> dict | None:
    try:
        with open(folder / row["json"], encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _strategies(doc: dict | None) -> dict:
    """{what: strategy text} of an ok part document: each orientable face and pose, and the
    target (its strategy up to the part's symmetry)."""
    if doc is None:
        return {}

    def text(s):
        if not s["strategy"]:
            return "no wobble"
        return ", ".join(f"A{k} at {t:.2f}°" for k, t in zip(s["strategy"], s["tilts_deg"]))
    found = {f"face {s['face']}": text(s) for s in doc["orientable_faces"]}
    found.update({f"pose {s['pose']}": text(s) for s in doc.get("orientable_poses", ())})
    if "target" in doc:
        t = doc["target"].get("pose_target", doc["target"])  # documents before poses: the faces' own
        found["target"] = text(t) if t["reachable"] else "unreachable"
    return found


#: Flags only a part replayed in the simulator can raise (``--simulate``): a run that did
#: not replay the part says nothing about them.
SIMULATION_FLAGS = ("fails_in_simulation",)


def compare_runs(previous, current) -> dict:
    """Differences from the results folder ``previous`` to ``current`` (lists sorted by part):
    added, removed, status_changed [{part, before, after}], newly_flagged / unflagged
    [{part, codes}], strategies_changed [{part, changes: [text]}], and not_compared [{part,
    codes}]: simulation flags of a part replayed in only one of the two runs, which are
    neither raised nor cleared by the other.  settings_changed [{setting, before, after}]:
    the catalog-wide planner and feeder settings (run.json) that differ, which explain
    changes across every part."""
    previous, current = Path(previous), Path(current)
    before = {r["part"]: r for r in read_summary(previous)}
    after = {r["part"]: r for r in read_summary(current)}
    common = sorted(set(before) & set(after))
    result = {"previous": str(previous), "added": sorted(set(after) - set(before)),
              "removed": sorted(set(before) - set(after)), "status_changed": [], "newly_flagged": [],
              "unflagged": [], "strategies_changed": [], "not_compared": [],
              "settings_changed": _settings_changed(previous, current)}
    for part in common:
        b, a = before[part], after[part]
        if b["status"] != a["status"]:
            result["status_changed"].append({"part": part, "before": b["status"], "after": a["status"]})
        fb, fa = set(filter(None, b["flags"].split(";"))), set(filter(None, a["flags"].split(";")))
        if bool(b.get("sim_success")) != bool(a.get("sim_success")):  # (text, empty if not replayed)
            unknown = {c for c in fb ^ fa if c in SIMULATION_FLAGS}
            if unknown:
                result["not_compared"].append({"part": part, "codes": sorted(unknown)})
            fb, fa = fb - unknown, fa - unknown
        if fa - fb:
            result["newly_flagged"].append({"part": part, "codes": sorted(fa - fb)})
        if fb - fa:
            result["unflagged"].append({"part": part, "codes": sorted(fb - fa)})
        if not b["status"] == a["status"] == "ok":
            continue  # a part that failed on either side has no strategies to compare
        sb, sa = _strategies(_doc(previous, b)), _strategies(_doc(current, a))
        changes = []
        for what in sorted(set(sb) | set(sa), key=_natural):
            if what not in sa:
                changes.append(f"{what}: {sb[what]} -> no longer orientable")
            elif what not in sb:
                changes.append(f"{what}: newly orientable by {sa[what]}")
            elif sb[what] != sa[what]:
                changes.append(f"{what}: {sb[what]} -> {sa[what]}")
        if changes:
            result["strategies_changed"].append({"part": part, "changes": changes})
    return result


def _settings(folder: Path) -> dict:
    """{setting: value} of a results folder's run.json: the analyzer's version, its planner
    params and feeder ("feeder." before the feeder's keys); empty if run.json cannot be read."""
    try:
        with open(folder / "run.json", encoding="utf-8") as f:
            run = json.load(f)
    except (OSError, ValueError):
        return {}
    return {"analyzer_version": run.get("analyzer_version"), **(run.get("params") or {}),
            **{f"feeder.{k}": v for k, v in (run.get("feeder") or {}).items()}}


def _settings_changed(previous: Path, current: Path) -> list:
    before, after = _settings(previous), _settings(current)
    if not before or not after:
        return []
    return [{"setting": k, "before": before.get(k), "after": after.get(k)}
            for k in sorted(set(before) | set(after)) if before.get(k) != after.get(k)]


def _natural(what: str) -> tuple:
    head, _, num = what.partition(" ")
    return (head, int(num)) if num.isdigit() else (head, -1)


def comparison_lines(c: dict, limit: int = 8) -> list:
    """A few lines for the end-of-run summary (the full list is in compare.json)."""
    lines = []

    def section(title, items, fmt):
        if not items:
            return
        shown = ", ".join(fmt(i) for i in items[:limit])
        more = f" … and {len(items) - limit} more" if len(items) > limit else ""
        lines.append(f"  {title} ({len(items)}): {shown}{more}")
    section("settings changed", c.get("settings_changed", []), lambda i: f"{i['setting']} {i['before']}->{i['after']}")
    section("added", c["added"], str)
    section("removed", c["removed"], str)
    section("status changed", c["status_changed"], lambda i: f"{i['part']} {i['before']}->{i['after']}")
    section("newly flagged", c["newly_flagged"], lambda i: f"{i['part']} [{';'.join(i['codes'])}]")
    section("unflagged", c["unflagged"], lambda i: f"{i['part']} [{';'.join(i['codes'])}]")
    section("strategies changed", c["strategies_changed"], lambda i: i["part"])
    section("simulated in one run only", c.get("not_compared", []), lambda i: f"{i['part']} [{';'.join(i['codes'])}]")
    return lines or ["  no changes"]
