"""The tilting table a plan is made for: what it can do (its limits).

A plan depends on the feeder: a wobble whose window of working tilts is narrower than
the table's tilt accuracy, or that needs a tilt steeper than the table reaches, cannot
be performed, so the planner prefers strategies whose every step the table can perform
(``can_perform``), and the recommended tilt of a window stays below the table's maximum.
Degrees at this interface, radians in ``can_perform`` (the planner's unit).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class Feeder:
    """What the tilting table can do.

    tilt_accuracy_deg: how precisely the table holds a tilt; a wobble whose window of
                       working tilts (below the maximum tilt) is narrower than this cannot
                       be relied on.
    max_tilt_deg:      the steepest tilt the table reaches.
    max_wobbles:       the most wobbles (tilt-and-return moves) the feeder may spend (K).
    wobble_s:          seconds one wobble takes (tilt, return flat, the part settles):
                       turns repetitions into a cycle time.
    settle_probability: q, how sure a step's repetitions make it that the part has settled.
    max_repetitions:   the most wobbles a strategy may repeat in all before the part is
                       flagged slow to settle.
    min_yield:         the least probability of ending on the recommended faces before the
                       part is flagged low-yield.
    wobbles_per_step:  the wobbles a line with a fixed cycle gives every step: the best
                       yields within that budget (yields.py, ``cycle_search``).
    """

    tilt_accuracy_deg: float = 1.0
    max_tilt_deg: float = 80.0
    max_wobbles: int = 3
    wobble_s: float = 2.0
    settle_probability: float = 0.999
    max_repetitions: int = 50
    min_yield: float = 0.99
    wobbles_per_step: int = 40

    def __post_init__(self):
        if not (isinstance(self.tilt_accuracy_deg, (int, float)) and math.isfinite(self.tilt_accuracy_deg)
                and self.tilt_accuracy_deg >= 0):
            raise ValueError(f"tilt_accuracy_deg must be a non-negative number of degrees, got {self.tilt_accuracy_deg!r}")
        if not (isinstance(self.max_tilt_deg, (int, float)) and math.isfinite(self.max_tilt_deg)
                and 0 < self.max_tilt_deg <= 90):
            raise ValueError(f"max_tilt_deg must be in (0, 90] degrees, got {self.max_tilt_deg!r}")
        if not (isinstance(self.max_wobbles, int) and not isinstance(self.max_wobbles, bool) and self.max_wobbles >= 0):
            raise ValueError(f"max_wobbles must be a non-negative integer, got {self.max_wobbles!r}")
        if not (_number(self.wobble_s) and self.wobble_s > 0):
            raise ValueError(f"wobble_s must be a positive number of seconds, got {self.wobble_s!r}")
        if not (_number(self.settle_probability) and 0 < self.settle_probability < 1):
            raise ValueError(f"settle_probability must be a probability in (0, 1), got {self.settle_probability!r}")
        if not (isinstance(self.max_repetitions, int) and not isinstance(self.max_repetitions, bool)
                and self.max_repetitions >= 1):
            raise ValueError(f"max_repetitions must be a positive integer, got {self.max_repetitions!r}")
        if not (isinstance(self.wobbles_per_step, int) and not isinstance(self.wobbles_per_step, bool)
                and self.wobbles_per_step >= 1):
            raise ValueError(f"wobbles_per_step must be a positive integer, got {self.wobbles_per_step!r}")
        if not (_number(self.min_yield) and 0 <= self.min_yield <= 1):
            raise ValueError(f"min_yield must be a probability in [0, 1], got {self.min_yield!r}")

    def as_dict(self) -> dict:
        return asdict(self)

    def settle_problems(self, repetitions, yield_) -> list:
        """The probability flags of a strategy that repeats ``repetitions`` wobbles in all
        (None: more than can be counted) and ends on its faces with probability ``yield_``;
        both None when the probabilities are unknown: [(code, reason)]."""
        if yield_ is None:
            return []
        out = []
        if repetitions is None or repetitions > self.max_repetitions:
            count = "more wobbles than can be counted" if repetitions is None else f"{repetitions} wobbles"
            out.append(("slow_to_settle",
                        f"it needs {count} to settle with probability {self.settle_probability:g} at every step, "
                        f"more than the feeder's limit of {self.max_repetitions}"))
        if yield_ < self.min_yield:
            out.append(("low_yield", f"it leaves the part there in {100 * yield_:.4g} % of parts, below the "
                                     f"feeder's minimum of {100 * self.min_yield:.4g} %"))
        return out

    @property
    def max_tilt(self) -> float:
        """The maximum tilt in radians."""
        return math.radians(self.max_tilt_deg)

    def step_problems(self, lo_deg: float, hi_deg: float) -> tuple:
        """Why the table cannot perform a wobble whose window of working tilts is
        (lo_deg, hi_deg) degrees: () if it can, else "window_too_narrow" (the part of the
        window the table reaches, below its maximum tilt, or the whole window if it starts
        above the maximum, is narrower than the tilt accuracy) and/or "tilt_too_steep"
        (the window starts at or above the maximum tilt)."""
        narrow, steep = self._problems(np.float64(lo_deg), np.float64(hi_deg))
        return (("window_too_narrow",) if narrow else ()) + (("tilt_too_steep",) if steep else ())

    def _problems(self, lo_deg, hi_deg):
        """(too narrow, too steep) for windows in degrees (numbers or arrays): the rule."""
        steep = lo_deg >= self.max_tilt_deg
        usable = np.where(steep, hi_deg, np.minimum(hi_deg, self.max_tilt_deg)) - lo_deg
        return usable < self.tilt_accuracy_deg, steep

    def can_perform(self, lo, hi):
        """``step_problems`` is empty for the window (lo, hi) given in radians (numbers or
        arrays of them)."""
        narrow, steep = self._problems(np.degrees(lo), np.degrees(hi))
        return ~(narrow | steep)

    def strategy_problems(self, windows_deg: list, length: int, planar: bool = False) -> list:
        """The feeder flags of a strategy with these step windows (degrees) and this many
        wobbles: [(code, reason)], at most one per code, in the order step problems (the
        narrowest offending step named), then too_many_wobbles.  ``planar``: a planar
        part's strategy, whose steps are tilts, never wobbles (so the reasons say)."""
        step, moves = ("step", "tilts") if planar else ("wobble", "wobbles")
        found = {}
        for k, (lo, hi) in enumerate(windows_deg):
            for code in self.step_problems(lo, hi):
                found.setdefault(code, []).append(k)
        out = []
        if "window_too_narrow" in found:
            k = min(found["window_too_narrow"], key=lambda i: windows_deg[i][1] - windows_deg[i][0])
            lo, hi = windows_deg[k]
            below = ("" if not lo < self.max_tilt_deg < hi else
                     f", {self.max_tilt_deg - lo:.3g}° of it below the maximum tilt")
            out.append(("window_too_narrow",
                        f"{step} {k + 1} works only for tilts {lo:.3f}–{hi:.3f}° (a {hi - lo:.3g}° window{below}), "
                        f"narrower than the feeder's tilt accuracy of {self.tilt_accuracy_deg:g}°"))
        if "tilt_too_steep" in found:
            k = max(found["tilt_too_steep"], key=lambda i: windows_deg[i][0])
            out.append(("tilt_too_steep",
                        f"{step} {k + 1} needs a tilt above {windows_deg[k][0]:.3f}°, "
                        f"steeper than the feeder's maximum of {self.max_tilt_deg:g}°"))
        if length > self.max_wobbles:
            out.append(("too_many_wobbles",
                        f"it needs {length} {moves}, more than the feeder's limit of {self.max_wobbles}"))
        return out
