"""Centre-of-mass margins of a plan: how far the real part's centre of mass may lie from
the nominal one before a strategy stops doing what it says (docs/theory.md, "Plans that
survive the real part").

The geometry.  Rest the part on face i; let q be the point of the edge e_ij nearest the
centre of mass's foot p (on the edge's segment in the ``physical`` model, its line in
``paper``), r = |c - q| and phi = atan2(|p - q|, h).  For a finite transition phi is its
angle; for one that leaves with the table flat it is the angle it would have.  The
centres of mass with phi <= t form a convex set (the edge swept by a cone of half-angle
t about the inward normal), and the distance from c to its boundary is exactly

    d(t) = r |sin(phi - t)|,

so over a ball of radius rho the angle ranges over phi +- asin(rho / r).  The other
events are planes and polygons: a transition starts or stops leaving with the table flat
when the foot crosses its edge's line (distance |s_line|), an unstable face becomes
stable when the foot enters its polygon, and the centre of mass leaves the part at the
smallest face height.

What a strategy relies on (``physical``).  Executed at its tilts t_1..t_L from its
initial faces, step k can only meet the transitions out of R_k (the faces reachable from
the belief before it in the graph of tilt t_k) and ends in the recurrent classes F_k.
It keeps doing what it does while (a) every transition out of R_k stays in or out of the
graph of t_k: one with phi < t_k while phi stays below (whether it is finite or leaves
flat), a finite one above while phi stays above and it does not start leaving flat, one
above that leaves flat while it keeps doing so; (b) no unstable face of an F_k (or, when
the part may start on any resting face, no unstable face at all) becomes stable; (c) the
centre of mass stays in the hull.  Then every belief is a subset of the nominal one (a
resting face that stops being stable only removes a start), so the outcome is unchanged
or smaller: never a face the plan does not promise (nor, faces being grouped into poses,
a pose).  ``paper`` (where unstable faces can
rest in cycles of G_0) also counts every stability change of a visited face.  The margin
is the distance to the nearest event; its direction is the worst direction.

Units: mesh units for lengths, radians inside, degrees only in ``serialize``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from .angles import Transitions, edge_geometry
from .classes import ClassHierarchy, Projector
from .cover import SetCover, from_bits, to_bits
from .digraph import reached
from .hull import Faces
from .spectrum import Spectrum
from .vectors import norm, norms, unique_rows

#: The COM tolerance when the catalog does not set one: 1 % of the part's size (its
#: diameter), about what density variation, inserts and CAD-versus-made differences give.
DEFAULT_COM_TOLERANCE = "1%"

#: Event kinds, in the order ties are broken.
KINDS = ("hull", "resting", "stable", "edge", "tilt")


def parse_com_tolerance(value) -> float | str:
    """A COM tolerance in its canonical form: a number of mesh units (>= 0) or a string
    'X%' (X percent of the part's size).  Accepts numbers and strings like '0.2', '1%'."""
    text = value.strip() if isinstance(value, str) else value
    relative = isinstance(text, str) and text.endswith("%")
    try:
        if isinstance(text, bool):
            raise ValueError
        amount = float(text[:-1] if relative else text)
    except (TypeError, ValueError):
        raise ValueError(f"com_tolerance must be a length in mesh units (0.2) or a percentage of the part's size "
                         f"('1%'), got {value!r}") from None
    if not (math.isfinite(amount) and amount >= 0):
        raise ValueError(f"com_tolerance must be a non-negative length or percentage, got {value!r}")
    return f"{amount:g}%" if relative else amount


def tolerance_radius(value, size: float) -> float:
    """The COM tolerance ``value`` (see ``parse_com_tolerance``) in mesh units for a part
    of this size."""
    value = parse_com_tolerance(value)
    return float(value[:-1]) / 100 * size if isinstance(value, str) else float(value)


def percent(fraction: float, digits: int = 2) -> str:
    """A fraction of the part's size as text: '1.2 %', '0.00021 %', '< 0.0001 %'."""
    value = 100 * fraction
    if value == 0 or value >= 1e-4:
        return f"{value:.{digits}g} %"
    return "< 0.0001 %"


def part_size(faces: Faces) -> float:
    """The part's diameter: the largest distance between two of its points (mesh units).
    Unlike the bounding-box diagonal it does not change when the part is turned, so a
    relative margin or tolerance does not either."""
    pts, _ = unique_rows(np.concatenate(faces.polygons))
    a = pts[np.argmax(norms(pts - pts[0]))]
    b = pts[np.argmax(norms(pts - a))]
    lower = norm(a - b)
    rad = norms(pts - (a + b) / 2)
    # |x - y| <= |x - centre| + |y - centre|: only points this far out can end a longer chord.
    cand = pts[rad >= lower - rad.max()]
    best = lower
    for i in range(0, len(cand), 512):  # pairs in blocks: memory linear in the vertices
        best = max(best, float(cdist(cand[i:i + 512], cand).max()))
    return best


def angle_spread(trans: Transitions, radius: float) -> np.ndarray:
    """Per transition, how far (radians) its angle can move for a centre of mass anywhere
    within ``radius``: asin(radius / r), r = h / cos(theta) the distance from the centre of
    mass to the edge point nearest its foot (pi/2 once the ball reaches the edge; 0 for
    -inf transitions)."""
    finite = np.isfinite(trans.angle)
    theta = np.where(finite, trans.angle, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = radius * np.cos(theta) / trans.height[trans.src]
    ratio = np.where(np.isnan(ratio), np.inf, ratio)
    return np.where(finite, np.arcsin(np.clip(ratio, 0.0, 1.0)), 0.0)


@dataclass(frozen=True)
class Event:
    """The nearest centre of mass at which a strategy stops doing what it says.

    kind:      "tilt" (a step's tilt meets the angle of transition src -> dst, or the one
               it would have if it did not leave with the table flat), "edge" (the foot
               on face src crosses the line of its edge with dst, so that transition,
               above the step's tilt, starts or stops leaving with the table flat),
               "resting" (unstable face src becomes stable), "stable" (``paper``: face
               src stops being stable), "hull" (the centre of mass reaches face src's plane).
    distance:  from the nominal centre of mass, mesh units.
    direction: unit vector (3,) from the nominal centre of mass towards that point.
    src, dst:  face ids (dst None for "resting", "stable" and "hull").
    step:      0-based step of "tilt" and "edge" events, else None.
    tilt, angle: the step's tilt and phi (radians) for "tilt" events.
    flat:      for "tilt" and "edge" events, whether the transition leaves with the table
               flat at the nominal centre of mass.
    """

    kind: str
    distance: float
    direction: tuple
    src: int
    dst: int | None = None
    step: int | None = None
    tilt: float | None = None
    angle: float | None = None
    flat: bool = False

    def text(self) -> str:
        """One sentence naming the event (degrees, face ids as 'face N')."""
        if self.kind == "tilt":
            would = " it would have (it leaves with the table flat)" if self.flat else ""
            return (f"step {self.step + 1}'s tilt {math.degrees(self.tilt):.2f}° meets the angle{would} of "
                    f"face {self.src} → face {self.dst}, {math.degrees(self.angle):.2f}° at the nominal centre of mass")
        if self.kind == "edge":
            how = "stops" if self.flat else "starts"
            return (f"step {self.step + 1}: face {self.src} → face {self.dst} {how} leaving with the table flat "
                    f"(the centre of mass crosses that edge's line)")
        if self.kind == "resting":
            return f"unstable face {self.src} becomes stable (a face the part can rest on)"
        if self.kind == "stable":
            return f"face {self.src} stops being stable"
        return f"the centre of mass reaches the plane of face {self.src} (it would lie outside the part)"


@dataclass(frozen=True)
class StrategyMargin:
    """The margins of one strategy.

    radius:                 COM margin with the tilts set exactly (mesh units); ``limit``
                            is the event at that distance (its direction the worst one).
    radius_with_tilt_error: the same when every tilt may be off by half the feeder's tilt
                            accuracy (0 if that alone can break a step); ``limit_with_tilt_error``.
    robust_windows:         per step, (lo, hi) radians: the tilts of the step's window for
                            which it keeps working for every centre of mass within the COM
                            tolerance, or None if no tilt does.
    tilt_margin:            the tilt error (radians) every step tolerates with the centre
                            of mass anywhere within the tolerance (0 if some step has no
                            robust window; None for a strategy without steps).
    """

    radius: float
    limit: Event
    radius_with_tilt_error: float
    limit_with_tilt_error: Event
    robust_windows: tuple
    tilt_margin: float | None


@dataclass(frozen=True)
class PlanMargins:
    """size: the part's diameter; tolerance: the COM tolerance radius (mesh units);
    strategies: (actions, StrategyMargin) pairs, one per distinct strategy of the plan
    and of its alternatives; alternatives: (actions, Strategy) pairs, for a strategy the
    one of no more wobbles into the same faces with a larger COM margin on the feeder,
    where the search (``robust_alternative``) found one."""

    size: float
    tolerance: float
    strategies: tuple
    alternatives: tuple = ()

    def of(self, actions) -> StrategyMargin:
        """The margins of the strategy with these actions (a Strategy or a tuple)."""
        key = tuple(getattr(actions, "actions", actions))
        return next(m for a, m in self.strategies if a == key)

    def alternative(self, actions):
        """The more robust alternative of a strategy (a Strategy), or None."""
        key = tuple(getattr(actions, "actions", actions))
        return next((alt for a, alt in self.alternatives if a == key), None)


def _unit(v) -> tuple:
    v = np.asarray(v, dtype=float)
    length = norm(v)
    return tuple((v / length).tolist()) if length > 0 else (0.0, 0.0, 0.0)


def _first_min(values: np.ndarray) -> int:
    """The first index whose value is the smallest up to 1e-9 relative: symmetric parts
    have ties that float rounding would otherwise break differently from run to run."""
    low = float(values.min())
    return int((values <= low + 1e-9 * abs(low)).nonzero()[0][0])


def _nearest(events: list) -> Event:
    """The nearest event; ties (to 12 significant digits) go to the kinds' order, then step, faces."""
    return min(events, key=lambda ev: (float(f"{ev.distance:.12g}"), KINDS.index(ev.kind), ev.step or 0,
                                       ev.src, -1 if ev.dst is None else ev.dst))


class _Geometry:
    """The event geometry of one part at its nominal centre of mass, per transition and
    per face, shared by all its strategies."""

    def __init__(self, faces: Faces, com, trans: Transitions, model: str, stable_tol: float):
        g = edge_geometry(faces, com)
        if not (np.array_equal(g.src, trans.src) and np.array_equal(g.dst, trans.dst)):
            raise AssertionError("internal error: edge geometry and transitions disagree")
        self.faces, self.trans, self.g, self.model = faces, trans, g, model
        self.com = np.asarray(com, dtype=float)
        self.tol = stable_tol * faces.size
        src = trans.src
        self.foot = self.com + g.height[src, None] * faces.normals[src]
        line_foot = self.foot - g.s_line[:, None] * g.inward
        q = g.nearest if model == "physical" else line_foot
        s = g.s_seg if model == "physical" else g.s_line
        self.r = norms(self.com - q)
        away = self.foot - q
        length = norms(away)
        self.s_hat = np.where((length > 1e-300)[:, None], away / np.maximum(length, 1e-300)[:, None], g.inward)
        self.flat = np.isneginf(trans.angle)
        # phi: the angle, or the one a transition leaving flat would have (same formula).
        self.phi = np.where(self.flat, np.arctan2(np.where(s <= self.tol, 0.0, s), g.height[src]), trans.angle)
        self.d_line = np.abs(g.s_line + self.tol)  # to the line's stability threshold
        _, self.line_arg = self._face_min(self.d_line)
        poly, self.poly_arg = self._face_min(g.s_seg)
        self.poly = np.where(trans.stable, 0.0, np.maximum(poly - self.tol, 0.0))
        h = -(faces.normals @ self.com + faces.offsets)
        self.hull_face = _first_min(h)
        self.hull_distance = float(max(h[self.hull_face] + self.tol, 0.0))

    def _face_min(self, values: np.ndarray):
        """Per face, the smallest value over its transitions and which transition it is
        (every hull face has edges)."""
        src = self.trans.src
        low = np.minimum.reduceat(values, np.searchsorted(src, np.arange(self.faces.n)))
        ties = (values <= (low + 1e-9 * np.abs(low))[src]).nonzero()[0]  # as _first_min, per face
        face = src[ties]  # sorted (transitions are sorted by face): each face's first tie starts its run
        first = np.empty(len(face), dtype=bool)
        first[:1] = True
        np.not_equal(face[1:], face[:-1], out=first[1:])
        arg = ties[first]
        return values[arg], arg

    def tilt_direction(self, e: int, t: float) -> tuple:
        """Towards the nearest centre of mass at which phi_e equals t (a rotation about q)."""
        w = -self.faces.normals[self.trans.src[e]]
        d = np.sin(t) * w - np.cos(t) * self.s_hat[e]
        return _unit(d if self.phi[e] > t else -d)

    def line_direction(self, e: int) -> tuple:
        return _unit(-np.sign(self.g.s_line[e] + self.tol) * self.g.inward[e])

    def resting_event(self, f: int) -> Event:
        e = int(self.poly_arg[f])
        return Event("resting", float(self.poly[f]), _unit(self.g.nearest[e] - self.foot[e]), f)

    def unstable_event(self, f: int) -> Event:
        e = int(self.line_arg[f])
        return Event("stable", float(self.d_line[e]), self.line_direction(e), f)

    def stability_event(self, f: int) -> Event:
        return self.unstable_event(f) if self.trans.stable[f] else self.resting_event(f)

    def nearest_of(self, faces: np.ndarray, stability: bool) -> list:
        """[the nearest event among the faces ``faces`` (ids)]: a new resting face, or with
        ``stability`` any change of a face's stability; [] for no faces."""
        if not len(faces):
            return []
        stable = self.trans.stable[faces]
        dist = np.where(stable, self.d_line[self.line_arg[faces]], self.poly[faces])
        if not stability:
            faces, dist = faces[~stable], dist[~stable]
            if not len(faces):
                return []
        return [self.stability_event(int(faces[_first_min(dist)]))]

    def hull_event(self) -> Event:
        f = self.hull_face
        return Event("hull", self.hull_distance, _unit(self.faces.normals[f]), f)


class MarginCalculator:
    """Margins of the strategies of one plan (geometry and graphs built once).

    initial: the faces the part may start on; tolerance: the COM tolerance radius (mesh
    units); tilt_error: half the feeder's tilt accuracy (radians); size: the part's
    diameter (computed if None)."""

    def __init__(self, faces: Faces, com, trans: Transitions, spectrum: Spectrum, hier: ClassHierarchy,
                 initial, tolerance: float, tilt_error: float, model: str, stable_tol: float,
                 size: float | None = None):
        self.geo = _Geometry(faces, com, trans, model, stable_tol)
        self.spectrum, self.hier, self.model = spectrum, hier, model
        self.n = faces.n
        self.initial = to_bits(list(initial))
        self.resting_bits = to_bits(hier.resting)
        self.full = self.initial == self.resting_bits
        self.tolerance, self.tilt_error = float(tolerance), float(tilt_error)
        self.size = part_size(faces) if size is None else size
        ratio = self.tolerance / np.maximum(self.geo.r, 1e-300)
        self.spread = np.arcsin(np.clip(ratio, 0.0, 1.0))
        self.projector = Projector(hier)
        self._reach: dict = {}

    def reach(self, k: int, belief: int) -> np.ndarray:
        """(n,) bool: the faces reachable from ``belief`` in G_k (transitions of action <= k)."""
        key = (k, belief)
        if key not in self._reach:
            t = self.geo.trans
            sel = self.spectrum.level_of <= k
            self._reach[key] = reached(self.n, t.src[sel], t.dst[sel], from_bits(belief))
        return self._reach[key]

    def margin(self, actions, tilts=None) -> StrategyMargin:
        """The margins of the strategy ``actions`` executed at ``tilts`` (radians; default
        the spectrum's recommended tilts) from the plan's initial faces."""
        geo, sp = self.geo, self.spectrum
        actions = tuple(int(a) for a in actions)
        tilts = [float(sp.tilt[a]) for a in actions] if tilts is None else [float(t) for t in tilts]
        belief = self.initial
        visited = np.zeros(self.n, dtype=bool)
        visited[list(from_bits(belief))] = True
        ends = np.zeros(self.n, dtype=bool)  # faces of the recurrent classes the steps end in
        cones, others, steps = [], [geo.hull_event()], []
        for step, (a, t) in enumerate(zip(actions, tilts)):
            reached = self.reach(a, belief)
            visited |= reached
            idx = reached[geo.trans.src].nonzero()[0]
            steps.append(self._step(step, t, idx, cones, others))
            projected = self.projector.project(a, belief)
            ends[list(from_bits(projected))] = True
            belief = projected & self.resting_bits
        if self.model == "paper":  # every stability change of a visited face (cycles of G_0 can rest)
            others += geo.nearest_of(np.flatnonzero(visited | self.full), stability=True)
        else:  # only new resting faces where the part can end up, or anywhere if it may start anywhere
            others += geo.nearest_of(np.flatnonzero(ends | self.full), stability=False)
        other = _nearest(others)
        exact = _nearest([other] + [c[0] for c in cones])
        loose = _nearest([other] + [c[1] for c in cones])
        # No tilt works for the whole tolerance ball once something tilt-independent changes inside it.
        windows = tuple(self._window(a, s) if other.distance > self.tolerance else None
                        for a, s in zip(actions, steps))
        margins = [0.0 if w is None else max(min(t - w[0], w[1] - t), 0.0) for t, w in zip(tilts, windows)]
        return StrategyMargin(radius=exact.distance, limit=exact, radius_with_tilt_error=loose.distance,
                              limit_with_tilt_error=loose, robust_windows=windows,
                              tilt_margin=min(margins) if margins else None)

    def _step(self, step: int, t: float, idx: np.ndarray, cones: list, others: list):
        """The events of one step at tilt t relying on transitions ``idx``: its nearest
        tilt event, exact and with tilt error, appended to ``cones`` as a pair, its line
        events to ``others``.  Returns what its robust window needs."""
        geo = self.geo
        if self.model == "paper":  # a transition leaving flat changes only with its face's stability
            idx = idx[~geo.flat[idx]]
        phi, below = geo.phi[idx], geo.phi[idx] < t
        if len(idx):
            gap = np.abs(phi - t)
            pair = []
            for dist in (geo.r[idx] * np.sin(gap), geo.r[idx] * np.sin(np.maximum(gap - self.tilt_error, 0.0))):
                i = _first_min(dist)
                e = int(idx[i])
                pair.append(Event("tilt", float(dist[i]), geo.tilt_direction(e, t), int(geo.trans.src[e]),
                                  int(geo.trans.dst[e]), step=step, tilt=t, angle=float(phi[i]), flat=bool(geo.flat[e])))
            cones.append(pair)
        # Above the tilt, a transition must not start (or stop) leaving with the table flat.
        lines = idx[~below]
        if self.model == "physical" and len(lines):
            e = int(lines[_first_min(geo.d_line[lines])])
            others.append(Event("edge", float(geo.d_line[e]), geo.line_direction(e), int(geo.trans.src[e]),
                                int(geo.trans.dst[e]), step=step, flat=bool(geo.flat[e])))
        return idx, below

    def _window(self, a: int, relied) -> tuple | None:
        """The tilts of action a's window that no relied-on phi can reach for a centre of
        mass within the tolerance (each kept on its side), or None."""
        idx, below = relied
        sp, geo = self.spectrum, self.geo
        lo, hi = float(sp.window_lo[a]), float(sp.window_hi[a])
        up, down = idx[below], idx[~below & ~geo.flat[idx]]
        if len(up):
            lo = max(lo, float((geo.phi[up] + self.spread[up]).max()))
        if len(down):
            hi = min(hi, float((geo.phi[down] - self.spread[down]).min()))
        return (lo, hi) if lo < hi else None


def level_margins(calc: MarginCalculator) -> np.ndarray:
    """(m+1,) per action a cheap estimate of a wobble's COM margin at its tilt: the
    nearest of the transitions of the two levels bounding its window (the ones a tilt
    meets first), by d = r |sin(theta - t)|; inf where nothing bounds it."""
    sp, geo = calc.spectrum, calc.geo
    finite = np.flatnonzero(geo.trans.angle > -np.inf)
    level = sp.level_of[finite]
    out = np.full(sp.m + 1, np.inf)
    np.minimum.at(out, level, geo.r[finite] * np.sin(np.abs(sp.tilt[level] - geo.phi[finite])))
    up = level > 1
    np.minimum.at(out, level[up] - 1, geo.r[finite[up]] * np.sin(np.abs(geo.phi[finite[up]] - sp.tilt[level[up] - 1])))
    return out


def robust_alternative(planner, calc: MarginCalculator, strategy, weights: np.ndarray, budget: int):
    """A strategy of at most as many wobbles as ``strategy`` (from every resting face)
    into the same faces whose narrowest ``weights`` (``level_margins``) is largest: the set
    cover of strategy.py with the window widths replaced by those estimates, over the
    same levels (the feeder's own ones for a feasible strategy).  None if it finds the
    same strategy or none."""
    own = planner.feasible_planner if strategy.feasible else planner
    target = own.encode(strategy.outcome)  # the planner's bitsets (resting faces only)
    universe = own.resting & ~target
    if not strategy.actions or not universe:
        return None
    # Only levels estimated more robust than the strategy's weakest step can do better.
    floor = min(weights[a] for a in strategy.actions)
    sets = [(L, universe & ~own.R[L]) for L in own.levels if weights[L] > floor]
    found = SetCover(universe, sets, weights, budget, max_size=len(strategy.actions)).solve() if sets else None
    if found is None:
        return None
    actions = tuple(sorted(found[0], reverse=True))
    if actions == tuple(strategy.actions):
        return None
    alt = own.strategy(own.resting, actions, exact=strategy.exact and found[1] and len(actions) == len(strategy.actions))
    return alt if set(alt.outcome) <= set(strategy.outcome) else None


def plan_margins(faces: Faces, com, trans: Transitions, spectrum: Spectrum, hier: ClassHierarchy, initial,
                 strategies, tolerance: float, tilt_error: float, model: str, stable_tol: float,
                 size: float, planner=None, budget: int = 0) -> PlanMargins:
    """The margins of every distinct strategy in ``strategies`` (Strategy records or None),
    see ``MarginCalculator``.  With the ``planner`` (from every resting face only), also
    each strategy's more robust alternative (``robust_alternative``, ``budget`` search
    steps each), kept when its COM margin on the feeder is larger to 6 significant digits."""
    calc = MarginCalculator(faces, com, trans, spectrum, hier, initial, tolerance, tilt_error, model, stable_tol, size)
    seen, alternatives = {}, []
    for s in strategies:
        if s is not None and s.actions not in seen:
            seen[s.actions] = calc.margin(s.actions)
    if planner is not None and calc.full:
        weights = level_margins(calc)
        for s in {s.actions: s for s in strategies if s is not None}.values():
            alt = robust_alternative(planner, calc, s, weights, budget)
            if alt is None:
                continue
            m = seen.get(alt.actions) or calc.margin(alt.actions)
            if float(f"{m.radius_with_tilt_error:.6g}") > float(f"{seen[s.actions].radius_with_tilt_error:.6g}"):
                seen[alt.actions] = m
                alternatives.append((s.actions, alt))
    return PlanMargins(size=calc.size, tolerance=float(tolerance), strategies=tuple(seen.items()),
                       alternatives=tuple(alternatives))
