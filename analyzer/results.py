"""The results folder's files (the contract with the reports, docs/catalog.md):
parts/<stem>.json, summary.csv, summary.parquet and run.json, each written atomically
(``analyzer.fileio``).

A part's document holds no timing and no date, so the same inputs give byte-identical
parts/*.json whatever the workers or backend; times go to run.json and the summary's
``seconds`` column.
"""
from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

import pandas as pd

from .catalog import PartSpec, part_stem
from .fileio import write_atomic, write_if_changed
from .flags import failure_flags
from .probability_fields import cycle_ranked, searched_worst_start, worst_start_best
from .serialize import dumps, face_records

SUMMARY_COLUMNS = ("part", "status", "file", "n_faces", "n_stable", "n_orientable", "min_outcome_size",
                   "shortest_len", "min_window_deg", "max_tilt_deg", "best_faces", "flags", "error",
                   "warnings", "sha256", "cached", "seconds", "json", "poses", "orientable_poses", "symmetry_order",
                   "sim_success", "com_margin", "com_margin_pct", "com_margin_feeder_pct", "com_margin_limit", "n_advice",
                   "yield", "repetitions", "expected_wobbles", "cycle_s", "sim_expected", "min_ramp_s",
                   "best_yield_pose", "best_yield", "cycle_yield_pose", "cycle_yield", "cycle_worst_start_yield",
                   "best_worst_start_yield")
#: summary.csv columns holding numbers (empty for failed parts).
INT_COLUMNS = ("n_faces", "n_stable", "n_orientable", "min_outcome_size", "shortest_len", "poses",
               "orientable_poses", "symmetry_order", "n_advice", "repetitions", "best_yield_pose", "cycle_yield_pose")
FLOAT_COLUMNS = ("min_window_deg", "max_tilt_deg", "seconds", "sim_success", "com_margin", "com_margin_pct",
                 "com_margin_feeder_pct", "yield", "expected_wobbles", "cycle_s", "sim_expected", "min_ramp_s",
                 "best_yield", "cycle_yield", "cycle_worst_start_yield", "best_worst_start_yield")


def json_path(part_id: str) -> str:
    """Where a part's document lives, relative to the results folder."""
    return f"parts/{part_stem(part_id)}.json"


def part_document(spec: PartSpec, sha256: str, outcome: dict) -> dict:
    """The parts/<stem>.json document of one part from its analysis outcome
    ({"status": "ok", "doc": plan document} or {"status": "error", "error": text})."""
    source = {"file": spec.file, "sha256": sha256}
    if outcome["status"] != "ok":
        return {"part": spec.id, "status": "error", "error": outcome["error"], "source": source,
                "notes": spec.notes, "flags": failure_flags(outcome["error"])}
    doc = dict(outcome["doc"])
    doc["part"] = spec.id  # the key exists (cached plans are stored without a name): order kept
    doc["status"] = "ok"
    doc["source"] = source
    doc["notes"] = spec.notes
    return doc


def summary_row(doc: dict, cached: bool, seconds: float | None) -> dict:
    """One summary row from a part document (strategy columns: the recommended strategy)."""
    row = {c: None for c in SUMMARY_COLUMNS}
    row.update(part=doc["part"], status=doc["status"], file=doc["source"]["file"], sha256=doc["source"]["sha256"],
               flags=";".join(f["code"] for f in doc["flags"]), error=doc.get("error", ""),
               warnings="; ".join(doc.get("warnings", ())),
               cached=cached, seconds=seconds, json=json_path(doc["part"]), best_faces="")
    if doc["status"] == "ok":
        best = doc["recommended"]
        faces = face_records(doc)
        row.update(n_faces=len(faces), n_stable=sum(f["stable"] for f in faces),
                   n_orientable=len(doc["orientable_faces"]),
                   min_outcome_size=min((len(o["faces"]) for o in doc["outcomes"]), default=None),
                   poses=len(doc["poses"]), orientable_poses=len(doc["orientable_poses"]),
                   symmetry_order=doc["symmetry"]["order"])
        sim = doc.get("simulation")  # only when the run simulated this part
        row["sim_success"] = sim["success_rate"] if sim else None
        row["sim_expected"] = sim.get("model_success_rate") if sim else None
        if best is not None:
            row.update(shortest_len=best["length"], min_window_deg=best["min_window_deg"],
                       max_tilt_deg=max((abs(t) for t in best["tilts_deg"]), default=0.0),
                       best_faces=";".join(str(f) for f in best["faces"]),
                       **{c: best.get(c) for c in ("yield", "repetitions", "expected_wobbles", "cycle_s")})
            m = best.get("com_margin")
            if m is not None:  # the recommended strategy's (margins.py), % of the part's size
                row.update(com_margin=m["radius"], com_margin_pct=round(100 * m["relative"], 9))
            if m is not None and "radius_with_tilt_error" in m:  # a planar part's margin has no tilt error
                row.update(com_margin_feeder_pct=round(100 * m["relative_with_tilt_error"], 9),
                           com_margin_limit=m["limit_with_tilt_error"]["event"])
            if best["length"] and "table_speed" in doc:  # the dynamic model's, in seconds with known units
                row["min_ramp_s"] = doc["table_speed"]["min_ramp_s"]
        if "advice" in doc:
            row.update(n_advice=len(doc["advice"]))
        # The highest best yield among the poses the planner does not force (yields.py).
        free = [b for b in (doc.get("best_yields") or {}).get("poses", ()) if not b["forced"]]
        if free:
            top = max(free, key=lambda b: (b["settled_yield"], -b["pose"]))
            row.update(best_yield_pose=top["pose"], best_yield=top["settled_yield"])
            # (The same pose from its worst start face, settled: the best guarantee there.)
            if top.get("worst_start_strategy") is not None:
                row.update(best_worst_start_yield=top["worst_start_strategy"]["settled_yield"])
        # The highest yield within the feeder's wobbles a step, over every pose (a forced one
        # too: its fixed cycle may fall short of certain).
        cycle = (doc.get("best_yields") or {}).get("fixed_cycle")
        ranked = cycle_ranked(cycle) if cycle is not None else []
        if ranked:
            row.update(cycle_yield_pose=ranked[0]["pose"], cycle_yield=ranked[0]["front"][-1]["yield"])
            # (The same pose from its worst start face: the best guarantee within the cycle.)
            if searched_worst_start(cycle):
                row.update(cycle_worst_start_yield=worst_start_best(cycle, ranked[0]))
    return row


def summary_frame(rows: list) -> pd.DataFrame:
    """The summary table, sorted by part id, with fixed column types (nullable integers)."""
    df = pd.DataFrame(sorted(rows, key=lambda r: r["part"]), columns=list(SUMMARY_COLUMNS))
    for c in INT_COLUMNS:
        df[c] = df[c].astype("Int64")
    for c in FLOAT_COLUMNS:
        df[c] = df[c].astype("float64")
    df["cached"] = df["cached"].astype("bool")
    for c in set(SUMMARY_COLUMNS) - set(INT_COLUMNS) - set(FLOAT_COLUMNS) - {"cached"}:
        df[c] = df[c].fillna("").astype("str")
    return df


def write_summary(out: Path, rows: list) -> pd.DataFrame:
    df = summary_frame(rows)
    write_atomic(out / "summary.csv", df.to_csv(index=False, lineterminator="\n"))
    write_atomic(out / "summary.parquet", df.to_parquet(index=False))
    return df


def write_run_manifest(out: Path, manifest: dict) -> None:
    write_atomic(out / "run.json", json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")


def finished_part(spec: PartSpec, sha256: str, outcome: dict, cached: bool) -> dict:
    """What a part's outcome (see ``part_document``, plus "seconds") leaves in the results:
    {"text": its part file's canonical text, "text_sha256", "row": its summary row}."""
    doc = part_document(spec, sha256, outcome)
    text = dumps(doc)
    return {"text": text, "text_sha256": hashlib.sha256(text.encode("utf-8")).hexdigest(),
            "row": summary_row(doc, cached, round(outcome["seconds"], 3))}


def write_part(out: Path, part_id: str, text: str) -> None:
    """Write a part file's text (unless the file already holds exactly it)."""
    write_if_changed(out / json_path(part_id), text)


def read_summary(out: Path) -> list:
    """The rows of a results folder's summary.csv (all values as text)."""
    path = Path(out) / "summary.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{out}: not a results folder (no summary.csv)")
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))
