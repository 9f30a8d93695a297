"""Catalog runs with ``--simulate``: the document's ``simulation`` field, the summary's
``sim_success`` column, the part page's animation; a plain run unchanged."""
import io
import json
import shutil
from pathlib import Path

from analyzer.catalog import load_catalog
from analyzer.cli import main
from analyzer.cache import cache_key
from analyzer.flags import CODES, simulation_flag
from analyzer.pipeline import _task, run_catalog
from analyzer.results import read_summary

DEMO = Path(__file__).resolve().parent.parent / "catalogs" / "demo"


def catalog(tmp_path) -> Path:
    root = tmp_path / "cat"
    root.mkdir()
    shutil.copy(DEMO / "boxes" / "brick.stl", root / "brick.stl")  # oriented up to its symmetry: no flag
    shutil.copy(DEMO / "wedges" / "wedge.stl", root / "wedge.stl")  # flagged fragile_com
    return root


def run(root, out, **kw):
    return run_catalog(load_catalog(root), out, jobs=1, log=io.StringIO(), progress=False, **kw)


def doc(out, stem):
    return json.loads((out / "parts" / f"{stem}.json").read_text())


def test_simulate_flagged_replays_only_the_flagged_parts(tmp_path):
    root = catalog(tmp_path)
    out = tmp_path / "out"
    run(root, out, simulate="flagged", sim_wobbles=1)
    wedge, brick = doc(out, "wedge"), doc(out, "brick")
    assert wedge["flags"] and not brick["flags"]
    assert "simulation" not in brick
    sim = wedge["simulation"]
    starts = sum(f["resting"] for f in wedge["faces"])
    assert sim["starts"] == starts and sim["wobbles_per_step"] == 1 and sim["strategy"] == wedge["recommended"]["strategy"]
    assert sim["complete"] and sim["animation"] == "wedge.gif" and (out / "parts" / "wedge.gif").is_file()
    rows = {r["part"]: r for r in read_summary(out)}
    assert float(rows["wedge"]["sim_success"]) == sim["success_rate"]
    assert float(rows["wedge"]["sim_expected"]) == sim["model_success_rate"]
    assert rows["brick"]["sim_success"] == rows["brick"]["sim_expected"] == ""
    codes = [f["code"] for f in wedge["flags"]]
    assert ("fails_in_simulation" in codes) == (sim["success_rate"] < wedge["feeder"]["min_yield"])
    assert codes == sorted(codes, key=CODES.index)


def _simulated(success, starts=4, outside=0):
    per = [{"start": f, "success": f >= starts - success} for f in range(starts)]
    return {"feeder": {"min_yield": 0.99}, "flags": [],
            "simulation": {"engine": "mujoco", "wobbles_per_step": 40, "starts": starts, "success": success,
                           "success_rate": success / starts, "per_start": per, "wobbles": 160,
                           "wobbles_outside_model": outside}}


def test_a_plan_that_fails_in_the_simulator_is_flagged_with_the_starts_it_failed_from():
    flag = simulation_flag(_simulated(success=1, outside=3))
    assert flag["code"] == "fails_in_simulation"
    assert "from 1 of 4 starts (25 %), below the feeder's minimum yield of 99 %" in flag["reason"]
    assert "failed from faces {0, 1, 2}" in flag["reason"] and "3 of its 160 wobbles" in flag["reason"]
    assert simulation_flag(_simulated(success=4)) is None  # every start ended as planned
    doc = _simulated(success=3)
    doc["feeder"]["min_yield"] = 0.7
    assert simulation_flag(doc) is None  # 75 % is enough for this feeder
    assert simulation_flag({"feeder": {"min_yield": 0.99}, "simulation": None}) is None
    rolling = _simulated(success=1)
    rolling["simulation"]["wobbles_not_at_rest"] = 12
    assert "12 wobbles left it still moving after the wait" in simulation_flag(rolling)["reason"]
    assert "still moving" not in flag["reason"]
    # Wobbles outside a quasi-static model: the momentum it leaves out, and the model that has it.
    hint = ("the quasi-static model leaves out the momentum of the part's falls: plan it with the dynamic model "
            "(--model dynamic)")
    physical = _simulated(success=1, outside=3)
    physical["model"] = "physical"
    assert simulation_flag(physical)["reason"].endswith("left the model's transitions; " + hint)
    dynamic = {**physical, "model": "dynamic"}
    assert hint not in simulation_flag(dynamic)["reason"]  # (already that model)
    assert hint not in simulation_flag(_simulated(success=1))["reason"]  # (nothing left the model)


def test_plain_run_has_no_simulation_and_unchanged_cache_keys(tmp_path):
    root = catalog(tmp_path)
    cat = load_catalog(root)
    spec = next(s for s in cat.parts if s.id == "brick")
    task = _task(cat, spec, "0" * 64, (0, 0, 0, 0, 0), 5_000_000)
    plain = cache_key(task)
    assert "simulate" not in task
    out = tmp_path / "out"
    run(root, out)
    assert "simulation" not in doc(out, "brick")
    assert all(r["sim_success"] == "" for r in read_summary(out))
    # The animation's path is not part of the key; the simulation settings are.
    assert cache_key({**task, "gif": "/x/y.gif"}) == plain
    assert cache_key({**task, "simulate": {"mode": "all"}}) != plain


def test_cli_run_simulate_all_and_the_part_page_shows_the_animation(tmp_path, capsys):
    root = catalog(tmp_path)
    out = tmp_path / "out"
    (root / "brick.stl").unlink()
    assert main(["run", str(root), "--out", str(out), "--jobs", "1", "--simulate", "all", "--sim-wobbles", "2",
                 "--pdf", "none"]) == 0
    capsys.readouterr()
    wedge = doc(out, "wedge")
    sim = wedge["simulation"]
    assert sim["wobbles_per_step"] == 2 and sim["starts"] == sum(f["resting"] for f in wedge["faces"])
    page = (out / "parts" / "wedge.html").read_text()
    assert "Simulated replay" in page and 'src="wedge.gif"' in page
