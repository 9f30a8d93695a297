"""Repeated wobbles as a Markov chain (analyzer/markov.py): closed forms of small chains,
the squaring path for slow chains, and exact against sampled expected wobbles."""
import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from analyzer import analyze_part
from analyzer.markov import _stepper, after, recurrent, settling, worst
from analyzer.shapes import random_polytope
from parts import UNLIMITED


def chain(rows):
    return csr_matrix(np.asarray(rows, dtype=float))


def leaky(p):
    """State 0 leaves for the absorbing state 1 with probability p per wobble."""
    return chain([[1 - p, p], [0, 1]])


@pytest.mark.parametrize("p", [0.3, 0.05, 1e-6])
def test_geometric_settling(p):
    """Settled after n wobbles with probability 1 - (1-p)^n: N_q = ceil(log(1-q)/log(1-p)),
    expected wobbles 1/p (p = 1e-6 needs millions of wobbles: the squaring path)."""
    q = 0.999
    s = settling(leaky(p), np.array([True, True]), np.array([1.0, 0.0]), q)
    n = math.ceil(math.log(1 - q) / math.log1p(-p))
    assert s.repetitions == n
    assert s.expected == pytest.approx(1 / p, rel=1e-9)
    assert s.after[0] == pytest.approx((1 - p) ** n, rel=1e-6) and s.after.sum() == pytest.approx(1.0)
    w = worst(leaky(p), np.array([True, True]), q)
    assert w.repetitions == n and w.expected == pytest.approx(1 / p, rel=1e-9)


def test_capped_count():
    """Counted up to a cap, a slow chain says "at least the cap"; a fast one its count."""
    states = np.array([True, True])
    assert worst(leaky(1e-3), states, 0.999, cap=51).repetitions == 51
    assert worst(leaky(0.5), states, 0.999, cap=51).repetitions == 10  # 0.5^10 < 0.001 < 0.5^9


def test_mixture_start_and_worst_start():
    """Two transient states leaving at different rates: the mixture needs fewer wobbles
    than the slow state alone, which is the worst start."""
    p = chain([[0.5, 0, 0.5], [0, 0.9, 0.1], [0, 0, 1]])
    states = np.ones(3, dtype=bool)
    mix = settling(p, states, np.array([0.9, 0.1, 0.0]), 0.999)
    # P(unsettled after n) = 0.9 * 0.5^n + 0.1 * 0.9^n
    n = next(n for n in range(1000) if 0.9 * 0.5 ** n + 0.1 * 0.9 ** n <= 0.001)
    assert mix.repetitions == n
    assert mix.expected == pytest.approx(0.9 * 2 + 0.1 * 10)
    w = worst(p, states, 0.999)
    assert w.repetitions == math.ceil(math.log(0.001) / math.log(0.9)) and w.expected == pytest.approx(10)


def test_at_least_one_wobble_and_settled_starts():
    p = leaky(0.5)
    s = settling(p, np.array([True, True]), np.array([0.0, 1.0]), 0.999, at_least=1)
    assert s.repetitions == 0 and s.expected == 0 and np.allclose(s.after, [0, 1])


def test_recurrent_classes():
    # 0 <-> 1 closed, 2 -> 0 transient, 3 absorbing.
    p = chain([[0.5, 0.5, 0, 0], [1, 0, 0, 0], [0.2, 0, 0.5, 0.3], [0, 0, 0, 1]])
    assert recurrent(p).tolist() == [True, True, False, True]


def test_after_matches_matrix_powers():
    rng = np.random.default_rng(0)
    m = rng.random((6, 6))
    m /= m.sum(axis=1)[:, None]
    v = rng.dirichlet(np.ones(6))
    for n in (0, 1, 7, 64, 65, 300):
        assert np.allclose(after(csr_matrix(m), v, n), v @ np.linalg.matrix_power(m, n), atol=1e-12)


def test_exact_expected_wobbles_match_sampled_chains():
    """A part's kernel at a tilt, sampled as a chain from its drop distribution: the mean
    number of wobbles to reach a recurrent face, and the face after N_q wobbles."""
    rng = np.random.default_rng(4)
    pts = random_polytope(rng, 14)
    plan = analyze_part(pts, com=0.6 * pts.mean(axis=0) + 0.4 * pts[2], feeder=UNLIMITED)
    from analyzer import wobble_kernel
    stable = plan.transitions.stable
    start = plan.probabilities.start
    found = False
    for k in range(1, plan.spectrum.m + 1):
        p = wobble_kernel(plan, math.degrees(plan.spectrum.tilt[k]))
        s = settling(csr_matrix(p), stable, start, 0.999)
        if s.expected < 0.5:
            continue
        found = True
        rec = np.zeros(plan.faces.n, dtype=bool)
        rec[np.flatnonzero(stable)] = recurrent(csr_matrix(p[np.ix_(stable, stable)]))
        cum = np.cumsum(p, axis=1)
        runs = 4000
        steps = np.zeros(runs)
        ends = np.zeros(plan.faces.n)
        for r in range(runs):
            f = rng.choice(plan.faces.n, p=start)
            n = 0
            while not rec[f]:
                f = int(np.searchsorted(cum[f], rng.random() * cum[f, -1], side="right"))
                n += 1
            steps[r] = n
        sigma = steps.std() / math.sqrt(runs)
        assert abs(steps.mean() - s.expected) <= 4 * sigma, (k, steps.mean(), s.expected)
        # Faces after exactly N_q wobbles.
        for r in range(runs):
            f = rng.choice(plan.faces.n, p=start)
            for _ in range(s.repetitions):
                f = int(np.searchsorted(cum[f], rng.random() * cum[f, -1], side="right"))
            ends[f] += 1
        sig = np.sqrt(np.maximum(s.after * (1 - s.after), 1e-12) / runs)
        assert np.all(np.abs(ends / runs - s.after) <= 4 * sig)
        break
    assert found


@pytest.mark.parametrize("kernel", ["scipy's", "none"])
def test_sparse_step_is_scipys_product(kernel, monkeypatch):
    """The sparse chains' product calls scipy's kernel directly (or, with a scipy that
    moved it, the public product): bit for bit what ``csr_matrix @ vector`` gives, both
    ways round."""
    import analyzer.markov as markov

    if kernel == "none":
        monkeypatch.setattr(markov, "_csr_matvec", None)
    else:
        assert markov._csr_matvec is not None  # the fast path is the one in use here
    rng = np.random.default_rng(7)
    dense = rng.random((60, 60)) * (rng.random((60, 60)) < 0.1)
    m, v = csr_matrix(dense), rng.random(60)
    assert np.array_equal(_stepper(m, rows=True)(v), m.T.tocsr() @ v)
    assert np.array_equal(_stepper(m, rows=False)(v), m @ v)


def test_a_chain_answers_a_question_again_from_memory_with_the_same_answer():
    """A chain remembers its settling and worst-case answers (advice re-plans share the
    chains and ask again): the same question gets the same (read-only) answer, a fresh
    chain the same values, another question its own."""
    from analyzer.markov import Chain

    p = chain([[0.5, 0.3, 0.2], [0.0, 1.0, 0.0], [0.1, 0.0, 0.9]])
    states = np.array([True, True, True])
    start = np.array([0.6, 0.0, 0.4])
    c = Chain(p, states)
    a = c.settling(start, 0.999, at_least=1)
    assert c.settling(start.copy(), 0.999, at_least=1) is a
    fresh = Chain(p, states).settling(start, 0.999, at_least=1)
    assert (a.repetitions, a.expected) == (fresh.repetitions, fresh.expected)
    assert np.array_equal(a.after, fresh.after)
    with pytest.raises(ValueError):
        a.after[0] = 1.0
    other = c.settling(start, 0.99, at_least=1)
    assert other.repetitions < a.repetitions
    assert c.worst_repetitions(0.999) == Chain(p, states).worst_repetitions(0.999)
    assert c.worst_repetitions(0.99, cap=3) == 3 < c.worst_repetitions(0.99)


def _first_plain(m, v, eps, rows, mask=None, stop=64):
    """``_first``'s stepping as first written: one product and one metric at a time, the
    metric ``x[mask].sum()``, ``np.sum`` or ``np.max`` (None: past ``stop``)."""
    if rows:
        metric = (lambda x: x[mask].sum()) if mask is not None else np.sum
        step = (lambda x: x @ m) if isinstance(m, np.ndarray) else (lambda x: m.T @ x)
    else:
        metric = np.max
        step = (lambda x: m @ x)
    if metric(v) <= eps:
        return 0, v
    for n in range(1, stop + 1):
        v = step(v)
        if metric(v) <= eps:
            return n, v
    return None, None


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("sparse", [False, True])
def test_first_metrics_match_the_plain_reductions(seed, sparse):
    """``_first``'s bare reductions (``np.add.reduce`` of the masked states taken by index,
    ``np.maximum.reduce``) stop at the same wobble with the same distribution, bit for bit,
    as ``x[mask].sum()``, ``np.sum`` and ``np.max`` did, on random chains of 7 to 1,500
    states (past 8 states numpy sums pairwise) with a few absorbing states."""
    from analyzer.markov import _first

    rng = np.random.default_rng(seed)
    n = [7, 40, 300, 1500, 90, 600][seed]
    p = rng.random((n, n)) * (rng.random((n, n)) < min(1.0, 8 / n))
    absorbing = rng.random(n) < 0.2
    absorbing[0] = True
    p[absorbing] = 0.0
    p[absorbing, absorbing] = 1.0
    p[~absorbing, ~absorbing] += 0.02  # (no empty rows)
    p /= p.sum(axis=1)[:, None]
    m = csr_matrix(p) if sparse else p
    start = rng.random(n)
    start /= start.sum()
    q = p[np.ix_(~absorbing, ~absorbing)]  # the transient block
    q = csr_matrix(q) if sparse else q
    for mm, rows, mask, v, eps in ((m, True, ~absorbing, start, 1e-3), (q, True, None, start[~absorbing], 1e-3),
                                   (q, False, None, np.ones(q.shape[0]), 0.2)):
        got = _first(mm, v, eps, rows=rows, mask=mask, cap=64)
        want = _first_plain(mm, v, eps, rows=rows, mask=mask)
        assert want[0] is not None and want[0] > 0  # (the case steps)
        assert got[0] == want[0] and np.array_equal(got[1], want[1])
