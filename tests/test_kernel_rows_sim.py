"""validation/kernel_rows_mujoco.py: a row's cells against hand-worked counts, and a run of
one wobble whose row prints the dynamic model's own kernel beside MuJoCo's count (the full
table: validation/README.md)."""
import math
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from validation_scripts import load_script


@pytest.fixture(scope="module")
def script():
    pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco): simulator check skipped")
    module = load_script("kernel_rows_mujoco")
    return module


def test_a_rows_cells_are_shares_z_scores_and_the_total_variation(script):
    # 10 wobbles from face 1: 6 stay, 2 end on face 3 (the model: 0), 1 on face 0, 1 with no face
    # at rest; one more left face 1 before its wobble and is not counted.
    model = np.array([0.3, 0.7, 0.0, 0.0])
    counts = Counter({1: 6, 3: 2, 0: 1, None: 1, "left before the wobble": 1})
    row = script.row_text(1, counts, 11, model)
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == "1" and cells[1] == "10" and cells[3] == "1"
    # z: (share - p) / sqrt(max(p (1 - p), 1 / (4 n)) / n)
    z0 = (0.1 - 0.3) / math.sqrt(0.21 / 10)
    z3 = 0.2 / math.sqrt(0.025 / 10)
    assert cells[2] == f"0: 0.100 / 0.300 ({z0:+.1f}); 1: 0.600 / 0.700 (-0.7); 3: 0.200 / 0.000 ({z3:+.1f})"
    # TV: half of |0.1 - 0.3| + |0.6 - 0.7| + |0.2 - 0| + the 0.1 with no face.
    assert cells[4] == "0.300"


def test_one_wobble_prints_the_models_row_beside_it(script, capsys):
    from analyzer import PlanParams, analyze_part, wobble_kernel
    from analyzer.shapes import convex_mesh, random_polytope

    assert script.main(["--part", "C", "--tilt", "33.32", "--faces", "1", "--n", "1"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| 1 |")]
    assert len(rows) == 1
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    seed, points = script.POLYTOPES["C"]
    plan = analyze_part(convex_mesh(random_polytope(np.random.default_rng(seed), points)),
                        params=PlanParams(model="dynamic"))
    row = wobble_kernel(plan, 33.32)[1]
    shown = {int(m.group(1)): float(m.group(2)) for m in re.finditer(r"(\d+): [01]\.\d{3} / (\d\.\d{3})", cells[2])}
    # Every face the model reaches is listed with its probability (and any face MuJoCo reached).
    assert {j for j, p in enumerate(row) if p > script.SHOWN} <= set(shown)
    assert all(abs(shown[j] - row[j]) <= 5e-4 for j in shown)
    assert cells[1] == "1" and cells[3] in ("0", "1")


def test_a_mesh_file_at_its_plans_first_tilt(script, capsys):
    from analyzer import PlanParams, analyze_part
    from analyzer.simulate.schedule import recommended_schedule

    path = Path(__file__).resolve().parent.parent / "catalogs" / "demo" / "brackets" / "l_bracket.stl"
    assert script.main(["--part", str(path), "--faces", "0", "--n", "1"]) == 0
    out = capsys.readouterr().out
    tilt = math.degrees(recommended_schedule(analyze_part(path, params=PlanParams(model="dynamic"))).steps[0].tilt)
    assert out.startswith(f"l_bracket, one wobble at {tilt:.2f}°, ramps 20 s")
    assert len([line for line in out.splitlines() if line.startswith("| 0 | 1 |")]) == 1
