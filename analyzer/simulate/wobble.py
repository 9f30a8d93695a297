"""One wobble as a function of time: the table tilts to ``tilt`` with its downhill
direction at ``azimuth``, on a cosine ramp (zero tilt rate at both ends), holds, and
comes back flat on the same ramp.

The simulator keeps the table still and turns gravity instead: in the table's frame that
is the tilt, without the fictitious forces of a moving table (at the ramps' rates they
are below 1e-2 g on a 10 cm part: the peak rate of a 2 s ramp to 75 deg is 0.5 rad/s).
Radians and seconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..table_speed import G  # m/s^2


@dataclass(frozen=True)
class Wobble:
    """tilt, azimuth: radians (azimuth from the table's x axis); ramp_s, hold_s: seconds."""

    tilt: float
    azimuth: float
    ramp_s: float
    hold_s: float

    @property
    def duration(self) -> float:
        return 2 * self.ramp_s + self.hold_s

    def angle(self, t: float) -> float:
        """The tilt at time t (radians); 0 before 0 and after ``duration``."""
        if t <= 0 or t >= self.duration:
            return 0.0
        if t < self.ramp_s:
            u = t / self.ramp_s
        elif t <= self.ramp_s + self.hold_s:
            return self.tilt
        else:
            u = (self.duration - t) / self.ramp_s
        return self.tilt * 0.5 * (1 - math.cos(math.pi * u))

    def gravity(self, t: float) -> np.ndarray:
        """Gravity in the table's frame at time t (m/s^2)."""
        return gravity(self.angle(t), self.azimuth)


def gravity(tilt: float, azimuth: float) -> np.ndarray:
    """Gravity in the frame of a table tilted by ``tilt`` with downhill direction
    (cos azimuth, sin azimuth, 0): its in-plane part points downhill."""
    s = math.sin(tilt)
    return np.array([G * s * math.cos(azimuth), G * s * math.sin(azimuth), -G * math.cos(tilt)])
