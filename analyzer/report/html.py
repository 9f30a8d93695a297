"""HTML pages from Jinja2 templates (autoescaping on: catalog text is never markup).

The pages are self-contained: CSS and the table script are inlined, images are PNG
files beside the page, and nothing is fetched from the network.
"""
from __future__ import annotations

from pathlib import PurePosixPath

from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

from .. import __version__
from ..advice import advice_lines
from ..margins import percent
from ..probability_fields import searched_worst_start, worst_start_best
from ..table_speed import ramp_words
from ..text import best_yield_lines, cycle_yield_lines, disagreement_lines, margin_lines
from .model import PartView, RunView
from .numbers import deg, seconds, share, times, wobbles

#: Listing caps for the collapsible tables of huge parts (the JSON has everything).
MAX_LIST_ROWS = 1000

ENV = Environment(loader=PackageLoader("analyzer.report", "templates"), autoescape=select_autoescape(["html"]),
                  undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)
ENV.filters["deg"] = deg
ENV.filters["share"] = share
ENV.filters["seconds"] = seconds
ENV.globals["zip"] = zip

#: Index table's number columns: (summary column, header, help text, formatter of a value).
NUMERIC = (
    ("n_faces", "faces", "hull faces", str),
    ("n_stable", "resting", "faces the part rests on stably", str),
    ("n_orientable", "orientable", "faces a strategy can force the part onto", str),
    ("shortest_len", "wobbles", "wobbles of the recommended strategy", str),
    ("min_window_deg", "window °", "narrowest tilt window of the recommended strategy (degrees)", deg),
    ("max_tilt_deg", "max tilt °", "steepest tilt of the recommended strategy (degrees)", deg),
    ("poses", "poses", "distinct resting poses (resting faces up to the part's symmetry)", str),
    ("orientable_poses", "orientable poses", "poses a strategy can force the part into", str),
    ("yield", "yield", "share of the parts the recommended strategy leaves where it should", share),
    ("repetitions", "repetitions", "wobbles per part to settle with the feeder's settle probability, all steps",
     str),
    ("cycle_s", "cycle s", "seconds per part: the repetitions times the feeder's seconds per wobble",
     lambda x: f"{x:,.0f}" if x >= 10 else f"{x:.3g}"),
    ("com_margin_feeder_pct", "COM margin %", "how far the centre of mass may be off, with the feeder's tilt error, "
     "before the recommended strategy stops working (% of the part's size)", lambda x: f"{x:.3g}"),
    ("min_ramp_s", "ramp s", "dynamic model: the shortest tilt ramp (seconds, up and as long back) at which the "
     "simulator follows the model; needs the catalog's units", lambda x: f"{x:.3g}"),
    ("sim_success", "simulated", "share of simulated replays that ended as planned", lambda x: f"{100 * x:.0f}%"),
    ("seconds", "seconds", "analysis time", lambda x: f"{x:.2f}"),
)
#: Number columns shown only with "more columns" (the index fits a 1400 px screen without them).
EXTRA = ("n_stable", "n_orientable", "orientable_poses", "min_ramp_s", "seconds")
#: Columns that mean nothing for a strategy of no wobble (the part needs none).
NEEDS_A_WOBBLE = ("min_window_deg", "max_tilt_deg")
#: The distribution after a step lists this many faces (the rest summed).
DIST_FACES = 3


def faces_text(faces, limit: int = 24) -> str:
    faces = list(faces)
    more = f", … ({len(faces)} faces)" if len(faces) > limit else ""
    return "{" + ", ".join(map(str, faces[:limit])) + more + "}"


def _pairs(pairs, limit: int = 12) -> str:
    if not pairs:
        return "—"
    text = ", ".join(f"{a}→{b}" for a, b in pairs[:limit])
    return text + (f", … ({len(pairs)} in all)" if len(pairs) > limit else "")


def _tilts(s: dict) -> str:
    return ", ".join(deg(t) for t in s["tilts_deg"]) or "none (already there)"


def _windows(s: dict) -> str:
    return ", ".join(f"{deg(lo)}–{deg(hi)}" for lo, hi in s["windows_deg"]) or "—"


def index_entry(view: PartView, images: dict) -> dict:
    """What the index shows of a part beyond its summary row (kept in the part's stamp, so
    the index never reads the documents): the tilts to set and the thumbnail's path."""
    return {"tilts": [deg(s.tilt) for s in view.steps], "thumb": images.get("thumb"),
            "poses": list((view.best or {}).get("poses") or [])}


def _status(row) -> str:
    return "error" if row.status != "ok" else "flagged" if row.flags else "clean"


def _ends_on(row, entry: dict) -> str:
    faces = [f for f in (row.values.get("best_faces") or "").split(";") if f]
    if row.status != "ok":
        return ""
    if not faces:
        return "no strategy"
    poses = entry.get("poses") or []
    if len(poses) == 1:
        return f"pose {poses[0]}: face{'s' if len(faces) > 1 else ''} {', '.join(faces[:4])}{', …' if len(faces) > 4 else ''}"
    if len(faces) == 1:
        return f"face {faces[0]}"
    text = "{" + ", ".join(faces[:4]) + (", …}" if len(faces) > 4 else "}")
    return f"one of {len(faces)} faces {text}" + (" (no wobble helps)" if row.values.get("shortest_len") == 0 else "")


def _cells(row, entry: dict) -> list:
    """(sort value, text) of the index's number columns for one row."""
    out = []
    for key, _, _, fmt in NUMERIC:
        v = row.values.get(key)
        if v is None or (key in NEEDS_A_WOBBLE and not row.values.get("shortest_len")):
            out.append(("", "—" if row.status == "ok" and v is not None else ""))
        else:
            out.append((v, fmt(v)))
    return out


def render_index(run: RunView, pdf: str | None, entries: dict | None = None, compare: dict | None = None) -> str:
    """index.html: totals, the catalog chart, what changed since the compared run
    (``compare``: compare.json), the parts table; ``entries``: {part: index_entry}."""
    entries = entries or {}
    rows = []
    for r in run.rows:
        e = entries.get(r.part) or {}
        thumb = e.get("thumb")
        rows.append({"row": r, "status": _status(r), "ends_on": _ends_on(r, e), "tilts": ", ".join(e.get("tilts") or []),
                     "thumb": thumb, "cells": _cells(r, e)})
    errors = run.totals["error"] > 0  # the error column only when some part failed
    # A number no part has (no part simulated, ...) goes under "more columns", where it
    # still says what it would hold: the brief table keeps room for those it has.
    unused = {k for k, *_ in NUMERIC if all(r.values.get(k) is None for r in run.rows)}
    columns = ([{"key": "thumb", "label": "", "help": "the part at the end of its strategy", "num": False, "extra": False},
                {"key": "part", "label": "part", "help": "part id", "num": False},
                {"key": "status", "label": "status", "help": "clean, flagged (fails a check) or error", "num": False},
                {"key": "flags", "label": "flags", "help": "checks the part fails", "num": False},
                {"key": "ends_on", "label": "ends on", "help": "where the recommended strategy leaves the part",
                 "num": False},
                {"key": "tilts", "label": "tilts to set °", "help": "the recommended strategy's tilts, in order",
                 "num": False}]
               + [{"key": k, "label": lab, "help": h, "num": True, "extra": k in EXTRA or k in unused}
                  for k, lab, h, _ in NUMERIC])
    if errors:
        columns.append({"key": "error", "label": "error", "help": "why the analysis failed", "num": False})
    columns = [{"extra": False, **c} for c in columns]
    from .catalog_chart import catalog_chart, cycle_chart
    chart, cycles = catalog_chart(run), cycle_chart(run)
    chart, cycles = chart and chart.svg("catalog chart"), cycles and cycles.svg("cycle times")
    return ENV.get_template("index.html").render(
        version=__version__, run=_RunAttrs(run.run), rows=rows, totals=run.totals, flag_counts=run.flag_counts,
        columns=columns, pdf=pdf, errors=errors, chart=chart, cycles=cycles, diff=_diff(run, compare))


def _diff(run: RunView, compare: dict | None) -> dict | None:
    """compare.json as the index's "since the last run" section, parts linked to their pages."""
    if not compare:
        return None
    pages = {r.part: r.page for r in run.rows}
    link = lambda part: {"part": part, "page": pages.get(part), "text": ""}  # noqa: E731
    return {"previous": compare.get("previous", ""),
            "added": [link(p) for p in compare.get("added", [])],
            "removed": [{"part": p, "page": None, "text": ""} for p in compare.get("removed", [])],
            "status": [{**link(i["part"]), "text": f"{i['before']} → {i['after']}"}
                       for i in compare.get("status_changed", [])],
            "flagged": [{**link(i["part"]), "text": ", ".join(i["codes"])} for i in compare.get("newly_flagged", [])],
            "unflagged": [{**link(i["part"]), "text": ", ".join(i["codes"])} for i in compare.get("unflagged", [])],
            "plans": [{**link(i["part"]), "text": "; ".join(i["changes"])} for i in compare.get("strategies_changed", [])],
            "not_compared": [{**link(i["part"]), "text": ", ".join(i["codes"])} for i in compare.get("not_compared", [])],
            "settings": [{"part": i["setting"], "page": None, "text": f"{i['before']} → {i['after']}"}
                         for i in compare.get("settings_changed", [])]}


def _poses(view: PartView) -> list:
    """The part's poses (poses.py: its resting faces up to its symmetry) for the page's
    first table: faces, whether a strategy can force it, whether the recommended one ends in it,
    its best yield and its best within the fixed cycle (yields.py; the drop share where lying
    as dropped does best), and each from the worst start face (settled: the
    ``worst_start_strategy``'s; within the cycle: ``worst_start_best``; a dash for a pose the
    search does not list)."""
    forced = {o["pose"]: o for o in view.doc.get("orientable_poses", [])}
    ends = set((view.best or {}).get("poses") or [])
    best = view.doc.get("best_yields")
    # (No search made, its note says why: no column.)
    listed = {b["pose"]: b for b in best["poses"]} if best is not None and (best["poses"] or not best["note"]) else None
    settled_worst = {p: b["worst_start_strategy"]["settled_yield"] for p, b in listed.items()
                     if b.get("worst_start_strategy") is not None} if listed is not None else None
    cycle = (best or {}).get("fixed_cycle")
    within = {b["pose"]: b["front"][-1]["yield"] for b in cycle["poses"] if b["front"]} \
        if cycle is not None and (cycle["poses"] or not cycle["note"]) else None
    worst = {b["pose"]: worst_start_best(cycle, b) for b in cycle["poses"]} \
        if within is not None and searched_worst_start(cycle) else None
    return [{"id": p["id"], "faces": faces_text(p["faces"], 8), "area": p["area"], "forced": p["id"] in forced,
             "drop": p.get("drop_probability"),
             "tilts": _tilts(forced[p["id"]]) if p["id"] in forced else "", "ends": p["id"] in ends,
             "best": None if listed is None else listed[p["id"]]["settled_yield"] if p["id"] in listed
             else p.get("drop_probability"),
             "best_worst": None if not settled_worst else settled_worst.get(p["id"]),
             "cycle": None if within is None else within.get(p["id"], p.get("drop_probability")),
             "worst": None if worst is None else worst.get(p["id"])}
            for p in view.doc.get("poses", [])]


def dist_text(dist, limit: int = DIST_FACES) -> str:
    """'face 0 99.93 %, face 2 0.05 %, 24 other faces 0.02 %' of a distribution
    [[face, p], ...] (the most likely ``limit`` faces, the rest summed)."""
    ranked = sorted((p, f) for f, p in dist or () if p > 0)[::-1]
    out = [f"face {f} {share(p)}" for p, f in ranked[:limit]]
    rest = ranked[limit:]
    if rest:
        out.append(f"{len(rest)} other face{'s' if len(rest) > 1 else ''} {share(sum(p for p, _ in rest))}")
    return ", ".join(out)


def _feeder_text(doc: dict) -> str:
    """'tilt accuracy 0.5°, maximum tilt 75°, at most 3 wobbles' of a document's feeder."""
    f = doc.get("feeder") or {}
    move = "tilts" if doc.get("planar") else "wobbles"
    return (f"tilt accuracy {f.get('tilt_accuracy_deg', '?'):g}°, maximum tilt {f.get('max_tilt_deg', '?'):g}°, "
            f"at most {f.get('max_wobbles', '?')} {move}")


def _strategy_row(o: dict) -> dict:
    """What the page's strategy tables show of a document's strategy entry."""
    m = o.get("com_margin") or {}
    rel = m.get("relative_with_tilt_error", m.get("relative"))
    return {**o, "tilts": _tilts(o), "windows": _windows(o),
            "reps": "" if o.get("yield") is None else ("—" if o["repetitions"] is None else str(o["repetitions"])),
            "cycle": "" if o.get("cycle_s") is None else seconds(o["cycle_s"]),
            "yield_text": "" if o.get("yield") is None else share(o["yield"]),
            "margin": "" if rel is None else percent(rel, 3),
            "feeder": "yes" if o.get("feasible", True) else "no"}


def _dynamic_actions(view: PartView) -> list:
    """The dynamic model's actions for the page's listing: window, tilt, one-wobble moves."""
    out = []
    for a, w in zip(view.doc["actions"], view.doc["wobbles"]):
        moves = [(f, o) for f, o in w["transitions"] if f != o]
        out.append({"action": a["index"], "lo": a["window_deg"][0], "hi": a["window_deg"][1], "tilt": a["tilt_deg"],
                    "moves": _pairs(moves, 16), "rolls_away": faces_text(w["rolls_away"], 12) if w["rolls_away"] else "",
                    "hazards": ", ".join(deg(h) for h in sorted(set(w["hazards_deg"]))[:12])})
    return out


def _odds(view: PartView) -> dict | None:
    """The recommended strategy's probabilities (probability.py) as the page says them."""
    best = view.best
    if not view.odds:
        return None
    faces, poses = best["faces"], best.get("poses") or []
    where = (f"in pose {poses[0]} ({'face' if len(faces) == 1 else 'faces'} {', '.join(map(str, faces[:8]))}"
             f"{', …' if len(faces) > 8 else ''})" if len(poses) == 1 and view.doc.get("poses")
             else f"on face {faces[0]}" if len(faces) == 1 else f"on one of faces {faces_text(faces, 8)}")
    final = best["steps"][-1]["distribution"] if best.get("steps") else view.doc.get("start_distribution")
    inside = [(f, p) for f, p in final or () if f in set(faces)]
    return {"ends_on": f"{share(best['yield'])} of the parts end {where}",
            "split": dist_text(inside, 4) if len(faces) > 1 else "",
            "arriving": dist_text(view.doc.get("start_distribution")),
            "per_part": wobbles(best["repetitions"]),
            "expected": best["expected_wobbles"], "cycle": seconds(best["cycle_s"]),
            "wobble_s": f"{view.doc['feeder'].get('wobble_s', 0):g}", "q": view.doc["feeder"].get("settle_probability"),
            "drop_model": view.doc.get("drop_model"), "wobble_model": view.doc.get("wobble_model"),
            "check": view.doc.get("kernel_check") or {},
            "disagree": disagreement_lines(view.doc, best)}


class _RunAttrs(dict):
    """run.json with missing keys rendered empty (an older manifest still renders)."""

    def __getattr__(self, name):
        return self.get(name, "")


def render_part(view: PartView, images: dict, figures: dict | None = None) -> str:
    """A part's page; ``images``: {kind: file name} beside it, ``figures``: {kind: SVG text}
    drawn inline (a 3-D part's figures; a planar part's are PNG files)."""
    doc = view.doc
    json_name = PurePosixPath(view.row.json).name
    depth = len(PurePosixPath(view.row.json).parts) - 1
    ctx = dict(version=__version__, part=view.row.part, ok=view.ok, doc=doc, json_name=json_name,
               index="../" * depth + "index.html", source=doc.get("source") or {"file": "", "sha256": ""},
               flags=doc.get("flags", []), error=doc.get("error", ""), images=images,
               figures=figures or {}, simulation=doc.get("simulation"))
    if view.ok:
        faces = view.faces
        best = view.best or {}
        ctx.update(
            odds=_odds(view), advice=advice_lines(doc) if "advice" in doc else [],
            best_yields=[line.strip() for line in best_yield_lines(doc)],
            cycle_yields=[line.strip() for line in cycle_yield_lines(doc)],
            margin=margin_lines(doc, best) if view.margin is not None and not doc.get("planar") else [],
            planar_margin=view.margin if doc.get("planar") else None,
            feasible=best.get("feasible", True), tolerance=doc.get("com_tolerance"),
            feasible_outcomes=[{**_strategy_row(o), "faces": faces_text(o["faces"])}
                               for o in doc.get("feasible_outcomes", [])],
            same_outcomes=([o["faces"] for o in doc.get("feasible_outcomes", [])] == [o["faces"] for o in doc["outcomes"]]),
            feeder_text=_feeder_text(doc),
            table_speed=ramp_words(doc["table_speed"]) if view.steps and "table_speed" in doc else None,
            dynamic=view.dynamic, dynamic_actions=_dynamic_actions(view) if view.dynamic else [],
            poses=_poses(view),
            n_faces=view.n, n_resting=int(view.stable.sum()), m=view.m,
            com="(" + ", ".join(f"{c:.4g}" for c in doc["com"]) + ")",
            best=view.best, best_reason=view.best_reason, final=faces_text(view.final),
            initial=faces_text(doc["initial"]),
            steps=[{**vars(s), "after_text": faces_text(s.after), "times": times(s.repetitions),
                    "dist_text": dist_text(s.distribution)} for s in view.steps],
            target=({"faces_text": faces_text(doc["target"]["faces"]), "reachable": doc["target"]["reachable"]}
                    if doc.get("target") else None),
            window0=view.windows[0], opened0=_pairs([(a, b) for a, b, k in zip(*[e.tolist() for e in view.edges]) if k == 0]),
            levels=view.levels, levels_cut=view.m > MAX_LIST_ROWS,
            levels_shown=[{"action": lv.action, "angle": lv.angle, "lo": lv.lo, "hi": lv.hi, "width": lv.width,
                           "opened_text": _pairs(lv.opened)} for lv in view.levels[:MAX_LIST_ROWS]],
            orientable=[_strategy_row(o) for o in doc["orientable_faces"]],
            outcomes=[{**_strategy_row(o), "faces": faces_text(o["faces"])} for o in doc["outcomes"]],
            faces=[{**f, "normal": "(" + ", ".join(f"{c:.3f}" for c in f["normal"]) + ")"} for f in faces[:MAX_LIST_ROWS]],
            faces_cut=view.n > MAX_LIST_ROWS,
        )
    return ENV.get_template("part.html").render(**ctx)
