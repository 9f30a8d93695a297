"""A results folder built by hand, following the contract in docs (run.json, summary.csv,
summary.parquet, parts/<stem>.json), so the report can be developed and tested without
the catalog pipeline.  Used by tests/test_report.py and benchmarks/bench_report.py.

The flags here are the fixture's own simple rules, not the pipeline's: the report only
displays whatever flags a document carries.
"""
from __future__ import annotations

import csv
import hashlib
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from analyzer import PlanParams, analyze_part
from analyzer.serialize import dumps, plan_to_dict
from analyzer.shapes import Coin, SplitCoin, box, prism

FEEDER = {"tilt_accuracy_deg": 2.0, "max_tilt_deg": 80.0, "max_wobbles": 4}
COLUMNS = ["part", "status", "file", "n_faces", "n_stable", "n_orientable", "min_outcome_size", "shortest_len",
           "min_window_deg", "max_tilt_deg", "flags", "error", "sha256", "seconds", "json"]
XSS = "<script>alert(1)</script>"
ERROR_PART = "broken/empty"


def stem(part: str) -> str:
    """A filesystem-safe name for a part id (the pipeline has its own; any such name works)."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", part).strip("_") or "part"
    return f"{safe}-{hashlib.sha256(part.encode()).hexdigest()[:6]}"


def fixture_parts() -> list:
    """(part id, mesh, centre of mass override, target) of the fixture catalog."""
    coin, split = Coin(), SplitCoin()
    return [
        ("demo/coin", coin.mesh(), coin.com, None),
        ("demo/split_coin", split.mesh(), split.com, None),
        ("blocks/box_1x2x3", box(1, 2, 3), None, "normal=0,0,-1"),
        ("blocks/hex_prism", prism(6, 1.0, 0.5), None, None),
        (XSS, prism(5, 1.0, 1.5), None, None),
    ]


def _flags(doc: dict) -> list:
    flags = []
    if not doc["orientable_faces"]:
        flags.append({"code": "no_single_face", "reason": "no strategy leaves the part on a single face"})
    if doc.get("target") and not doc["target"]["reachable"]:
        flags.append({"code": "target_unreachable", "reason": f"target faces {doc['target']['faces']} cannot be reached"})
    best = min(doc["outcomes"], key=lambda o: (len(o["faces"]), o["length"]))
    if best["min_window_deg"] < 2 * FEEDER["tilt_accuracy_deg"]:
        flags.append({"code": "window_too_narrow",
                      "reason": f"narrowest window {best['min_window_deg']:.2f}° is under twice the table's "
                                f"accuracy ({FEEDER['tilt_accuracy_deg']}°)"})
    if doc["com_source"] != "given":
        flags.append({"code": "com_estimated", "reason": "centre of mass computed from the mesh as a solid of uniform density"})
    return flags


def _row(part: str, status: str, sha: str, json_rel: str, doc: dict | None, error: str = "") -> dict:
    row = dict.fromkeys(COLUMNS, "")
    row.update(part=part, status=status, file=f"{part}.stl", sha256=sha, seconds=0.25, json=json_rel, error=error)
    if doc is None:
        row["flags"] = "analysis_failed"
        return row
    best = min(doc["outcomes"], key=lambda o: (len(o["faces"]), o["length"]))
    row.update(n_faces=len(doc["faces"]), n_stable=sum(f["stable"] for f in doc["faces"]),
               n_orientable=len(doc["orientable_faces"]), min_outcome_size=len(best["faces"]),
               shortest_len=best["length"], min_window_deg=round(best["min_window_deg"], 6),
               max_tilt_deg=round(max(best["tilts_deg"], default=0.0), 6),
               flags=";".join(f["code"] for f in doc["flags"]))
    return row


def write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def build_results(out: Path, parts: list | None = None, with_error: bool = True) -> Path:
    """Analyse ``parts`` (default ``fixture_parts()``) and write a results folder at ``out``."""
    out = Path(out)
    params = PlanParams()
    rows, manifest = [], []
    for part, mesh, com, target in parts if parts is not None else fixture_parts():
        plan = analyze_part(mesh, com=com, params=params, target=target)
        sha = hashlib.sha256(np.ascontiguousarray(mesh.vertices).tobytes()).hexdigest()
        doc = plan_to_dict(plan, part=part)
        doc.update(status="ok", source={"file": f"{part}.stl", "sha256": sha},
                   notes="fixture part: " + part, flags=[])
        doc["flags"] = _flags(doc)
        rel = f"parts/{stem(part)}.json"
        write(out / rel, dumps(doc))
        rows.append(_row(part, "ok", sha, rel, doc))
        manifest.append({"part": part, "file": f"{part}.stl", "sha256": sha, "status": "ok"})
    if with_error:
        error = f"{ERROR_PART}.stl: the file is empty"
        rel = f"parts/{stem(ERROR_PART)}.json"
        doc = {"part": ERROR_PART, "status": "error", "error": error,
               "source": {"file": f"{ERROR_PART}.stl", "sha256": hashlib.sha256(b"").hexdigest()},
               "flags": [{"code": "analysis_failed", "reason": error}]}
        write(out / rel, dumps(doc))
        rows.append(_row(ERROR_PART, "error", doc["source"]["sha256"], rel, None, error))
        manifest.append({"part": ERROR_PART, "file": f"{ERROR_PART}.stl", "sha256": doc["source"]["sha256"],
                         "status": "error"})
    rows.sort(key=lambda r: r["part"])
    manifest.sort(key=lambda r: r["part"])
    with open(out / "summary.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    pd.read_csv(out / "summary.csv", keep_default_na=False, dtype=str).to_parquet(out / "summary.parquet")
    n_error = sum(r["status"] == "error" for r in rows)
    n_flagged = sum(r["status"] == "ok" and bool(r["flags"]) for r in rows)
    run = {"analyzer_version": "0.1.0", "started": "2024-05-01T02:00:00Z", "finished": "2024-05-01T02:00:09Z",
           "catalog": "catalogs/fixture", "params": params.as_dict(), "feeder": FEEDER, "jobs": 1,
           "backend": "joblib", "counts": {"ok": len(rows) - n_error - n_flagged, "flagged": n_flagged, "error": n_error},
           "parts": manifest}
    write(out / "run.json", json.dumps(run, indent=1) + "\n")
    return out
