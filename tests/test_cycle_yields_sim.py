"""A small run of validation/cycle_yields_mujoco.py: one drop of angle_block replayed with
the one-step strategy of its pose 4's front within a cycle of 2 wobbles a step, the row
printed beside the model's yield within that cycle (the full table: validation/README.md)."""
import importlib.util
import re
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco): simulator check skipped")

SCRIPT = Path(__file__).resolve().parent.parent / "validation" / "cycle_yields_mujoco.py"


def test_a_small_replay_prints_the_fronts_row(capsys):
    spec = importlib.util.spec_from_file_location("cycle_yields_mujoco", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    from analyzer import PlanParams, analyze_part, cycle_yields
    from analyzer.feeder import Feeder
    from analyzer.meshio import load_mesh

    assert module.main(["--only", "angle_block", "--drops", "1", "--max-steps", "1", "--wobbles-per-step", "2"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| angle_block ")]
    plan = analyze_part(load_mesh(module.ROOT / "tests" / "meshes" / "angle_block.STL"),
                        params=PlanParams(model="dynamic"), feeder=Feeder(wobbles_per_step=2))
    entry = next(c for c in cycle_yields(plan).poses if c.pose == 4)
    one = [e for e in entry.front if len(e.actions) == 1]
    assert len(rows) == len(one) == 1  # (pose 4 is not forced: no planner row)
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[2] == "front" and cells[3].startswith(str(list(one[0].actions)))
    assert cells[4] == "2" and cells[5] == f"{100 * one[0].yield_:.2f} %"
    assert re.fullmatch(r"[01]/1 \(\d\.\d\)", cells[7])
