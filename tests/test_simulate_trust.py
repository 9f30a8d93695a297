"""Small versions of validation/sim_trust.py: the checks the package's MuJoCo settings
(analyzer.simulate.mujoco_model.SETTINGS) were chosen by.  A few seconds each."""
import math
from dataclasses import replace

import numpy as np
import pytest

from analyzer.simulate.mujoco_model import SETTINGS, MujocoTable
from analyzer.simulate.orientation import resting_rotation
from analyzer.simulate.wobble import Wobble

from validation_scripts import load_script


@pytest.fixture(scope="module")
def trust():
    module = load_script("sim_trust")
    return module


def test_resting_coin_stays_still(trust):
    """Bottom, top and one facet (the coin's narrowest stance), 20 simulated seconds each."""
    plan, part = trust.coin_part(SETTINGS)
    drift, rotation = trust.rest_drift(plan, part, SETTINGS, seconds=20.0, faces=[0, 1, 2])
    assert drift < 1e-6 and rotation < 1e-4, (drift, rotation)


def test_energy_never_rises_across_impacts(trust):
    """The coin falling flat from its rim, and random drops: the energy after any step
    never exceeds the energy before it by more than 1e-5 m g size."""
    assert trust.coin_fall_energy(SETTINGS) < 1e-5
    assert trust.drop_energy(SETTINGS, drops=2) < 1e-5


def test_energy_check_books_the_work_of_turning_gravity(trust):
    """A resting coin 10 m uphill of the origin wobbled to 10 deg does not move, yet
    turning gravity raises its potential -g.x by ~1.7 m g size: booked as gravity's work
    the balance stays at zero (unbooked, the wobble would count as an energy gain)."""
    plan, part = trust.coin_part(SETTINGS)
    table = MujocoTable(part, SETTINGS)
    table.place(resting_rotation(plan.faces.normals[0]))
    table.data.qpos[0] -= 10.0  # still on the infinite table; downhill is +x
    health = table.run(4.5, Wobble(math.radians(10.0), 0.0, 2.0, 0.5))
    assert health.energy_gain < 1e-6 and health.resets == 0
    assert np.linalg.norm(table.com_position()[:2] - [-10.0, 0.0]) < 0.2  # it did not move away


@pytest.mark.parametrize("alpha_deg", [10.0, 30.0])
def test_rocking_block_keeps_housners_ratio(trust, alpha_deg):
    measured, predicted = trust.housner_ratio(alpha_deg, SETTINGS)
    assert measured == pytest.approx(predicted, rel=0.02)


def test_tipping_thresholds_within_a_hundredth_of_a_degree(trust):
    """Coin bottom -> facet (75.96 deg), facet -> bottom (14.04 deg), box bottom -> side:
    the part stays 0.01 deg below the static threshold and tips 0.01 deg above it."""
    for name, stays, tips in trust.threshold_errors(SETTINGS, margin_deg=0.01):
        assert stays and tips, name


def test_coin_replay_gains_no_energy_and_never_resets(trust):
    """The issue's coin: stiff contacts made it jump and MuJoCo reset.  One wobble at
    73.34 deg from each of its 26 resting faces: no reset, no energy gained."""
    gain, resets, n = trust.coin_replay_health(SETTINGS, wobbles=1)
    assert n == 26 and resets == 0 and gain <= SETTINGS.energy_tol


def test_large_corner_spheres_fail_the_thresholds(trust):
    """The threshold check can fail: corner spheres of radius 1e-3 of the size lower the
    contact plane below the corners, which raises the COM's effective height, and the
    coin tips ~0.15 deg early (the reason for SETTINGS.corner_radius = 1e-6)."""
    big = replace(SETTINGS, corner_radius=1e-3)
    assert not all(stays for _, stays, _ in trust.threshold_errors(big, margin_deg=0.01))


def test_coin_that_rolled_away_comes_to_rest_on_the_flat_table(trust):
    """The replay of issue 12's coin: from a facet, one wobble at its plan's 73.41 deg
    sends it rolling down the table like a wheel.  Back on the flat table the impacts
    between its rim facets (each keeps 95.5 % of the energy, Housner's loss) stop it by
    themselves, well after the 5 s the replay used to wait, and the settling gains no
    energy: the flat table must wait that long (SETTINGS.settle_s)."""
    plan, part = trust.coin_part(SETTINGS)
    table = MujocoTable(part, SETTINGS)
    rng = np.random.default_rng([0, 1])  # the replay's draws for its start on face 1
    table.place(resting_rotation(plan.faces.normals[1], rng.uniform(0, 2 * math.pi)))
    table.settle()
    table.run(4.5, Wobble(math.radians(73.41), rng.uniform(0, 2 * math.pi), 2.0, 0.5))
    flat = table.time
    health, at_rest = table.settle()
    assert at_rest and health.ok(SETTINGS)
    assert table.time - flat > 5.0
