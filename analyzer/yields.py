"""The most parts a strategy can leave in each pose: the best yields (docs/theory.md,
"Best yields").

A pose the planner cannot force (no strategy leaves the part in it for certain) is still
where a designer may want the part, with the parts that end elsewhere sent round again.
Its question is then how often: the *best yield* of a pose is the largest probability, over
the strategies the feeder can perform (at most ``max_wobbles`` steps, each a performable
action at the tilt the plan's one rule chooses for it, ``Wobbling.tilts``, and each settling
within ``max_repetitions`` wobbles from every face at q), that a part arriving with the
plan's start distribution ends in the pose once every step has settled.  A settled step is
its chain's limit (``markov.Chain.limit``: the mass sent into each closed class, spread by
the class's stationary distribution), so a strategy's settled yield is exact in the model;
its repetitions, expected wobbles and the yield after those repetitions are the same odds
every reported strategy has (``Wobbling.odds``).

The search is exact: breadth first over the action sequences, shorter first, with a branch
and bound.  The bound of a sequence with r steps left is its distribution times V_r, the
best yield from each face when the next action may be chosen knowing the face (V_0 the
pose's indicator, V_r = max(V_{r-1}, max_k A_k V_{r-1}), A_k the limit of action k): no
fixed sequence does better.  Repeating an action is never searched (a settled step's limit
is idempotent).  Ranking: the largest settled yield (to 1e-9), then the fewest steps, then
the fewest expected wobbles, then the lowest action ids; a pose the planner forces keeps
the planner's strategy (``Poses.orientable``) where the feeder can perform it and no other
does better.  A pose that does best as dropped (no step) is left out of the answer, unless
forced; a declared target is searched as one more pose, the union of its faces.  Past
``MAX_ACTIONS`` performable actions no search is made; past ``MAX_SEQUENCES`` sequences (or
``MAX_NUMBERS`` numbers in their distributions) it stops and says its answers are the best
found, not proven best.  A second search ranks by the worst start face's settled yield (the
least over the faces a part may start on, each alone: what a part arriving on any face gets),
and within a fixed cycle (``cycle_search``) a second front does.  ``search`` works with
either model's kernel; ``best_yields`` gives the dynamic model's only, since the
quasi-static models' best strategies failed in MuJoCo (``QUASI_STATIC_NOTE``).  Face ids as
in ``hull.py``; radians inside.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import GeometryError
from .feeder import Feeder
from .probability import StrategyOdds, Wobbling, plan_wobbles
from .spectrum import tilt_candidates

#: Performable actions the search takes; a part with more gets no search (its note says so).
MAX_ACTIONS = 40
#: Sequences the search may make for one part before it stops with the best found ...
MAX_SEQUENCES = 100_000
#: ... and numbers in their distributions (a sequence's: n faces times its starts, one for
#: the start distribution, one per start face for the worst start face's): its memory.
MAX_NUMBERS = 25_000_000
#: Settled yields this close are equal (then the fewest steps, then expected wobbles decide).
TOL = 1e-9
#: Equally good sequences kept per pose for the expected wobbles to decide between.
TIES = 8


@dataclass(frozen=True, eq=False)
class BestYield:
    """One pose's best strategy.

    pose, faces: the pose and its faces (pose None: a declared target's faces).
    actions:     the strategy (() when no strategy beats letting the part lie as dropped).
    settled:     the probability of ending in the pose once every step has settled.
    odds:        the strategy's odds with each step repeated N_q times (its repetitions,
                 expected wobbles, the distribution after it; ``odds.yield_on(faces)``).
    forced:      the planner forces the pose (``Poses.orientable``) or reaches the target;
                 its strategy is the one given unless the feeder cannot perform it or
                 another does better in the odds (a kernel that parts ways with the
                 planner's graph: the document's ``kernel_check``).
    proven:      no other strategy within the feeder's limits does better (the search
                 finished).
    worst_face, worst_settled: of the faces a part may start on (``BestYields.starts``), the
                 one the settled strategy leaves in the pose least often (the lowest id of
                 equals), and that probability (None where too many to follow each).
    worst_start_actions, worst_start_tilts, worst_start_face, worst_start_settled: the
                 strategy whose worst start face's settled yield is the largest (``actions``
                 itself where it does as well), its tilts (radians), that face and yield;
                 None where that search was not made (``BestYields.worst_note``).
    worst_start_proven: that search finished.
    """

    pose: int | None
    faces: tuple
    actions: tuple
    settled: float
    odds: StrategyOdds
    forced: bool
    proven: bool
    worst_face: int | None = None
    worst_settled: float | None = None
    worst_start_actions: tuple | None = None
    worst_start_tilts: tuple | None = None
    worst_start_face: int | None = None
    worst_start_settled: float | None = None
    worst_start_proven: bool = False


@dataclass(frozen=True)
class BestYields:
    """Per pose (in pose order) its best yield, for the poses a strategy brings the part to
    more often than it lies there as dropped and those the planner forces (any other does
    best as dropped: its drop probability); ``actions``: the actions searched (after the
    feeder's limits); ``note``: why no search was made or why it is not proven ('' if it
    was made and finished); ``feeder``: the limits searched within; ``target``: the
    declared target's best yield (its ``pose`` None), or None; ``starts``: the faces a part
    may start on (those of the start distribution), whose worst each strategy names;
    ``worst_note``: why the worst start face's search was not made or is not proven ('' if
    it was made and finished)."""

    poses: tuple
    actions: tuple
    feeder: Feeder
    note: str = ""
    target: BestYield | None = None
    starts: tuple = ()
    worst_note: str = ""


def search(wobbling: Wobbling, spectrum, hierarchy, poses, start: np.ndarray, feeder, forced: dict,
           target=None) -> BestYields:
    """The best yield of every pose (``poses.members``), and of a declared target's faces
    ``target`` (its ``TargetResult``, or None), for parts arriving with ``start`` (n,).
    ``spectrum``, ``hierarchy``: the plan's (``Wobbling.tilts``' arguments); ``forced``:
    {pose: Strategy} the planner forces."""
    performable = _performable(spectrum, feeder)
    if len(performable) > MAX_ACTIONS:
        note = _too_many(performable)
        return BestYields(poses=(), actions=(), feeder=feeder, note=note, worst_note=note)
    mine = _mine(forced, target)
    wobbling.choose_tilts(spectrum, hierarchy, performable + [k for s in mine.values() for k in s.actions])
    q, cap = feeder.settle_probability, feeder.max_repetitions
    chains = {}
    made = wobbling.chains_at([wobbling.chosen[k] for k in performable])  # (in one pass)
    for k in performable:
        chain = made[wobbling.chosen[k]]
        reps = chain.worst_repetitions(q, cap=cap + 1)
        if reps is not None and reps <= cap:
            chains[k] = chain
    wanted = _wanted(poses, target)
    targets = [faces for _, faces in wanted]
    order = sorted(chains)
    moves = [(chains[k].limit, chains[k].limit_values) for k in order]
    bounds = _bounds(moves, targets, len(start), feeder.max_wobbles)  # (for both searches)
    found, proven, _ = _search(moves, start, targets, feeder.max_wobbles, repeat=False, bounds=bounds)
    # From each face a part may start on, alone: the strategies whose worst start face does best.
    starts, singles = _start_faces(start)
    if len(singles):
        worst_found, worst_proven, _ = _search(moves, singles, targets, feeder.max_wobbles, repeat=False,
                                               bounds=bounds)
        worst_note = "" if worst_proven else STOPPED
    else:
        worst_found, worst_proven, worst_note = [None] * len(wanted), False, _not_searched(starts, start)
    memo = {(): StrategyOdds(start=start, steps=())}

    def worst(actions, faces) -> tuple:  # (each start face's settled yield, the least)
        each = singles
        for k in actions:
            each = wobbling.chain_at(wobbling.chosen[k]).limit(each)
        return _worst(each, faces, starts)

    def pick(ties) -> tuple:  # (the fewest steps, then expected wobbles, then the lowest actions)
        ties = [tuple(order[i] for i in t) for t in ties]
        return min(ties, key=lambda a: (len(a), round(wobbling.odds(a, memo).expected_wobbles, 9), a))
    out = []
    for (p, faces), ties, worst_ties in zip(wanted, found, worst_found):
        faces = tuple(faces)

        def settled(actions, faces=faces) -> float:
            return _share(_settle(wobbling, actions, start), faces)
        actions = pick(ties)
        # The planner's own strategy wherever the feeder can perform it and it does as well:
        # one strategy per forced pose (or reached target).
        own = mine.get(p)
        own = tuple(own.actions) if own is not None and own.feasible else None
        if own is not None and settled(own) >= settled(actions) - TOL:
            actions = own
        if actions or p in mine or p is None:  # (a pose that does best as dropped is left out)
            face, least = worst(actions, faces)
            fields = {}
            if worst_ties is not None:
                # The strategy above, or the planner's, wherever it does as well from the worst face.
                found_worst = pick(worst_ties)
                tried = {a: worst(a, faces) for a in (actions, own, found_worst) if a is not None}
                best_worst = next(a for a in tried if tried[a][1] >= tried[found_worst][1] - TOL)
                w_face, w_least = tried[best_worst]
                fields = dict(worst_start_actions=best_worst, worst_start_face=w_face, worst_start_settled=w_least,
                              worst_start_tilts=tuple(wobbling.chosen[k] for k in best_worst),
                              worst_start_proven=worst_proven)
            out.append(BestYield(pose=p, faces=faces, actions=actions, settled=settled(actions),
                                 odds=wobbling.odds(actions, memo), forced=p in mine, proven=proven,
                                 worst_face=face, worst_settled=least, **fields))
    note = "" if proven else STOPPED
    has_target = target is not None and bool(target.faces)
    return BestYields(poses=tuple(out[:len(out) - has_target]), actions=tuple(sorted(chains)), feeder=feeder,
                      note=note, target=out[-1] if has_target else None, starts=tuple(starts.tolist()),
                      worst_note=worst_note)


@dataclass(frozen=True, eq=False)
class CycleStrategy:
    """A strategy whose every step gets the same number of wobbles.

    actions, tilts: the steps' actions and tilts (radians): a candidate tilt of the
                    action's window (``spectrum.tilt_candidates``, among which the plan's
                    rule chose), not only the plan's own.
    yield_:         the probability of ending in the pose after the cycle's wobbles at
                    every step, settled or not.
    settled:        the same steps each repeated until settled (their chains' limits).
    worst_face, worst_yield: of the faces a part may start on (``CycleYields.starts``),
                    the one the cycle leaves in the pose least often (the lowest id of
                    equals), and that probability (None where too many to follow each).
    """

    actions: tuple
    tilts: tuple
    yield_: float
    settled: float
    worst_face: int | None
    worst_yield: float | None


@dataclass(frozen=True, eq=False)
class CycleYield:
    """One pose's best strategies within the cycle.

    pose, faces:    as ``BestYield``'s.
    front:          per number of steps the best strategy with at most that many, where it
                    leaves at least ``FRONT_GAIN`` more of the parts in the pose than the
                    one before (the first: the shortest that beats lying as dropped; the
                    last: the best within ``max_wobbles`` steps).
    planner:        a forced pose (or reached target): the planner's strategy within the
                    cycle at the plan's tilts (None if not forced, or beyond the feeder).
    worst_front:    the same for the worst start face's yield (``CycleStrategy.worst_yield``):
                    per number of steps the strategy that leaves the pose least often from
                    no start face, where it gains ``FRONT_GAIN`` on the one before; empty
                    where that search was not made (``CycleYields.worst_note``).
    worst_proven:   that search finished.
    forced, proven: as ``BestYield``'s.  Every yield is that of the kernels searched
                    (``Wobbling.candidate_chains``: the dynamic model makes them to
                    ``sweep.CHOICE_PSI_TOL``, within 5e-5 of its full kernels' on the parts
                    measured, docs/theory.md).
    """

    pose: int | None
    faces: tuple
    front: tuple
    planner: CycleStrategy | None
    forced: bool
    proven: bool
    worst_front: tuple = ()
    worst_proven: bool = False


@dataclass(frozen=True)
class CycleYields:
    """``BestYields`` for a line that wobbles every step ``wobbles`` times: the same poses
    (a strategy beats lying as dropped, or the planner forces it); ``moves``: how many
    (action, tilt) steps were searched; ``starts``: the faces a part may start on (those of
    the start distribution), whose worst is each strategy's ``worst_yield``;
    ``worst_note``: why the worst start face's search was not made or is not proven ('' if
    it was made and finished)."""

    poses: tuple
    actions: tuple
    moves: int
    wobbles: int
    feeder: Feeder
    note: str = ""
    target: CycleYield | None = None
    starts: tuple = ()
    worst_note: str = ""


#: The worst start face's search follows a distribution per start face: at most this many
#: numbers a sequence (start faces times faces; a 1,280-face sphere resting on every face has
#: 1.6 million: with its search the cycle search took 94 s, without it 1.7 s).
WORST_START_NUMBERS = 250_000

#: Start faces' yields this close to the least are all the worst (the lowest id is named).
WORST_ROUNDOFF = 1e-12

#: A longer strategy joins a pose's front within the cycle only if it leaves at least this
#: much more of the parts in the pose (a step costs a whole step's wobbles).
FRONT_GAIN = 1e-3


def cycle_search(wobbling: Wobbling, spectrum, hierarchy, poses, start: np.ndarray, feeder, forced: dict,
                  target=None) -> CycleYields:
    """The best yields of every pose, and of a declared target, when each step is wobbled
    ``feeder.wobbles_per_step`` times (``search``'s arguments): a line with a fixed cycle.
    Every performable action is a step, at any of its candidate tilts (a tilt may settle
    one start slowly and still leave most parts in the pose within the cycle); repeating
    a step wobbles it twice as long.  Ranking: the largest yield (to TOL), then the fewest
    steps, then the lowest actions, each action's tilts in the order of their distance from
    the plan's tilt; a forced pose keeps the planner's strategy where it does as well."""
    budget = feeder.wobbles_per_step
    performable = _performable(spectrum, feeder)
    if len(performable) > MAX_ACTIONS:
        note = _too_many(performable)
        return CycleYields(poses=(), actions=(), moves=0, wobbles=budget, feeder=feeder, note=note, worst_note=note)
    mine = _mine(forced, target)
    wobbling.choose_tilts(spectrum, hierarchy, performable + [k for s in mine.values() for k in s.actions])
    accuracy = math.radians(feeder.tilt_accuracy_deg)
    steps = []
    for k in performable:
        own = wobbling.chosen[k]
        cands = tilt_candidates(float(spectrum.tilt_lo[k]), float(spectrum.tilt_hi[k]), feeder.max_tilt, accuracy)
        # (One candidate: the plan's rule took the spectrum's tilt, as ``Wobbling.tilts`` does.)
        tilts = sorted(set(cands) | {own}, key=lambda t: (abs(t - own), t)) if len(cands) > 1 else [own]
        steps += [(k, t) for t in tilts]
    # (With the planner's tilts, whichever actions it uses: its strategy is evaluated too.)
    rough = wobbling.candidate_chains({t for _, t in steps} | {wobbling.chosen[k] for s in mine.values()
                                                                for k in s.actions})
    moves = [(lambda d, c=rough[t]: c.after(d, budget), lambda v, c=rough[t]: c.values_after(v, budget))
             for _, t in steps]
    wanted = _wanted(poses, target)
    targets = [faces for _, faces in wanted]
    bounds = _bounds(moves, targets, len(start), feeder.max_wobbles)  # (for both searches)
    _, proven, levels = _search(moves, start, targets, feeder.max_wobbles, repeat=True, keep=1, bounds=bounds)
    # From each face a part may start on, alone: the worst start face's yield (what a
    # replay from every resting face measures).  Its search makes a distribution per face.
    starts, singles = _start_faces(start)
    if not len(singles):  # (then no strategy says its worst start)
        worst_proven, worst_levels, worst_note = False, [], _not_searched(starts, start)
    else:
        _, worst_proven, worst_levels = _search(moves, singles, targets, feeder.max_wobbles, repeat=True, keep=1,
                                                bounds=bounds)
        worst_note = "" if worst_proven else STOPPED

    def made(strategy: tuple, faces: tuple) -> CycleStrategy:  # (on the kernels searched)
        d = settled = np.asarray(start, dtype=np.float64)
        each = singles
        for _, t in strategy:
            d, settled, each = rough[t].after(d, budget), rough[t].limit(settled), rough[t].after(each, budget)
        face, least = _worst(each, faces, starts)
        return CycleStrategy(actions=tuple(k for k, _ in strategy), tilts=tuple(t for _, t in strategy),
                              yield_=_share(d, faces), settled=_share(settled, faces), worst_face=face,
                              worst_yield=least)

    def front_of(levels: list, j: int, faces: tuple, planner, value) -> list:
        """The front of target j in a search's ``levels``, the planner's strategy in place
        of the first entry at least as long that it matches (``value``: the yield ranked)."""
        front: list = []
        for best, first in levels:  # (the best with at most 0, 1, ... steps)
            if first[j] is not None and (not front or best[j] >= front[-1][0] + FRONT_GAIN):
                front.append((best[j], tuple(steps[i] for i in first[j])))
        entries = [made(strategy, faces) for _, strategy in front[1:]]  # (front[0]: as dropped)
        if planner is not None:
            at = next((i for i, e in enumerate(entries) if len(e.actions) >= len(planner.actions)), None)
            if at is not None and value(planner) >= value(entries[at]) - TOL:
                entries[at] = planner
        return entries
    out = []
    for j, (p, faces) in enumerate(wanted):
        faces = tuple(faces)
        own, planner = mine.get(p), None
        if own is not None and own.feasible:
            planner = made(tuple((k, wobbling.chosen[k]) for k in own.actions), faces)
        entries = front_of(levels, j, faces, planner, lambda e: e.yield_)
        worst = front_of(worst_levels, j, faces, planner, lambda e: e.worst_yield)
        if entries or p in mine or p is None:  # (a pose that does best as dropped is left out)
            out.append(CycleYield(pose=p, faces=faces, front=tuple(entries), planner=planner, forced=p in mine,
                                   proven=proven, worst_front=tuple(worst), worst_proven=worst_proven))
    note = "" if proven else STOPPED
    has_target = target is not None and bool(target.faces)
    return CycleYields(poses=tuple(out[:len(out) - has_target]), actions=tuple(performable), moves=len(steps),
                        wobbles=budget, feeder=feeder, note=note, target=out[-1] if has_target else None,
                        starts=tuple(starts.tolist()), worst_note=worst_note)


#: Why an answer is not proven best (``_search`` stopped at its limits).
STOPPED = (f"stopped at the search's limit ({MAX_SEQUENCES:,} sequences or {MAX_NUMBERS:,} numbers): "
           "the best found, not proven best")


def _performable(spectrum, feeder) -> list:
    """The actions (1..m) whose windows the feeder can perform."""
    return [k for k in range(1, len(spectrum.window_lo)) if feeder.can_perform(spectrum.window_lo[k],
                                                                                 spectrum.window_hi[k])]


def _too_many(performable: list) -> str:
    return f"not searched: {len(performable)} performable actions, more than {MAX_ACTIONS}"


def _mine(forced: dict, target) -> dict:
    """{pose: Strategy} the planner forces, and the declared target's (pose None) if reached."""
    mine = dict(forced)
    if target is not None and target.faces and target.strategy is not None:
        mine[None] = target.strategy
    return mine


def _wanted(poses, target) -> list:
    """[(pose, faces)]: every pose, then a declared target's faces (pose None) if any."""
    return list(enumerate(poses.members)) + ([(None, target.faces)] if target is not None and target.faces else [])


def _share(distribution: np.ndarray, faces) -> float:
    """The probability ``distribution`` (n,) gives ``faces``: its sum over them, kept in
    [0, 1] (a sum over every face rounds to 1 + 2e-16)."""
    return min(1.0, max(0.0, float(distribution[list(faces)].sum())))


def _start_faces(start: np.ndarray) -> tuple:
    """(the faces ``start`` puts any mass on, (S, n) a one-face distribution on each): none
    (0, n) where S n is above ``WORST_START_NUMBERS``."""
    starts = np.flatnonzero(np.asarray(start) > 0)
    if len(starts) * len(start) > WORST_START_NUMBERS:
        return starts, np.zeros((0, len(start)))
    singles = np.zeros((len(starts), len(start)))
    singles[np.arange(len(starts)), starts] = 1.0
    return starts, singles


def _not_searched(starts: np.ndarray, start: np.ndarray) -> str:
    """Why the worst start face's search is not made (``_start_faces`` gave no rows)."""
    return (f"not searched: {len(starts)} start faces of {len(start)} faces, more than "
            f"{WORST_START_NUMBERS:,} numbers a sequence")


def _worst(each: np.ndarray, faces, starts: np.ndarray) -> tuple:
    """(face, probability): of the start faces, whose distributions after a strategy are the
    rows of ``each``, the one leaving ``faces`` least often, the lowest id of those within
    ``WORST_ROUNDOFF`` of the least (not one at 1 - 3e-16), and its share; (None, None) for
    no rows."""
    if not len(each):
        return None, None
    per = np.array([_share(row, faces) for row in each])
    return int(starts[np.flatnonzero(per <= per.min() + WORST_ROUNDOFF)[0]]), float(per.min())


def _settle(wobbling: Wobbling, actions: tuple, start: np.ndarray) -> np.ndarray:
    """The distribution after ``actions``, each step settled (its chain's limit)."""
    d = start
    for k in actions:
        d = wobbling.chain_at(wobbling.chosen[k]).limit(d)
    return d


def _bounds(moves: list, targets: list, n: int, max_steps: int) -> list:
    """bounds[r]: (n, targets) the best yield from each face with r steps left, the next move
    chosen knowing the face: no fixed sequence beats it (from any start: nor the least over
    several starts the least of their bounds).  They depend on the moves, not the starts."""
    goal = np.zeros((n, len(targets)))
    for j, faces in enumerate(targets):
        goal[list(faces), j] = 1.0
    bounds = [goal]
    for _ in range(max_steps):
        best = bounds[-1].copy()
        for _, backward in moves:
            np.maximum(best, backward(bounds[-1]), out=best)
        bounds.append(best)
    return bounds


def _search(moves: list, starts: np.ndarray, targets: list, max_steps: int, repeat: bool, keep: int = TIES,
            bounds: list | None = None) -> tuple:
    """(per target, the equally best sequences of move indices (at most ``keep``, in the order
    fewest steps, then lowest indices); whether the search finished; per number of steps d
    searched, (per target the best yield with at most d steps, its first sequence)) over
    sequences of at most ``max_steps`` of ``moves`` ([(forward, backward)]: a step's map of distributions
    (m, n) and of values (n, targets)), from ``starts`` (S, n): a sequence's yield is the
    least over its S starts (S = 1: the start distribution's yield; the rows of the start
    faces: the worst start face's).  ``repeat``: whether a move may follow itself (not a
    settled step, whose limit is idempotent); ``keep``: the ties kept per target (1 where
    nothing but the yield tells them apart: sequences of one length that leave the same
    distributions are then one, the first kept).  At most ``MAX_SEQUENCES`` sequences are
    made, and ``MAX_NUMBERS`` numbers in their distributions (S n a sequence).  ``bounds``:
    ``_bounds`` of the same moves and targets, if made already (a second search of them)."""
    starts = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    n_starts, n = starts.shape
    bounds = _bounds(moves, targets, n, max_steps) if bounds is None else bounds
    goal = bounds[0]

    def least(dists: np.ndarray, values: np.ndarray) -> np.ndarray:
        """(m, targets): per sequence the least over its starts of their expected values."""
        m = len(dists)
        return (dists.reshape(m * n_starts, n) @ values).reshape(m, n_starts, -1).min(axis=1)
    best = np.full(len(targets), -1.0)
    ties: list = [[] for _ in targets]
    seqs, dists = [()], starts[None, :, :]
    looked, levels = 0, []
    for depth in range(max_steps + 1):
        if not seqs:
            break
        _record(seqs, least(dists, goal), best, ties, keep)
        # (Exact for at most ``depth`` steps: a sequence cut before could not beat the best
        # of fewer steps with any continuation.)
        levels.append((best.copy(), [t[0] if t else None for t in ties]))
        if depth == max_steps:
            break
        left = max_steps - depth
        # (The best has grown since these were kept: those none of whose continuations can
        # do better go now.)
        hope = _open(least(dists, bounds[left]), best, ties, keep)
        seqs, dists = [s for s, k in zip(seqs, hope) if k], dists[hope]
        children = []
        for i, (forward, _) in enumerate(moves):
            rows = [r for r, s in enumerate(seqs) if repeat or not s or s[-1] != i]
            looked += len(rows)
            if looked > MAX_SEQUENCES or looked * n_starts * n > MAX_NUMBERS:
                return ties, False, levels
            if not rows:
                continue
            after = forward(dists[rows].reshape(len(rows) * n_starts, n)).reshape(len(rows), n_starts, n)
            hopeful = _open(least(after, bounds[left - 1]), best, ties, keep)
            children += [(seqs[r] + (i,), after[j]) for j, r in enumerate(rows) if hopeful[j]]
        children.sort(key=lambda c: c[0])  # (fewest steps, then lowest indices: the ties' order)
        seqs = [c[0] for c in children]
        dists = np.array([c[1] for c in children]).reshape(len(children), n_starts, n)
        if keep == 1 and len(seqs) > 1:  # (the same distributions have the same continuations)
            # The first of each distinct row (to 1e-12; + 0.0: -0 is 0), by its bytes: np.unique
            # along rows sorts them as records, which took 85 % of a 258-face part's search.
            flat = np.round(dists.reshape(len(seqs), -1), 12) + 0.0
            first, seen = [], set()
            for i, row in enumerate(flat):
                key = row.tobytes()
                if key not in seen:
                    seen.add(key)
                    first.append(i)
            seqs, dists = [seqs[i] for i in first], dists[first]
    return ties, True, levels


def _record(seqs: list, y: np.ndarray, best: np.ndarray, ties: list, keep: int) -> None:
    """Take the yields ``y`` (len(seqs), targets) of one level's sequences (in order) into
    each target's best and ties: a level's largest yield beyond the best found starts the
    ties afresh, and the sequences within TOL of the best join them while there is room."""
    for j in range(y.shape[1]):
        col = y[:, j]
        top = col.max()
        if top > best[j] + TOL:
            best[j], ties[j] = top, []
        if len(ties[j]) < keep and top >= best[j] - TOL:
            ties[j] += [seqs[i] for i in np.flatnonzero(col >= best[j] - TOL)[:keep - len(ties[j])]]


def _open(bound: np.ndarray, best: np.ndarray, ties: list, keep: int) -> np.ndarray:
    """Per sequence (the rows of ``bound``, (m, targets): the most its continuations can
    reach), whether it may still beat some target's best found, or tie it while that
    target's ties are not all kept."""
    room = np.array([len(t) < keep for t in ties])
    return ((bound > best + TOL) | ((bound >= best - TOL) & room)).any(axis=1)


#: Why a quasi-static plan gets no best yields (``best_yields``).
QUASI_STATIC_NOTE = ("only with --model dynamic (in MuJoCo the quasi-static models' best yields failed, the "
                     "falls' momentum carrying the part on, and the dynamic model's held: validation/README.md)")


def best_yields(plan, any_model: bool = False) -> BestYields | None:
    """The best yield of every pose of a ``PartPlan`` (``search``), from its own wobbles where
    they are kept (None for a plan without probabilities; a note of why for a kernel that
    cannot be made).  Only the dynamic model's plans are searched unless ``any_model``: the quasi-static models' best yields are exact in
    their model, but the strategies that maximise them count on steps whose falls carry a
    real part on (``QUASI_STATIC_NOTE``)."""
    if plan.probabilities is None:
        return None
    if plan.wobbles is None and not any_model:
        return BestYields(poses=(), actions=(), feeder=plan.feeder, note=QUASI_STATIC_NOTE, worst_note=QUASI_STATIC_NOTE)
    hierarchy = plan.hierarchy if plan.wobbles is None else plan.wobbles
    try:
        return search(plan_wobbles(plan), plan.spectrum, hierarchy, plan.poses, plan.probabilities.start,
                      plan.feeder, dict(plan.poses.orientable), plan.target)
    except GeometryError as exc:  # a kernel at an action no strategy used: the part's document stands
        return BestYields(poses=(), actions=(), feeder=plan.feeder, note=f"not searched: {exc}",
                          worst_note=f"not searched: {exc}")


def cycle_yields(plan, any_model: bool = False) -> CycleYields | None:
    """The best yields of every pose of a ``PartPlan`` within its feeder's
    ``wobbles_per_step`` (``cycle_search``): None where ``best_yields`` makes no search (no
    probabilities; a quasi-static plan unless ``any_model``), a note of why for a kernel that
    cannot be made."""
    if plan.probabilities is None or (plan.wobbles is None and not any_model):
        return None
    hierarchy = plan.hierarchy if plan.wobbles is None else plan.wobbles
    try:
        return cycle_search(plan_wobbles(plan), plan.spectrum, hierarchy, plan.poses, plan.probabilities.start,
                             plan.feeder, dict(plan.poses.orientable), plan.target)
    except GeometryError as exc:
        return CycleYields(poses=(), actions=(), moves=0, wobbles=plan.feeder.wobbles_per_step, feeder=plan.feeder,
                            note=f"not searched: {exc}", worst_note=f"not searched: {exc}")

