"""The dynamic model's fast paths, bit for bit against the plain computation: the stacked
dot products of ``dynamics._heights``, a part whose impacts never add energy left to rock
to rest rather than stopped by its face's lowest barrier, and every particle's result
being its own whatever the batch (``settle`` compacts its rows as particles stop, ``rise``
starts a particle's next stage while others still settle, ``sweep.simulate`` descends only
the stages that did not roll away).  On the filleted idler riser, where a part rocks over
the fillet's thin facets for hundreds of rounds after the others have stopped."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh

from analyzer import analyze_part
from analyzer import dynamics as dy
from analyzer import sweep
from analyzer.mass import gyration

MESHES = Path(__file__).parent / "meshes"


def same(a, b) -> bool:
    """Equal bit for bit (so -0.0 differs from 0.0, and NaN equals itself)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def idler():
    plan = analyze_part(MESHES / "idler_riser.STL")
    J = gyration(trimesh.load(MESHES / "idler_riser.STL"), plan.faces)[0]
    return dy.rigid_part(plan.faces, plan.com, J), np.flatnonzero(plan.hierarchy.resting)


def test_heights_are_the_separate_dot_products(idler):
    part, _ = idler
    rng = np.random.default_rng(0)
    for p in (1, 2, 3, 5, 17, 1000):
        d = rng.integers(0, part.k, p)
        G = rng.normal(size=(p, 3))
        G[rng.random((p, 3)) < 0.1] = 0.0
        A, B, C = dy._heights(part, d, G)
        for got, w in ((A, part.wa), (B, part.wb), (C, part.wc)):
            assert same(got, -np.einsum("ij,ij->i", G, w[d]))


def test_rocking_to_rest_is_stopping_below_the_lowest_barrier(idler):
    """``lossy`` (no impact keeps more than all) skips the lowest-barrier stop: the rise and
    every descent as with it."""
    part, resting = idler
    assert part.lossy
    stops = dataclasses.replace(part, lossy=False)
    face, D = [], []
    for f in resting.tolist():
        basis, psi = sweep.directions(part, f)
        psi = psi[:: len(psi) // 12]
        face.append(np.full(len(psi), f))
        D.append(np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1])
    face, D = np.concatenate(face), np.concatenate(D)
    fast, plain = dy.rise(part, face, D), dy.rise(stops, face, D)
    for name in fast.__dataclass_fields__:
        assert same(getattr(fast, name), getattr(plain, name)), name
    for a, b in zip(dy.descend(part, fast.face, fast.D, fast.phi), dy.descend(stops, fast.face, fast.D, fast.phi)):
        assert same(a, b)


def start_directions(part, resting, per_face: int):
    face, D = [], []
    for f in resting.tolist():
        basis, psi = sweep.directions(part, f)
        psi = psi[:: len(psi) // per_face][:per_face]
        face.append(np.full(len(psi), f))
        D.append(np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1])
    return np.concatenate(face), np.concatenate(D)


def rise_in_step(part, face, D):
    """``dynamics.rise`` as every particle doing stage s together, stage after stage (the
    plain computation: one ``settle`` a stage)."""
    face, D = face.copy(), D.copy()
    n = len(face)
    phi, sig, turned = np.zeros(n), np.zeros(n, dtype=np.uint64), np.zeros(n)
    out = [(np.arange(n), phi.copy(), face.copy(), D.copy(), np.zeros(n, dtype=bool))]
    alive, stage, loops = np.arange(n), 0, []
    while alive.size and stage < dy.MAX_TIPS:
        stage += 1
        t_out, e_out, _, _ = dy.ray(part, face[alive], D[alive])
        tilt = np.maximum(np.arctan2(t_out, part.height[face[alive]]), phi[alive])
        up = tilt < dy.HALF_PI
        alive, tilt, e_out = alive[up], tilt[up], e_out[up]
        if not alive.size:
            break
        turned[alive[tilt > phi[alive] + dy.SAME_TILT]] = 0.0
        phi[alive] = tilt
        visits = []
        f, d, tumbled, s, t = dy.settle(part, face[alive], D[alive], tilt, e_out, sig[alive], turned[alive], visits)
        face[alive], D[alive], sig[alive], turned[alive] = f, d, s, t
        out.append((alive.copy(), tilt.copy(), f, d, tumbled))
        loops += [(alive[i[tumbled[i]]], fc[tumbled[i]]) for i, fc in visits]
        alive = alive[~tumbled]
    if alive.size:
        out[-1][4][np.isin(out[-1][0], alive)] = True
    pid, ph, fc, dd, tb = (np.concatenate(x) for x in zip(*out))
    order = np.lexsort((ph, pid))
    loop_pid, loop_face = dy.face_pairs(loops)
    return dy.Rise(pid=pid[order], phi=ph[order], face=fc[order], D=dd[order], tumbled=tb[order], sig=sig,
                   loop_pid=loop_pid, loop_face=loop_face)


@pytest.mark.parametrize("max_tips,held", [(dy.MAX_TIPS, dy.VISITS_HELD), (1, dy.VISITS_HELD), (dy.MAX_TIPS, 0)])
def test_rise_is_stage_after_stage(idler, monkeypatch, max_tips, held):
    """Also with particles still tipping after MAX_TIPS stages (they roll away from the
    last), and with the visits of stopped rows dropped after every round."""
    monkeypatch.setattr(dy, "MAX_TIPS", max_tips)
    monkeypatch.setattr(dy, "VISITS_HELD", held)
    part, resting = idler
    face, D = start_directions(part, resting, 8)
    fast, plain = dy.rise(part, face, D), rise_in_step(part, face, D)
    assert fast.tumbled.any() and len(fast.loop_pid)
    assert np.bincount(fast.pid).max() > max_tips or max_tips == dy.MAX_TIPS  # some reached the last stage
    for name in fast.__dataclass_fields__:
        assert same(getattr(fast, name), getattr(plain, name)), name


def first_tips(part, resting, per_face: int):
    """Start face, downhill direction, tilt and edge of the first tip of a rise, for
    ``per_face`` evenly spaced directions of every resting face."""
    face, D = [], []
    for f in resting.tolist():
        basis, psi = sweep.directions(part, f)
        psi = psi[:: len(psi) // per_face]
        face.append(np.full(len(psi), f))
        D.append(np.cos(psi)[:, None] * basis[0] + np.sin(psi)[:, None] * basis[1])
    face, D = np.concatenate(face), np.concatenate(D)
    t_out, e_out, _, _ = dy.ray(part, face, D)
    tilt = np.arctan2(t_out, part.height[face])
    up = tilt < dy.HALF_PI
    return face[up], D[up], tilt[up], e_out[up]


def test_settle_of_a_batch_is_each_particle_alone(idler):
    part, resting = idler
    face, D, tilt, edge = first_tips(part, resting, 16)
    sig = np.arange(len(face), dtype=np.uint64) * np.uint64(7919)
    turned = np.linspace(0.0, 1.0, len(face))
    visits = []
    batch = dy.settle(part, face, D, tilt, edge, sig, turned, visits)
    tumbled = batch[2]
    assert tumbled.any() and not tumbled.all()  # rows stop at very different rounds
    for i in range(len(face)):
        alone = []
        one = dy.settle(part, face[i:i + 1], D[i:i + 1], tilt[i:i + 1], edge[i:i + 1], sig[i:i + 1],
                        turned[i:i + 1], alone)
        for a, b in zip(batch, one):
            assert same(a[i:i + 1], b)
        assert ({int(f) for ids, fs in visits for p, f in zip(ids.tolist(), fs.tolist()) if p == i}
                == {int(f) for _, fs in alone for f in fs.tolist()})


@pytest.mark.parametrize("descents_roll", [False, True])
def test_simulate_of_a_batch_is_its_samples(idler, monkeypatch, descents_roll):
    """With ``descents_roll`` every descent also reports its start face as rolled over (on
    the idler none rolls away), so the rows of the descents, which skip the stages that
    rolled away on the rise, must find their stages."""
    if descents_roll:
        real = sweep.descend

        def descend(part, face, D, phi, loops=None):
            out = real(part, face, D, phi, loops)
            loops.append((np.arange(len(face)), np.array(face)))
            return out

        monkeypatch.setattr(sweep, "descend", descend)
    part, resting = idler
    bases, face, psi = {}, [], []
    for f in resting.tolist():
        bases[f], p = sweep.directions(part, f)
        face.append(np.full(6, f))
        psi.append(p[:: len(p) // 6][:6])
    face, psi = np.concatenate(face), np.concatenate(psi)
    whole = sweep.simulate(part, face, psi, bases)
    assert (whole.stage_final == sweep.ROLLS_AWAY).any() and (whole.stage_final != sweep.ROLLS_AWAY).any()
    last = np.r_[whole.stage_of[1:] != whole.stage_of[:-1], True]
    assert last[whole.away_row].all() != descents_roll
    apart = sweep._concat([sweep.simulate(part, face[i:i + 1], psi[i:i + 1], bases) for i in range(len(face))])
    for name in whole.__dataclass_fields__:
        assert same(getattr(whole, name), getattr(apart, name)), name
