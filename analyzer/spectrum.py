"""The angle spectrum: distinct transition angles theta_1 < ... < theta_m and the actions
A_0 (table flat) ... A_m (wobble just above theta_k) they define (paper, section 7).

A real table cannot set theta_k + epsilon; it sets an angle.  Action A_k works for any
tilt strictly inside its *window* (theta_k, theta_{k+1}) (the last window ends at 90
degrees), so the window width is the tolerance the feeder has.  The recommended tilt is
the middle of the part of the window the table reaches (below its maximum tilt): the
tilt farthest from both ends the table can set.

The centre of mass is not known exactly.  Given how far each transition angle can move
for a centre of mass anywhere in the tolerance ball (``spread``, margins.py), the
*robust window* of A_k is the part of its window no angle can enter; the tilt rule then
works inside the robust window when the table reaches part of it, so the tilt tolerates
the most tilt error whatever the centre of mass within the tolerance (and falls back to
the whole window when the robust window is empty).  Where the probabilities of a wobble
are known (``probability.py``), ``choose_tilt`` moves a step's tilt inside that interval,
keeping the feeder's tilt accuracy away from both its ends, to the tilt that settles the
part in the fewest wobbles.  The dynamic model's windows have *hazards* inside, tilts
where what one wobble can do changes without changing the action (docs/theory.md): its
spectrum's tilt keeps the largest margin against them too (``margin_tilts``), and
``choose_tilt`` goes to it where the probabilities tie.  This module is the only place
that chooses tilts.  Radians throughout; callers convert at the interface.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .frozen import ReadOnlyArrays

HALF_PI = np.pi / 2
#: Evenly spaced tilts ``choose_tilt`` tries inside a window (both ends included).
TILT_CANDIDATES = 5


@dataclass(frozen=True, eq=False)
class Spectrum(ReadOnlyArrays):
    """levels:    (m,) theta_1..theta_m, each the largest angle of its group of near-equal
                  angles (the wobble must exceed all of them).
    level_of:     per transition, the action index 0..m whose graph first contains it
                  (0 for -inf transitions).
    window_lo/hi: (m+1,) per action the tilt interval that performs it; A_0 is [0, theta_1].
    tilt:         (m+1,) recommended tilt: 0 for A_0, else ``tilt_inside`` the robust window
                  (when one is given, non-empty and partly reachable), else the window;
                  where probabilities are known, ``choose_tilt``'s within the same interval.
    tilt_lo/hi:   (m+1,) that interval: the robust window where it is usable, else the window.
    """

    levels: np.ndarray
    level_of: np.ndarray
    window_lo: np.ndarray
    window_hi: np.ndarray
    tilt: np.ndarray
    tilt_lo: np.ndarray
    tilt_hi: np.ndarray

    @property
    def m(self) -> int:
        return len(self.levels)

    @property
    def width(self) -> np.ndarray:
        return self.window_hi - self.window_lo


def tilt_inside(lo: np.ndarray, hi: np.ndarray, max_tilt: float) -> np.ndarray:
    """The tilt rule: the middle of the part of the interval (lo, hi) below ``max_tilt``,
    or of the whole interval if it starts at or above it (radians, arrays)."""
    return (lo + _reachable_top(lo, hi, max_tilt)) / 2


def robust_windows(angle: np.ndarray, level_of: np.ndarray, window_lo: np.ndarray, window_hi: np.ndarray,
                   spread: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per action k, (lo, hi): its window less every angle's reach, the angles of G_k's
    transitions raised by their ``spread`` and the others lowered by it (empty if lo >= hi)."""
    finite = np.isfinite(angle)
    level, up, down = level_of[finite], (angle + spread)[finite], (angle - spread)[finite]
    m1 = len(window_lo)
    below = np.full(m1, -np.inf)
    np.maximum.at(below, level, up)
    above = np.full(m1 + 1, np.inf)
    np.minimum.at(above, level, down)
    # Below k: transitions of levels <= k (prefix maximum); above: levels > k (suffix minimum).
    below = np.maximum.accumulate(below)
    above = np.minimum.accumulate(above[::-1])[::-1][1:]
    return np.maximum(window_lo, below), np.minimum(window_hi, above)


def angle_spectrum(angle: np.ndarray, angle_tol: float, max_tilt: float = HALF_PI,
                   spread: np.ndarray | None = None) -> Spectrum:
    """Group the finite angles into levels; angles within ``angle_tol`` (radians) of the
    smallest angle of their group are one level (groups never span more than the tol).
    ``max_tilt``: the steepest tilt the table reaches (radians), for the recommended tilts.
    ``spread``: per transition, how far its angle can move for a centre of mass within
    the tolerance (radians); the tilts are then chosen inside the robust windows."""
    finite = np.isfinite(angle)
    values = np.sort(angle[finite]).tolist()  # Python floats: the same differences, at a tenth of the cost
    lows, highs = [], []
    for v in values:
        if lows and v - lows[-1] <= angle_tol:
            highs[-1] = v
        else:
            lows.append(v)
            highs.append(v)
    lows_a, highs_a = np.array(lows), np.array(highs)
    level_of = np.zeros(len(angle), dtype=np.int64)
    if len(lows_a):
        level_of[finite] = np.searchsorted(lows_a, angle[finite], side="right")
    window_lo = np.concatenate([[0.0], highs_a])
    window_hi = np.concatenate([lows_a, [HALF_PI]])
    window_hi = np.maximum(window_hi, window_lo)
    tilt_lo, tilt_hi = window_lo.copy(), window_hi.copy()
    if spread is not None:
        lo, hi = robust_windows(angle, level_of, window_lo, window_hi, spread)
        usable = (lo < hi) & ((lo < max_tilt) | (window_lo >= max_tilt))
        tilt_lo, tilt_hi = np.where(usable, lo, window_lo), np.where(usable, hi, window_hi)
    tilt = tilt_inside(tilt_lo, tilt_hi, max_tilt)
    tilt[0] = 0.0
    return Spectrum(levels=highs_a, level_of=level_of, window_lo=window_lo, window_hi=window_hi, tilt=tilt,
                    tilt_lo=tilt_lo, tilt_hi=tilt_hi)


def _reachable_top(lo, hi, max_tilt):
    """The top of the part of the interval (lo, hi) the table reaches: the maximum tilt if
    it lies inside, the whole interval if it starts above it (as ``tilt_inside``)."""
    return np.where(lo < max_tilt, np.minimum(hi, max_tilt), hi)


#: A chosen tilt keeps at least this fraction of the window from its ends (the window is
#: open: at its ends the step is another action), whatever the tilt accuracy.
END_MARGIN = 0.01


def tilt_range(lo: float, hi: float, max_tilt: float, accuracy: float) -> tuple:
    """(first, last) tilt a step may use in its window (lo, hi): the reachable part of the
    window with the tilt ``accuracy`` (at least END_MARGIN of that part) kept from both its
    ends; (middle, middle) when that leaves no room.  Radians."""
    top = float(_reachable_top(lo, hi, max_tilt))
    margin = max(accuracy, END_MARGIN * (top - lo))
    if lo + margin < top - margin:
        return lo + margin, top - margin
    middle = (lo + top) / 2
    return middle, middle


def tilt_candidates(lo: float, hi: float, max_tilt: float, accuracy: float, count: int = TILT_CANDIDATES) -> list:
    """The tilts ``choose_tilt`` weighs for a step of window (lo, hi): ``count`` evenly
    spaced tilts of ``tilt_range`` (one if it is a single tilt).  Radians."""
    first, last = tilt_range(lo, hi, max_tilt, accuracy)
    out: list = []
    for t in _linspace(float(first), float(last), count):  # ascending: equal tilts are neighbours
        if not out or t != out[-1]:
            out.append(t)
    return out


def _linspace(first: float, last: float, count: int) -> list:
    """``np.linspace(first, last, count).tolist()`` for floats first <= last, in numpy's
    arithmetic (i * step + first, the last one ``last`` itself) on Python floats: the
    numpy call costs more than the few tilts it makes."""
    delta = last - first
    if count < 2:
        return [0.0 * delta + first] if count == 1 else []
    div = count - 1
    step = delta / div
    if step == 0:  # numpy's order for a step too small to represent
        values = [i / div * delta + first for i in range(count)]
    else:
        values = [i * step + first for i in range(count)]
    values[-1] = last
    return values


def choose_tilt(lo: float, hi: float, max_tilt: float, accuracy: float, cost, count: int = TILT_CANDIDATES,
                prefer: float | None = None) -> float:
    """The tilt a step of window (lo, hi) is performed at: among ``tilt_candidates``, the
    one of least ``cost(tilt)`` (any sortable value, e.g. (wobbles to settle, expected
    wobbles)); ties go to the tilt nearest ``prefer`` (default the middle of the reachable
    window; the dynamic model's ``margin_tilts``), then the lower one.  Radians."""
    middle = (lo + float(_reachable_top(lo, hi, max_tilt))) / 2 if prefer is None else prefer
    return min(tilt_candidates(lo, hi, max_tilt, accuracy, count), key=lambda t: (cost(t), abs(t - middle), t))


def with_tilts(spectrum: Spectrum, tilts: dict) -> Spectrum:
    """The spectrum with the recommended tilts of some actions replaced ({action: tilt})."""
    tilt = spectrum.tilt.copy()
    for k, t in tilts.items():
        tilt[k] = t
    return replace(spectrum, tilt=tilt)


def margin_tilts(window_lo: np.ndarray, window_hi: np.ndarray, hazards, max_tilt: float = HALF_PI) -> np.ndarray:
    """Per window, the tilt farthest from both ends of its part below ``max_tilt`` (all of
    it if it starts above: ``tilt_inside``) and from the hazard tilts inside: the middle of
    the widest gap between them (the lowest such gap on ties).  A_0 (the table flat) gets
    0.  ``hazards``: per window, a sequence of tilts (radians)."""
    lo = np.asarray(window_lo, dtype=float)
    hi = np.where(lo < max_tilt, np.minimum(np.asarray(window_hi, dtype=float), max_tilt), window_hi)
    tilt = tilt_inside(lo, hi, max_tilt)
    for k, inside in enumerate(hazards):
        cuts = sorted({float(x) for x in inside if lo[k] < x < hi[k]})
        if cuts:
            points = [float(lo[k])] + cuts + [float(hi[k])]
            widest = max(range(len(points) - 1), key=lambda i: (points[i + 1] - points[i], -i))
            tilt[k] = (points[widest] + points[widest + 1]) / 2
    if len(tilt):
        tilt[0] = 0.0
    return tilt
