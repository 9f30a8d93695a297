"""A small run of validation/tipping_mujoco.py: MuJoCo tips the issue's obtuse prism where
the physical (edge segment) model says, and not where the paper's edge-line formula says.

Skips when MuJoCo is not installed (``pip install mujoco``, the ``sim`` extra).  A coarse
8-step bisection over [0, 89] deg (0.35 deg resolution) resolves the 2.9 deg gap between
the two models across AC; a few seconds on one core.
"""

import pytest

from validation_scripts import load_script

pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco): simulator check skipped")


@pytest.fixture(scope="module")
def tm():
    module = load_script("tipping_mujoco")
    return module


@pytest.fixture(scope="module")
def coarse(tm):
    return tm.SimConfig(steps=8, hold_s=3.0)


def brackets(value, m, slack=0.01):
    return m.lo - slack <= value <= m.hi + slack


@pytest.mark.parametrize("edge", ["AB", "AC"])
def test_simulated_tipping_matches_physical_model(tm, coarse, edge):
    prism = tm.ISSUE_PRISM
    k = {tm.edge_name(prism, k): k for k in range(3)}[edge]
    paper, physical = tm.model_angles(prism)[k]
    m = tm.bisect(tm.TiltSim(prism, coarse), tm.nearest_direction(prism, k))
    assert tm.edge_of(prism, m.pivot) == k, f"tipped across {tm.pivot_name(m.pivot)}, not {edge}"
    assert brackets(physical, m), f"physical {physical:.3f} outside simulated [{m.lo:.3f}, {m.hi:.3f}]"
    if edge == "AC":
        # The foot's perpendicular misses AC: the line formula is far too low.
        assert paper < m.lo - 1.0, f"paper {paper:.3f} vs simulated [{m.lo:.3f}, {m.hi:.3f}]"
    else:
        assert brackets(paper, m)


def test_axis_parallel_to_ac_tips_across_bc_first(tm, coarse):
    """Downhill perpendicular to AC (the direction behind the line formula) the gravity
    point leaves the face across BC, long before the paper's 73 deg."""
    prism = tm.ISSUE_PRISM
    names = {tm.edge_name(prism, k): k for k in range(3)}
    az = tm.perpendicular_direction(prism, names["AC"])
    exit_edge, predicted = tm.ray_exit(prism, az)
    m = tm.bisect(tm.TiltSim(prism, coarse), az)
    assert exit_edge == names["BC"] == tm.edge_of(prism, m.pivot)
    assert brackets(predicted, m)
