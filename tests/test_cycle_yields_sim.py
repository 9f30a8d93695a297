"""A small run of validation/cycle_yields_mujoco.py: one drop of angle_block replayed with
the one-step strategy of its pose 4's front within a cycle of 2 wobbles a step, the row
printed beside the model's yield within that cycle (the full table: validation/README.md)."""
import re

import pytest

from validation_scripts import load_script

pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco): simulator check skipped")


def test_a_small_replay_prints_the_fronts_row(capsys):
    module = load_script("cycle_yields_mujoco")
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
    assert cells[6] == f"{100 * one[0].worst_yield:.2f} % (face {one[0].worst_face})"
    assert re.fullmatch(r"[01]/1 \(\d\.\d\)", cells[8])


def test_replays_from_one_face_include_the_worst_start_front(capsys):
    module = load_script("cycle_yields_mujoco")
    from analyzer import PlanParams, analyze_part, cycle_yields
    from analyzer.feeder import Feeder
    from analyzer.meshio import load_mesh

    args = ["--only", "angle_block", "--worst-start", "--from-face", "0", "--repeats", "1", "--max-steps", "1",
            "--wobbles-per-step", "2", "--faces"]
    assert module.main(args) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [line for line in out if line.startswith("| angle_block ")]
    # (--faces: each row's one start, its face after its one step)
    assert len([line for line in out if re.fullmatch(r"    start 0: faces after each step \[(\d+|None)\], \d+ wobbles "
                                                      r"outside the model", line)]) == len(rows)
    plan = analyze_part(load_mesh(module.ROOT / "tests" / "meshes" / "angle_block.STL"),
                        params=PlanParams(model="dynamic"), feeder=Feeder(wobbles_per_step=2))
    _, chosen = module.strategies(cycle_yields(plan), 4, 1, worst_start=True)
    assert "worst-start front" in [label for label, _ in chosen]  # (else this checks nothing new)
    assert [c.strip() for r in rows for c in r.strip("|").split("|")][2::10] == [label for label, _ in chosen]
    for row, (_, s) in zip(rows, chosen):
        cells = [c.strip() for c in row.strip("|").split("|")]
        # One start on face 0: the model expects its yield from face 0, and says so.
        m = re.fullmatch(r"([01])/1 \((\d\.\d)\)", cells[8])
        assert m, cells[8]
        if s.worst_face == 0:
            assert float(m.group(2)) == pytest.approx(s.worst_yield, abs=0.05)
