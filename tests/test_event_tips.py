"""validation/event_tips.py's event-driven model: closed forms and invariants.

Housner's rocking block fixes the impact rule; the impact never adds energy; the planar fall
of a box (no corner pivot possible by symmetry) ends where the dynamic model's edge rotations
end it; a part below its tipping tilt stays.  No simulator needed.
"""
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from analyzer import dynamics
from analyzer.angles import transition_angles
from analyzer.hull import hull_faces
from analyzer.sweep import directions

from validation_scripts import load_script


@pytest.fixture(scope="module")
def ev():
    module = load_script("event_tips")
    return module


def _box(ev, extents):
    box = trimesh.creation.box(extents)
    faces = hull_faces(box.vertices)
    J = np.asarray(box.moment_inertia) / box.mass
    return box, faces, J, ev.body(np.asarray(box.vertices), np.asarray(box.center_mass), J, faces.normals)


@pytest.mark.parametrize("width,length,height", [(1.0, 10.0, 2.0), (1.0, 10.0, 3.0), (1.0, 2.0, 1.5), (1.0, 1.0, 1.0)])
def test_rocking_block_keeps_housners_ratio(ev, width, length, height):
    """A block rocking back onto its base about one bottom edge turns on about the other
    with w+/w- = 1 - 3/2 sin^2(alpha), tan(alpha) = width / height."""
    _, _, _, b = _box(ev, [width, length, height])
    x = np.array([0.0, 0.0, -b.V[:, 2].min()])
    contact = np.flatnonzero(x[2] + b.V[:, 2] < ev.TOUCH)
    omega = np.array([0.0, -1.0, 0.0])   # about +y through the right edge: the left comes down
    v = np.cross(omega, x - np.array([b.V[:, 0].max(), 0.0, 0.0]))
    held, after, _ = ev.impact(b, np.eye(3), x, omega, v, contact, np.array([0.0, 0.0, -1.0]))
    alpha = math.atan(width / height)
    assert after[1] / omega[1] == pytest.approx(1 - 1.5 * math.sin(alpha) ** 2, rel=1e-9)
    assert len(held) == 2 and np.allclose(b.V[held, 0], b.V[:, 0].min())   # the left edge


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_impacts_never_add_energy(ev, seed):
    """Whatever the touching corners and incoming twist, the energy after <= before."""
    rng = np.random.default_rng(seed)
    hull = trimesh.convex.convex_hull(rng.normal(size=(10, 3)))
    faces = hull_faces(hull.vertices)
    b = ev.body(np.asarray(hull.vertices), np.asarray(hull.center_mass),
                np.asarray(hull.moment_inertia) / hull.mass, faces.normals)
    f = int(rng.integers(faces.n))
    n = faces.normals[f]
    t = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
    t /= np.linalg.norm(t)
    R = np.column_stack([t, np.cross(-n, t), -n]).T   # face f down
    x = np.array([0.0, 0.0, -(b.V @ R.T)[:, 2].min()])
    contact = np.flatnonzero(x[2] + (b.V @ R.T)[:, 2] < ev.TOUCH)
    omega, v = rng.normal(size=3), rng.normal(size=3)
    v[2] = -abs(v[2]) - 1.0   # arriving
    Ic = R @ b.J @ R.T
    before = 0.5 * (omega @ Ic @ omega + v @ v)
    _, w, u = ev.impact(b, R, x, omega, v, contact, np.array([0.3, 0.0, -1.0]) / math.hypot(0.3, 1.0))
    assert 0.5 * (w @ Ic @ w + u @ u) <= before * (1 + 1e-12)


@pytest.mark.parametrize("extents,face_axis", [([1.0, 1.0, 3.0], 2), ([2.0, 1.0, 1.0], 0), ([1.0, 1.5, 2.5], 2)])
def test_planar_box_fall_ends_as_the_edge_model(ev, extents, face_axis):
    """A box tipped straight across an edge (downhill along a face axis) moves in a plane,
    where corner pivots add nothing: the event model ends on the dynamic model's face."""
    box, faces, J, b = _box(ev, extents)
    com = np.asarray(box.center_mass)
    face = int(np.argmin(faces.normals[:, face_axis]))   # resting on the -axis face
    stable = transition_angles(faces, com).stable
    assert stable[face]
    rigid = dynamics.rigid_part(faces, com, J, 1.0)
    basis, _ = directions(rigid, face)
    # the downhill direction along a box axis, in the directions' basis
    axis = np.eye(3)[(face_axis + 1) % 3]
    psi = math.atan2(axis @ basis[1], axis @ basis[0])
    D = math.cos(psi) * basis[0] + math.sin(psi) * basis[1]
    up = dynamics.rise(rigid, np.array([face]), D[None, :], max_stages=1)
    tilt = math.degrees(up.phi[1])
    model_end = -1 if up.tumbled[1] else int(up.face[1])
    end = ev.event_end(type("P", (), {"com": com, "gyration": J})(), faces, rigid, face, psi, tilt + 0.05)
    assert end.face == model_end


def test_part_below_its_tipping_tilt_stays(ev):
    """Held below the first-tip tilt, the part never moves off its face."""
    box, faces, J, _ = _box(ev, [1.0, 1.0, 3.0])
    com = np.asarray(box.center_mass)
    face = int(np.argmin(faces.normals[:, 2]))
    rigid = dynamics.rigid_part(faces, com, J, 1.0)
    # the tall box tips at atan(0.5 / 1.5) = 18.43 deg along a face axis
    end = ev.event_end(type("P", (), {"com": com, "gyration": J})(), faces, rigid, face, 0.0, 18.0)
    assert end.face == face and end.reason == "rest"


def test_wobble_gravity_below_and_above_the_tipping_tilt(ev):
    """Under one wobble's gravity (a slow ramp, so the table is quasi-static next to the
    fall): below the tipping tilt the tall box stays; above it, it tips where the tilt first
    passes the tipping tilt and ends where the run held just past that tilt ends."""
    box, faces, J, b = _box(ev, [1.0, 1.0, 3.0])
    com = np.asarray(box.center_mass)
    face = int(np.argmin(faces.normals[:, 2]))
    rigid = dynamics.rigid_part(faces, com, J, 1.0)
    part = type("P", (), {"com": com, "gyration": J})()
    held = ev.event_end(part, faces, rigid, face, 0.0, math.degrees(math.atan(0.5 / 1.5)) + 0.05)
    assert held.face != face and held.reason == "rest"
    basis, _ = directions(rigid, face)
    n = faces.normals[face]
    R0 = np.column_stack([basis[0], np.cross(-n, basis[0]), -n]).T
    corners = np.unique(np.vstack(faces.polygons), axis=0)
    body = ev.body(corners, com, J, faces.normals)
    for tilt_deg, expected in ((15.0, face), (25.0, held.face)):
        gravity = ev.WobbleGravity(math.radians(tilt_deg), 200.0, 5.0)
        end = ev.run(body, R0, gravity, t_max=gravity.duration + 60.0)
        assert (end.face, end.reason) == (expected, "rest")
