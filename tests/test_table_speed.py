"""How slowly the table must tilt for a dynamic-model plan (analyzer/table_speed.py): the
natural time's closed form, units, the flag, the catalog and the command line."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from analyzer import PlanParams, analyze_part
from analyzer.catalog import CatalogError, load_catalog
from analyzer.feeder import Feeder
from analyzer.serialize import plan_to_dict
from analyzer.table_speed import MIN_RAMP_T0, speed_problems, table_speed, unit_metres

BOX = (0.02, 0.03, 0.05)  # metres


def _box(scale: float) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=np.array(BOX) * scale)
    box.apply_translation([0.3 * scale, -0.1 * scale, 0.2 * scale])
    return box


def _doc(mesh, units, wobble_s=2.0, model="dynamic"):
    plan = analyze_part(mesh, params=PlanParams(model=model, units=units, advice_budget=0),
                        feeder=Feeder(wobble_s=wobble_s))
    return plan_to_dict(plan, advise=False)


def test_the_validated_ramp_is_20_s_at_the_simulators_1_m():
    assert MIN_RAMP_T0 == pytest.approx(20.0 / math.sqrt(1.0 / 9.81))


def test_natural_time_of_a_box_in_closed_form():
    d = math.sqrt(sum(x * x for x in BOX))  # the bounding-box diagonal, metres
    speed = _doc(_box(1000.0), "mm")["table_speed"]
    assert speed["natural_time_s"] == pytest.approx(math.sqrt(d / 9.81), rel=1e-5)
    assert speed["min_ramp_s"] == pytest.approx(MIN_RAMP_T0 * math.sqrt(d / 9.81), rel=1e-5)
    assert speed["min_wobble_s"] == pytest.approx(2 * speed["min_ramp_s"], rel=1e-5)


@pytest.mark.parametrize("scale, units", [(1.0, "m"), (100.0, "cm"), (1000.0, "Millimetres"), (1 / 0.0254, "in")])
def test_the_same_part_in_any_unit_needs_the_same_seconds(scale, units):
    reference = _doc(_box(1000.0), "mm")["table_speed"]
    speed = _doc(_box(scale), units)["table_speed"]
    for key in ("natural_time_s", "min_ramp_s", "min_wobble_s"):
        assert speed[key] == pytest.approx(reference[key], rel=1e-5)


def test_without_known_units_there_are_no_seconds_and_no_flag():
    for units in (None, "furlongs"):
        doc = _doc(_box(1000.0), units, wobble_s=0.01)
        speed = doc["table_speed"]
        assert speed["units"] == units and speed["min_ramp_t0"] == pytest.approx(MIN_RAMP_T0, rel=1e-5)
        assert speed["natural_time_s"] is None and speed["min_ramp_s"] is None and speed["min_wobble_s"] is None
        assert "table_too_fast" not in {f["code"] for f in doc["flags"]}
    assert unit_metres("furlongs") is None and unit_metres(" MM ") == 1e-3


def test_a_wobble_shorter_than_two_ramps_is_flagged():
    need = _doc(_box(1000.0), "mm")["table_speed"]["min_wobble_s"]
    fast = _doc(_box(1000.0), "mm", wobble_s=0.9 * need)
    slow = _doc(_box(1000.0), "mm", wobble_s=need)
    assert fast["recommended"] is not None and fast["recommended"]["length"] > 0
    flag = [f for f in fast["flags"] if f["code"] == "table_too_fast"]
    assert len(flag) == 1 and f"{need:.3g} s" in flag[0]["reason"]
    assert "table_too_fast" not in {f["code"] for f in slow["flags"]}


def test_the_quasi_static_models_ask_nothing_of_the_tables_speed():
    doc = _doc(_box(1000.0), "mm", wobble_s=0.01, model="physical")
    assert "table_speed" not in doc and "table_too_fast" not in {f["code"] for f in doc["flags"]}
    assert speed_problems(None, 0.01) == []
    assert speed_problems(table_speed(1.0, None), 0.01) == []


def test_the_catalog_units_reach_the_plan(tmp_path):
    _box(1000.0).export(tmp_path / "box.stl")
    (tmp_path / "catalog.toml").write_text('[defaults]\nmodel = "dynamic"\nunits = "mm"\n')
    cat = load_catalog(tmp_path)
    assert cat.units == "mm" and cat.params.units == "mm"
    (tmp_path / "catalog.toml").write_text('[defaults]\nunits = 3\n')
    with pytest.raises(CatalogError, match="units"):
        load_catalog(tmp_path)


def test_plan_says_how_slowly_to_tilt(tmp_path):
    path = tmp_path / "box.stl"
    _box(1000.0).export(path)
    need = _doc(_box(1000.0), "mm")["table_speed"]["min_ramp_s"]
    out = subprocess.run([sys.executable, "-m", "analyzer.cli", "plan", str(path), "--model", "dynamic", "--units", "mm"],
                         capture_output=True, text=True, check=True).stdout
    assert f"tilt the table over at least {need:.3g} s" in out
    out = subprocess.run([sys.executable, "-m", "analyzer.cli", "plan", str(path), "--model", "dynamic"],
                         capture_output=True, text=True, check=True).stdout
    assert "natural times sqrt(d/g)" in out and "not in seconds" in out


def test_the_summary_the_operator_sheet_and_the_part_page_say_it():
    from analyzer.catalog import PartSpec
    from analyzer.report.booklet import sheet_lines
    from analyzer.report.sheets import part_figures
    from analyzer.report.html import render_part
    from analyzer.report.model import Row, part_view
    from analyzer.results import part_document, summary_row

    spec = PartSpec(id="box", file="box.stl")
    doc = part_document(spec, "0" * 64, {"status": "ok", "doc": _doc(_box(1000.0), "mm")})
    need = doc["table_speed"]["min_ramp_s"]
    row = summary_row(doc, cached=False, seconds=0.0)
    assert row["min_ramp_s"] == need and "table_too_fast" in row["flags"]
    view = part_view(doc, Row(part="box", status="ok", flags=tuple(row["flags"].split(";")), values=row,
                              json="parts/box.json"))
    said = f"tilt the table over at least {need:.3g} s and take as long back"
    assert any(said in line for line in sheet_lines(view))
    figures = {k: f.svg() for k, f in part_figures(view).items() if k != "thumb"}
    assert said in render_part(view, {}, figures)
    physical = part_document(spec, "0" * 64, {"status": "ok", "doc": _doc(_box(1000.0), "mm", model="physical")})
    assert summary_row(physical, cached=False, seconds=0.0)["min_ramp_s"] is None


def test_a_catalog_run_gives_the_ramp_in_its_summary_and_index(tmp_path):
    import json

    import pandas as pd

    from analyzer.cli import main

    cat, out = tmp_path / "cat", tmp_path / "out"
    cat.mkdir()
    _box(1000.0).export(cat / "box.stl")
    (cat / "catalog.toml").write_text('[defaults]\nmodel = "dynamic"\nunits = "mm"\n[feeder]\nwobble_s = 60.0\n')
    assert main(["run", str(cat), "--out", str(out), "--jobs", "1", "--pdf", "none"]) == 0
    doc = json.loads((out / "parts" / "box.json").read_text(encoding="utf-8"))
    need = doc["table_speed"]["min_ramp_s"]
    assert doc["params"]["units"] == "mm" and "table_too_fast" not in {f["code"] for f in doc["flags"]}
    assert pd.read_csv(out / "summary.csv")["min_ramp_s"].tolist() == [need]
    index = (out / "index.html").read_text(encoding="utf-8")
    assert ">ramp s</th>" in index and f">{need:.3g}<" in index
