"""Which of the seed's lemmas (docs/theory.md, "Why the shortest-strategy search is exact")
still hold under the dynamic model, against the naive semantics of
tests/dynamic_reference.py.  Those that fail are shown on pinned counterexamples; that is
why the dynamic model is planned by a plain search over beliefs (beliefs.py)."""
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from analyzer import PlanParams, analyze_part
from analyzer.shapes import random_polytope

from dynamic_reference import DynamicReference
from reference import reach
from parts import random_parts

SETTINGS = settings(max_examples=5, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def dynamic_reference(pts, com, restitution=PlanParams().restitution):
    return DynamicReference(analyze_part(pts, com=com, params=PlanParams(model="dynamic", restitution=restitution)))


def pinned(seed, n=12):
    """A random part as tests/parts.py draws them, from a fixed seed."""
    rng = np.random.default_rng(seed)
    pts = random_polytope(rng, n)
    w = rng.dirichlet(np.ones(n))
    shrink = rng.uniform(0.05, 0.9)
    return pts, pts.mean(axis=0) * (1 - shrink) + shrink * (w @ pts)


def reach_is_nested(ref):
    return all(reach(ref.adj[k], [f]) <= reach(ref.adj[k + 1], [f])
               for k in range(ref.m) for f in ref.resting)


def lemma_1_holds(ref):
    """F_j(F_i({f})) is a subset of F_j({f}) for i < j."""
    return all(ref.wobble(ref.wobble([f], i), j) <= ref.wobble([f], j)
               for f in ref.resting for i, j in itertools.combinations(range(ref.m + 1), 2))


def going_down_filters(ref):
    """Fact 1: after a wobble at a from every resting face, one at b < a leaves belief & R_b."""
    R = [ref.resting & ref.rec[k] for k in range(ref.m + 1)]
    return all(ref.apply(ref.resting, [a, b]) == ref.apply(ref.resting, [a]) & R[b]
               for a in range(1, ref.m + 1) for b in range(1, a))


@SETTINGS
@given(random_parts(max_points=9))
def test_repeating_an_action_changes_nothing(part):
    """W_k(W_k(X)) = W_k(X) and W_k(X | Y) = W_k(X) | W_k(Y): they need no nesting."""
    ref = dynamic_reference(*part)
    faces = sorted(ref.resting)
    for k in range(ref.m + 1):
        once = ref.apply(ref.resting, [k])
        assert ref.apply(once, [k]) == once
        x, y = faces[::2], faces[1::2]
        assert ref.apply(x + y, [k]) == ref.apply(x, [k]) | ref.apply(y, [k])


@SETTINGS
@given(random_parts(max_points=9))
def test_from_every_resting_face_one_wobble_leaves_its_resting_recurrent_faces(part):
    """Fact 3's first half, W_j(S) = R_j, holds: every recurrent face is resting and
    reached (all resting faces are in S).  (The model builds D on resting faces only.)"""
    ref = dynamic_reference(*part)
    for j in range(1, ref.m + 1):
        assert ref.apply(ref.resting, [j]) == ref.resting & ref.rec[j]


def valleys_can_be_dropped(ref):
    """Fact 2: a > b < c gives the same belief as a, c (from every resting face)."""
    return all(ref.apply(ref.resting, [a, b, c]) == ref.apply(ref.resting, [a, c])
               for a, b, c in itertools.product(range(1, ref.m + 1), repeat=3) if a > b < c)


@pytest.mark.parametrize("seed,restitution,fails", [
    (14, 1.0, (reach_is_nested, going_down_filters)),
    (19, 1.0, (reach_is_nested, lemma_1_holds)),
    (56, 0.9, (going_down_filters, valleys_can_be_dropped)),
])
def test_lemmas_that_fail_under_the_dynamic_model(seed, restitution, fails):
    """Counterexamples (found by a search over seeds 12..60): reachability is not nested
    in the tilt, and neither Lemma 1, nor 'going down only filters', nor (at restitution
    0.9) 'valleys can be dropped' survives."""
    ref = dynamic_reference(*pinned(seed), restitution)
    for holds in fails:
        assert not holds(ref), holds.__name__
