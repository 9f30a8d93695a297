"""How often and how long: a part's drop distribution, the tilt of each step, and per
strategy the wobbles each step needs, the distribution after it, the yield and the cycle
time (docs/theory.md, "Probabilities").

Parts arrive with the drop distribution (``drop``; a pose's is the sum over its faces), or,
for given initial faces, with the
drop distribution conditioned on them (uniform over them if none can be dropped onto).  A
step at action k repeats the wobble at its tilt theta_k (``wobble.kernel``) N_q times: the
fewest wobbles after which the part has settled (``markov``) with probability >= q, the
feeder's ``settle_probability``; at least one, a step being there for the faces it moves.
theta_k is chosen by ``spectrum.choose_tilt`` (the one rule), with the cost "faces the step
should move the part off where the chain can get stuck at that tilt, then the wobbles the
slowest start face needs to settle (counted up to one past the feeder's ``max_repetitions``),
then its expected wobbles", so one tilt per action serves every strategy.  A strategy's
yield is the probability that the part ends on its faces; its cycle time is its total
repetitions times the feeder's ``wobble_s``.

The dynamic model's kernel (``DynamicWobbling``, ``sweep.wobble_kernels``) follows the
part's falls; everything downstream is shared.  Also checked here: the kernel's moves
against the planner's graphs (``KernelCheck``).  Probabilities are (n,) arrays over face
ids; radians inside; the document's fields (degrees) are ``probability_fields``'.
"""
from __future__ import annotations

import copy
import math
import weakref
from dataclasses import dataclass, replace

import numpy as np
from . import markov
from .angles import Transitions
from .classes import ClassHierarchy
from .cover import from_bits, to_bits
from .digraph import strong_components, unique_keys
from .drop import Drop, drop
from .dynamics import RigidPart, rigid_part
from .feeder import Feeder
from .frozen import ReadOnlyArrays
from .hull import Faces
from .spectrum import Spectrum, choose_tilt, tilt_candidates, with_tilts
from .sweep import CHOICE_PSI_TOL, KERNEL_PSI_TOL, ROLLS_AWAY, Samples, sample_wobbles, wobble_kernels
from .wobble import DENSE_KERNEL, kernel_from, kernel_of, moves_at, stable_block, tilted_landing, tips
from .wobbles import WobbleGraphs


@dataclass(frozen=True, eq=False)
class StepOdds(ReadOnlyArrays):
    """One step of a strategy: the wobble at ``action`` repeated ``repetitions`` times at
    ``tilt`` (radians); ``expected_wobbles`` until the part settles; ``distribution`` (n,)
    the faces after the step."""

    action: int
    tilt: float
    repetitions: int | None
    expected_wobbles: float
    distribution: np.ndarray


@dataclass(frozen=True, eq=False)
class StrategyOdds(ReadOnlyArrays):
    """A strategy performed on the arriving parts: ``start`` (n,) and its steps."""

    start: np.ndarray
    steps: tuple

    @property
    def final(self) -> np.ndarray:
        return self.steps[-1].distribution if self.steps else self.start

    @property
    def repetitions(self) -> int | None:
        reps = [s.repetitions for s in self.steps]
        return None if None in reps else sum(reps)

    @property
    def expected_wobbles(self) -> float:
        return float(sum(s.expected_wobbles for s in self.steps))

    def yield_on(self, faces) -> float:
        """The probability that the part ends on one of ``faces``."""
        return float(self.final[list(faces)].sum())


@dataclass(frozen=True)
class KernelCheck:
    """The wobble kernel against the planner's graphs.  Action 0 is the flat table's
    settling from the unstable faces.

    outside_graph: ((action, face, to), ...): the physics moves the part from face to a
                   face the planner's graph G_action does not reach from it (a pivot about
                   a vertex, which the planner's edge rotations leave out).
    differs:       ((action, face, graph faces, physics faces), ...): where the faces one
                   action leaves the part on differ: the planner's forward projection
                   (then settling) from the face, and the recurrent faces the kernel's chain
                   reaches from it (for action 0, the face the flow rolls to).
    """

    outside_graph: tuple
    differs: tuple


@dataclass(frozen=True, eq=False)
class PartProbabilities(ReadOnlyArrays):
    """drop:       the drop model's result (``drop.Drop``).
    start:        (n,) the distribution parts arrive with.
    tilts:        ((action, tilt in radians), ...) chosen for the actions the strategies use.
    strategies:   ((actions, StrategyOdds), ...) per reported strategy.
    check:        the kernel against the planner's graphs.
    notes:        what the plan's warnings should say of the odds.
    wobble_model: the kernel's model: "quasi-static" (``wobble.py``) or "dynamic" (``sweep.py``).
    """

    drop: Drop
    start: np.ndarray
    tilts: tuple
    strategies: tuple
    check: KernelCheck
    notes: tuple = ()
    wobble_model: str = "quasi-static"

    def odds(self, actions) -> StrategyOdds:
        return dict(self.strategies)[tuple(actions)]


class Wobbling:
    """The wobbles of one part, in the order analyze_part needs them: ``tilts`` chooses the
    tilt of every action the strategies use (the margins are then those of these tilts),
    ``probabilities`` gives the odds of any strategies (the margins' robust alternatives
    too).  Not part of the plan: it keeps the kernels it has computed."""

    def __init__(self, faces: Faces, transitions: Transitions, com: np.ndarray, feeder: Feeder):
        self._setup(faces, transitions, com, feeder)
        self.tips = tips(faces, com, self.stable)
        self.landing = tilted_landing(self.settle)
        # self.made: tilt -> (Moves, kernel, its chain among the stable faces); a dense
        # kernel is made when first asked for (``kernel``): the odds need only its chain.

    def _setup(self, faces: Faces, transitions: Transitions, com: np.ndarray, feeder: Feeder) -> None:
        """What either model's wobbles start from: the drop model and no kernel yet."""
        self.transitions, self.feeder = transitions, feeder
        self.stable = np.asarray(transitions.stable)
        self.drop, _ = drop(faces, com, self.stable)
        self.settle = self.drop.settles_on
        self.made: dict = {}  # tilt -> (the model's moves, kernel, its chain among the stable faces)
        self.chosen: dict = {}  # action -> tilt
        self._memos: dict = {}  # start distribution's bytes -> expected_wobbles' odds memo

    #: Whether a tilt that settles within the feeder's ``max_repetitions`` is as good as a
    #: faster one (the spectrum's tilt then decides): the dynamic model's, whose window
    #: ends are less sure than the quasi-static models' (``tilts``).
    fast_enough = False

    def for_feeder(self, feeder: Feeder) -> "Wobbling":
        """The same part's wobbles for another feeder (advice.py plans a part again with
        one limit changed): the drop model, the tips and every kernel computed so far
        shared, since none depends on the feeder; the tilts chosen afresh."""
        other = copy.copy(self)
        other.feeder, other.chosen, other._memos = feeder, {}, {}
        return other

    def _make(self, tilts) -> None:
        new = sorted(set(tilts) - set(self.made))
        for tilt, m in zip(new, moves_at(self.tips, new, self.landing)):
            if len(self.stable) <= DENSE_KERNEL:
                self.made[tilt] = (m, None, markov.Chain(None, self.stable, stable_block(m, self.stable)))
            else:
                p = kernel_of(m, self.stable, self.settle)
                self.made[tilt] = (m, p, markov.Chain(p, self.stable))

    def candidate_chains(self, tilts) -> dict:
        """{tilt: chain} at the candidate tilts ``_choose`` weighs: the kernels' own."""
        return self.chains_at(tilts)

    def kernel(self, tilt: float):
        """The kernel at ``tilt`` (one already made: ``_make``), dense or CSR."""
        m, p, chain = self.made[tilt]
        if p is None:
            p = kernel_of(m, self.stable, self.settle)
            self.made[tilt] = (m, p, chain)
        return p

    def chain_at(self, tilt: float) -> markov.Chain:
        """The chain among the stable faces of the wobble at ``tilt`` (made if not yet)."""
        return self.chains_at([tilt])[tilt]

    def chains_at(self, tilts) -> dict:
        """{tilt: chain} at ``tilts``, those not made yet made in one pass (the dynamic
        model's sweep then refines their directions together)."""
        self._make(tilts)
        return {t: self.made[t][2] for t in tilts}

    def choose_tilts(self, spectrum: Spectrum, hierarchy, actions) -> dict:
        """{action: tilt} for ``actions``, by ``tilts``' rule (one tilt per action, whoever
        asks first)."""
        self._choose(spectrum, hierarchy, sorted(set(actions) - set(self.chosen)))
        return {k: self.chosen[k] for k in actions}

    def odds(self, actions, memo: dict) -> StrategyOdds:
        """The odds of ``actions`` at the tilts chosen for them (``choose_tilts``), from
        ``memo[()]``'s start (memo: prefix -> odds, shared between calls)."""
        return self._odds(tuple(actions), self.chosen, memo)

    def tilts(self, spectrum: Spectrum, hierarchy, strategies) -> Spectrum:
        """The spectrum with the tilt of every action the ``strategies`` use chosen by
        ``spectrum.choose_tilt`` inside the interval the tilt rule works in
        (``tilt_lo``/``tilt_hi``: the robust window, or the window), ties going to the
        spectrum's own tilt (the middle; the dynamic model's largest hazard margin), which
        also stands where the tilt accuracy leaves a single candidate.  ``hierarchy``: the
        ``ClassHierarchy``, or the dynamic model's ``WobbleGraphs``."""
        used = sorted({k for s in strategies for k in s.actions})
        # (The dynamic search's ranking may have chosen some already: one tilt per action.)
        return with_tilts(spectrum, self.choose_tilts(spectrum, hierarchy, used))

    def _choose(self, spectrum: Spectrum, hierarchy, used: list) -> None:
        """``tilts``' choice for the actions ``used``, into ``self.chosen``."""
        if not used:
            return
        feeder, stable, q = self.feeder, self.stable, self.feeder.settle_probability
        accuracy = math.radians(feeder.tilt_accuracy_deg)
        span = {k: (float(spectrum.tilt_lo[k]), float(spectrum.tilt_hi[k])) for k in used}
        candidates = {k: tilt_candidates(*span[k], feeder.max_tilt, accuracy) for k in used}
        # Every candidate tilt of every used action in one pass of the chains.
        chains_at = self.candidate_chains({c for k in used for c in candidates[k]})
        for k in used:
            if len(candidates[k]) == 1:  # (no room for a choice: no cost to weigh)
                self.chosen[k] = float(spectrum.tilt[k])
                continue
            moving = stable & ~(hierarchy.recurrent_at(k) & hierarchy.resting)

            # The cost: first the faces the step should move the part off but where, at this
            # tilt, it can get stuck (recurrent in the chain); then the slowest start's
            # wobbles to settle, counted up to one past the feeder's limit (beyond, every
            # tilt is slow to settle), then its expected wobbles (to 1e-9: equal costs must
            # tie, not go by roundoff).  Each of those decides only between the tilts tied on
            # the ones before (the wobbles take the chain's products, the expected wobbles a
            # solve), so only those get it.  With ``fast_enough`` every tilt that settles
            # within the feeder's limit costs the same: among those the margin decides.
            chains = {t: chains_at[t] for t in candidates[k]}
            stuck = {t: int((c.recurrent_states() & moving).sum()) for t, c in chains.items()}
            fewest = min(stuck.values())
            counts = {t: (stuck[t], c.worst_repetitions(q, cap=feeder.max_repetitions + 1) if stuck[t] == fewest else 0)
                      for t, c in chains.items()}
            if self.fast_enough:
                counts = {t: (c[0], 0) if c[1] is not None and c[1] <= feeder.max_repetitions else c
                          for t, c in counts.items()}
            least = min(counts.values())
            tied = sum(c == least for c in counts.values()) > 1
            weigh = tied and not (self.fast_enough and least[1] == 0)

            def cost(tilt):
                if weigh and counts[tilt] == least:
                    return counts[tilt] + (round(chains[tilt].worst_expected(), 9),)
                return counts[tilt] + (0.0,)  # (not the least: the later parts cannot decide)
            self.chosen[k] = choose_tilt(*span[k], feeder.max_tilt, accuracy, cost, prefer=float(spectrum.tilt[k]))

    def expected_wobbles(self, spectrum: Spectrum, hierarchy, actions, initial) -> float:
        """The expected wobbles of the strategy ``actions`` for parts arriving on ``initial``
        (face ids, or None for the drop distribution), each action at the tilt ``tilts``
        chooses for it (one per action, whatever strategy uses it): what the dynamic
        planner weighs between equally short strategies (beliefs.py)."""
        actions = tuple(actions)
        self.choose_tilts(spectrum, hierarchy, actions)
        start = _start(self.drop.probability, self.settle, initial)
        memo = self._memos.setdefault(start.tobytes(), {(): StrategyOdds(start=start, steps=())})
        return self._odds(actions, self.chosen, memo).expected_wobbles

    def _odds(self, actions: tuple, tilt_of: dict, memo: dict) -> StrategyOdds:
        """The odds of ``actions``, each at ``tilt_of[k]``, from ``memo[()]``'s start (memo:
        prefix -> odds, filled on the way)."""
        if actions not in memo:
            before = self._odds(actions[:-1], tilt_of, memo)
            k = actions[-1]
            self._make([tilt_of[k]])
            chain = self.made[tilt_of[k]][2]
            s = chain.settling(before.final, self.feeder.settle_probability, at_least=1)
            if s.repetitions is None:
                # Never settled in practice: the distribution after LIMIT wobbles.
                reps, after = None, markov.after(self.kernel(tilt_of[k]), before.final, markov.LIMIT)
            else:
                reps, after = max(1, s.repetitions), s.after
            step = StepOdds(action=k, tilt=tilt_of[k], repetitions=reps, expected_wobbles=s.expected,
                            distribution=after)
            memo[actions] = StrategyOdds(start=before.start, steps=before.steps + (step,))
        return memo[actions]

    def probabilities(self, spectrum: Spectrum, hierarchy: ClassHierarchy, strategies, initial) -> PartProbabilities:
        """The odds of ``strategies`` for parts arriving on ``initial`` (face ids, or None
        for the drop distribution), each step at its action's tilt in ``spectrum``."""
        tilt_of = {k: float(spectrum.tilt[k]) for s in strategies for k in s.actions}
        self._make(tilt_of.values())
        start = _start(self.drop.probability, self.settle, initial)
        memo: dict = {(): StrategyOdds(start=start, steps=())}
        per = {tuple(s.actions): self._odds(tuple(s.actions), tilt_of, memo) for s in strategies}
        check = self._kernel_check(hierarchy, spectrum)
        return PartProbabilities(drop=self.drop, start=start, tilts=tuple(sorted(self.chosen.items())),
                                 strategies=tuple(per.items()), check=check)

    def _kernel_check(self, hierarchy: ClassHierarchy, spectrum: Spectrum) -> KernelCheck:
        return kernel_check(hierarchy, self.transitions, spectrum.level_of, self.stable, self.settle,
                            {k: self.made[t] for k, t in self.chosen.items()})


class DynamicWobbling(Wobbling):
    """The dynamic model's wobbles (docs/theory.md, "The dynamic model's kernel"): the
    kernel at a tilt is ``sweep.wobble_kernels``' (every downhill direction's wobble, falls
    and impacts included), the drop distribution the quasi-static one, the tilts chosen as
    the quasi-static ones are (``tilts``), ties going to the dynamic spectrum's (the
    largest margin against its windows' ends and hazards).  A part that rolls away stops
    on a resting face it rolled over, each equally likely, or, having rolled over none,
    lands as if dropped afresh (the drop distribution): the planner's graphs let it end on
    any resting face."""

    fast_enough = True

    def __init__(self, faces: Faces, transitions: Transitions, com: np.ndarray, feeder: Feeder,
                 part: RigidPart, samples: Samples):
        self._setup(faces, transitions, com, feeder)
        self.part, self.samples = part, samples
        # self.made: tilt -> ((faces, share) rolling away, kernel, its chain); self.rough:
        # the same at the candidate tilts, coarser (``candidate_chains``).  A kernel depends
        # on its tilt alone, not on the tilts made with it (``sweep.wobble_kernels``).
        self.rough: dict = {}

    def _make(self, tilts) -> None:
        self.made.update(self._kernels(sorted(set(tilts) - set(self.made)), KERNEL_PSI_TOL))

    def candidate_chains(self, tilts) -> dict:
        """{tilt: chain} at the candidate tilts ``_choose`` weighs, from kernels whose
        boundaries are narrowed to ``sweep.CHOICE_PSI_TOL`` only (about a quarter of the
        cost; the chosen tilt's kernel is then made in full)."""
        self.rough.update(self._kernels(sorted(set(tilts) - set(self.rough)), CHOICE_PSI_TOL))
        return {t: self.rough[t][2] for t in tilts}

    def _kernels(self, new: list, tol: float) -> dict:
        """{tilt: ((faces, share) rolling away, kernel, its chain)} at the tilts ``new``."""
        out: dict = {}
        landing = _start(self.drop.probability, self.settle, None)
        lands = np.flatnonzero(landing > 0)
        for tilt, (src, to, p, rolled) in zip(new, wobble_kernels(self.part, self.samples, new, tol)):
            away = to == ROLLS_AWAY
            rows = np.concatenate([src[~away], np.repeat(src[away], len(lands))])
            cols = np.concatenate([to[~away], np.tile(lands, int(away.sum()))])
            vals = np.concatenate([p[~away], (p[away][:, None] * landing[lands]).ravel()])
            kern = kernel_from(rows, cols, vals, self.settle)
            share = np.bincount(src, rolled, len(self.stable))
            faces = np.flatnonzero(share > 0)
            out[tilt] = ((faces, share[faces]), kern, markov.Chain(kern, self.stable))
        return out

    def probabilities(self, spectrum: Spectrum, hierarchy, strategies, initial) -> PartProbabilities:
        self.chosen = {k: float(spectrum.tilt[k]) for s in strategies for k in s.actions}
        out = super().probabilities(spectrum, hierarchy, strategies, initial)
        notes = []
        for k, tilt in sorted(self.chosen.items()):
            faces, p = self.made[tilt][0]
            if len(faces):
                which = f"face {faces[0]}" if len(faces) == 1 else f"{len(faces)} faces" if len(faces) > 6 \
                    else f"faces {', '.join(map(str, faces.tolist()))}"
                notes.append(f"at {math.degrees(tilt):.2f}° (action {k}) a wobble may roll the part away from "
                             f"{which} (up to {100 * p.max():.3g} % of wobbles from one); the odds take it to "
                             f"stop on a face it rolled over")
        return replace(out, notes=tuple(notes), wobble_model="dynamic")

    def _kernel_check(self, hierarchy, spectrum: Spectrum) -> KernelCheck:
        """The kernel at each used action's tilt against the action's graph: every move
        with positive probability an edge of it (``outside_graph``; rolling away lets the
        part end on any resting face), and per resting face the recurrent faces the chain
        reaches against F_k({face}) (``differs``: the graph also holds transitions that only
        a measure-zero set of directions makes)."""
        graphs: WobbleGraphs = hierarchy
        outside, differs = [], []
        for k, tilt in sorted(self.chosen.items()):
            _, _, chain = self.made[tilt]
            allowed = set(graphs.edges[k])
            sub = chain.idx
            for a, b in zip(sub[chain.rows].tolist(), sub[chain.cols].tolist()):
                if a != b and (a, b) not in allowed and (a, ROLLS_AWAY) not in allowed:
                    outside.append((k, a, b))
            physics = _absorbing(chain)
            for f in sub.tolist():
                if graphs.single[k][f] != physics[f]:
                    differs.append((k, f, tuple(from_bits(graphs.single[k][f])), tuple(from_bits(physics[f]))))
        return KernelCheck(outside_graph=tuple(sorted(set(outside))), differs=tuple(differs))


def _start(dropped: np.ndarray, settle: np.ndarray, initial) -> np.ndarray:
    """The distribution parts arrive with, over the faces they can rest on."""
    n = len(dropped)
    if initial is None:
        p = dropped.copy()
    else:
        mask = np.zeros(n, dtype=bool)
        mask[list(initial)] = True
        p = np.where(mask, dropped, 0.0)
        if p.sum() <= 0:
            p = mask.astype(float)
    p = np.bincount(settle, p, n)
    return p / p.sum()


def kernel_check(hierarchy: ClassHierarchy, transitions: Transitions, level_of: np.ndarray, stable: np.ndarray,
                 settle: np.ndarray, wobbles: dict) -> KernelCheck:
    """Compare the physics with the planner's graphs: the flat settling (action 0), and for
    each used action ({action: (Moves at its tilt, kernel, its ``markov.Chain`` among the
    stable faces)}) every tip the kernel makes and
    where it lands.  The planner's one-action outcome from a face is S & F_k({face}), the
    resting faces of the recurrent classes of G_k it reaches (docs/theory.md, (B))."""
    n = hierarchy.n
    stable = np.asarray(stable)
    # Every set compared here is one of resting or stable faces (where the kernel's moves
    # end, the planner's outcomes): the reachable sets are kept as bitsets of those faces
    # only, bit i standing for face keep[i] (a part with many faces has few resting ones).
    keep = np.flatnonzero(stable | hierarchy.resting)
    keep_l = keep.tolist()
    rank = np.full(n, -1, dtype=np.int64)
    rank[keep] = np.arange(len(keep))
    rank_l = rank.tolist()
    faces = lambda bits: tuple(keep_l[i] for i in from_bits(bits))
    resting = to_bits(rank[hierarchy.resting])
    src, dst, lv = transitions.src, transitions.dst, np.asarray(level_of)
    outside, differs = [], []
    flat = _reach_bits(n, src[lv == 0], dst[lv == 0], keep)
    unstable = np.flatnonzero(~stable).tolist()
    faces_of: dict = {}  # bitset -> its faces (the unstable faces reach few distinct sets)
    for f, to in zip(unstable, np.asarray(settle)[unstable].tolist()):
        graph = flat[f] & resting
        if not flat[f] >> rank_l[to] & 1:
            outside.append((0, f, to))
        if graph != 1 << rank_l[to]:
            if graph not in faces_of:
                faces_of[graph] = faces(graph)
            differs.append((0, f, faces_of[graph], (to,)))
    # The level of each move's first tip (src, tip), looked up among the transitions
    # (src, dst), each ordered pair once.
    key = src.astype(np.int64) * n + dst
    by_key = np.argsort(key)
    for k, (m, _, chain) in sorted(wobbles.items()):
        reach = _reach_bits(n, src[lv <= k], dst[lv <= k], keep)
        first = lv[by_key[np.searchsorted(key[by_key], m.src.astype(np.int64) * n + m.tip)]]
        for a, d, g, in_graph in zip(m.src.tolist(), m.tip.tolist(), rank[m.face].tolist(), (first <= k).tolist()):
            # Back where it started (a wobble that did not move it), or the first tip an
            # edge of G_k and the rest a path of G_k.
            if g != rank_l[a] and (not in_graph or not reach[d] >> g & 1):
                outside.append((k, a, keep_l[g]))
        physics = _absorbing(chain, rank)
        kept = to_bits(rank[hierarchy.recurrent_at(k) & hierarchy.resting])
        for f in np.flatnonzero(stable).tolist():
            graph = reach[f] & kept
            if graph != physics[f]:
                differs.append((k, f, faces(graph), faces(physics[f])))
    return KernelCheck(outside_graph=tuple(sorted(set(outside))), differs=tuple(differs))


def _reach_bits(n: int, src: np.ndarray, dst: np.ndarray, keep=None) -> list:
    """Per face the bitset of the faces reachable from it along the edges src -> dst; with
    ``keep`` (ascending face ids), of those faces only, bit i standing for face keep[i]."""
    n_comp, label = strong_components(n, src, dst)
    own = [0] * n_comp
    at = label.tolist()
    if keep is None:
        for v, c in enumerate(at):
            own[c] |= 1 << v
    else:
        for i, v in enumerate(np.asarray(keep).tolist()):
            own[at[v]] |= 1 << i
    return _closure(label, own, src, dst)


def _closure(label: np.ndarray, own: list, src, dst) -> list:
    """Per vertex the OR of ``own`` over the components reachable from its component
    (the condensation of the edges src -> dst is a DAG, its edges found with numpy;
    each component done once its successors are)."""
    n_comp = len(own)
    a, b = np.asarray(label)[src].astype(np.int64), np.asarray(label)[dst].astype(np.int64)
    key = unique_keys(a[a != b] * n_comp + b[a != b])
    ptr = np.searchsorted(key // n_comp, np.arange(n_comp + 1)).tolist()
    succ = (key % n_comp).tolist()
    label = np.asarray(label).tolist()
    if not len(key) or bool(np.all(key % n_comp < key // n_comp)):
        # Every component's successors numbered before it (scipy numbers the strong
        # components in the order its search completes them, which is this order): one
        # pass in that order, over the components that have successors.
        done = own.copy()
        for c in unique_keys(key // n_comp).tolist():
            acc = done[c]
            for y in succ[ptr[c]:ptr[c + 1]]:
                acc |= done[y]
            done[c] = acc
        return [done[c] for c in label]
    done = [None] * n_comp
    for c in range(n_comp):
        stack = [c]
        while stack:
            x = stack[-1]
            if done[x] is not None:
                stack.pop()
                continue
            out = succ[ptr[x]:ptr[x + 1]]
            pending = [y for y in out if done[y] is None]
            if pending:
                stack.extend(pending)
                continue
            acc = own[x]
            for y in out:
                acc |= done[y]
            done[x] = acc
            stack.pop()
    return [done[c] for c in label]


def _absorbing(chain: markov.Chain, rank=None) -> dict:
    """{face: bitset of the recurrent faces of the chain reachable from it} over its states;
    with ``rank`` ((n,) ints), face f standing for bit rank[f]."""
    idx, label = chain.idx.tolist(), chain.label
    bit = idx if rank is None else np.asarray(rank)[chain.idx].tolist()
    own = [0] * (label.max() + 1 if len(label) else 0)
    for v, (c, r) in enumerate(zip(label.tolist(), chain.rec.tolist())):
        if r:
            own[c] |= 1 << bit[v]
    bits = _closure(label, own, chain.rows, chain.cols)
    return dict(zip(idx, bits))


#: Each plan's wobbles (kernels by tilt), kept while the plan lives: for planning it again
#: (``Wobbling.for_feeder``) and for its kernels at other tilts (``wobble_kernel``); not part
#: of the plan, whose fields are its results.  Filled by ``analyze.analyze_part``.
WOBBLINGS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


# ----------------------------------------------------------------------------- Python API
def drop_distribution(plan) -> np.ndarray:
    """(n,) the quasi-static drop distribution over a ``PartPlan``'s face ids (exact)."""
    if plan.probabilities is not None:
        return plan.probabilities.drop.probability
    return drop(plan.faces, plan.com, plan.transitions.stable)[0].probability


def wobble_kernel(plan, tilt_deg: float) -> np.ndarray:
    """The n x n row-stochastic wobble kernel of a ``PartPlan`` at ``tilt_deg`` degrees:
    row i is the distribution of the face the part rests on after one wobble from face i:
    the plan's model's wobble (``physical`` and ``paper``: the quasi-static one,
    ``wobble.tilted_landing``; ``dynamic``: ``DynamicWobbling``'s, falls included).
    ValueError for a tilt outside [0, 90] degrees."""
    if not 0.0 <= float(tilt_deg) <= 90.0:
        raise ValueError(f"the tilt must be between 0 and 90 degrees, got {tilt_deg!r}")
    k = kernel_at(plan, math.radians(tilt_deg))
    return k if isinstance(k, np.ndarray) else k.toarray()


def kernel_at(plan, tilt: float):
    """``wobble_kernel`` at ``tilt`` radians as the plan keeps it (dense, or CSR for a large
    part), from the plan's own wobbles where they are kept."""
    wobbling = plan_wobbles(plan)
    wobbling._make([tilt])
    return wobbling.kernel(tilt)


def plan_wobbles(plan) -> Wobbling:
    """The plan's own wobbles (``WOBBLINGS``), made afresh and kept if it has none."""
    wobbling = WOBBLINGS.get(plan)
    if wobbling is None:
        wobbling = WOBBLINGS[plan] = plan_wobbling(plan)
    return wobbling


def plan_wobbling(plan) -> Wobbling:
    """A plan's wobbles made afresh, for its own feeder (a plan without probabilities, or
    unpickled)."""
    if plan.params.model != "dynamic":
        return Wobbling(plan.faces, plan.transitions, plan.com, plan.feeder)
    part = rigid_part(plan.faces, plan.com, plan.gyration, plan.params.restitution, plan.params.stable_tol)
    return DynamicWobbling(plan.faces, plan.transitions, plan.com, plan.feeder, part,
                           sample_wobbles(part, np.flatnonzero(plan.transitions.stable)))


def replay_odds(plan, tilts, outcome, wobbles, starts=None) -> float:
    """The plan's own odds of a replay (``analyzer simulate``): the probability that its
    model's kernels leave a part on one of ``outcome`` after ``wobbles`` wobbles (a count,
    or one count per tilt) at each of ``tilts`` (radians) in turn, averaged over the start
    faces ``starts`` (None: parts arriving with the plan's start distribution, as random
    drops do)."""
    n = plan.faces.n
    if starts is None:
        if plan.probabilities is None:
            raise ValueError("the plan has no start distribution (no probabilities)")
        p = plan.probabilities.start[None, :]
    else:
        p = np.eye(n)[list(starts)]
    counts = [wobbles] * len(tilts) if isinstance(wobbles, int) else list(wobbles)
    for tilt, count in zip(tilts, counts, strict=True):
        k = kernel_at(plan, tilt)
        if isinstance(k, np.ndarray):
            p = p @ np.linalg.matrix_power(k, count)
        else:  # a large part's sparse kernel: one product per wobble
            kt = k.T.tocsr()
            for _ in range(count):
                p = np.asarray(kt @ p.T).T
    return float(p[:, list(outcome)].sum(axis=1).mean())
