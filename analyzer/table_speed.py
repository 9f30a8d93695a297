"""How slowly the table must tilt for the dynamic model to apply (docs/theory.md, "The
table's speed").

The dynamic model holds the table still while a part falls and rocks to rest: it is right
when the tilt hardly changes meanwhile.  A part that is still rocking while the table keeps
tilting can be carried on, over corners, to faces the model does not allow
(validation/README.md: polytope C's escapes at 2 s ramps).  Motion under gravity depends on
the part's size only through its natural time T0 = sqrt(d / g), d the hull's bounding-box
diagonal, so the condition is a cosine ramp (up, and as long back) of at least
``MIN_RAMP_T0`` natural times.  That number is measured, not derived: of the ramps
measured at the simulator's 1 m diagonal, the shortest at which the random polytopes of the
replay table all stayed within the model (validation/README.md, "The table's speed"; the
L-bracket stays within it at no speed, for another cause).

Pure: lengths in the mesh's units, ``units`` naming them; seconds.
"""
from __future__ import annotations

import math

#: Standard gravity (m/s^2; also the simulator's).
G = 9.81
#: The validated ramp: cosine ramps of this many seconds at the simulator's bounding-box
#: diagonal of VALIDATED_SIZE_M metres (analyzer.simulate's SimSettings.size).
VALIDATED_RAMP_S = 20.0
VALIDATED_SIZE_M = 1.0
#: The shortest ramp, in natural times sqrt(d / g), at which the simulator was found to
#: follow the dynamic model: 20 s at 1 m is 62.6 of them.
MIN_RAMP_T0 = VALIDATED_RAMP_S / math.sqrt(VALIDATED_SIZE_M / G)

#: Length units (lower case, as a catalog may spell them) in metres.
UNITS_M = {**dict.fromkeys(("m", "metre", "metres", "meter", "meters"), 1.0),
           **dict.fromkeys(("cm", "centimetre", "centimetres", "centimeter", "centimeters"), 1e-2),
           **dict.fromkeys(("mm", "millimetre", "millimetres", "millimeter", "millimeters"), 1e-3),
           **dict.fromkeys(("um", "µm", "micron", "microns", "micrometre", "micrometres", "micrometer",
                            "micrometers"), 1e-6),
           **dict.fromkeys(("in", "inch", "inches"), 0.0254),
           **dict.fromkeys(("ft", "foot", "feet"), 0.3048)}


def unit_metres(units: str | None) -> float | None:
    """The length of one mesh unit in metres, or None when ``units`` is unset or not a
    length unit this module knows (``UNITS_M``)."""
    if units is None:
        return None
    return UNITS_M.get(units.strip().lower())


def table_speed(diagonal: float, units: str | None) -> dict:
    """The document's ``table_speed`` of a part whose hull's bounding-box diagonal is
    ``diagonal`` mesh units: ``min_ramp_t0`` (natural times), and in seconds, when the
    units are known, ``natural_time_s`` (sqrt(d / g)), ``min_ramp_s`` (the shortest ramp up,
    and as long back) and ``min_wobble_s`` (two such ramps: the least a wobble can take);
    None where the units are not known."""
    metre = unit_metres(units)
    t0 = None if metre is None else math.sqrt(diagonal * metre / G)
    ramp = None if t0 is None else MIN_RAMP_T0 * t0
    return {"units": units, "min_ramp_t0": _g(MIN_RAMP_T0), "natural_time_s": _g(t0), "min_ramp_s": _g(ramp),
            "min_wobble_s": _g(None if ramp is None else 2 * ramp)}


def natural_ramps(ramp_s: float, size_m: float) -> float:
    """A ramp of ``ramp_s`` seconds in natural times of a part ``size_m`` metres across."""
    return ramp_s / math.sqrt(size_m / G)


def replay_ramp_s(model: str, size_m: float, default_s: float) -> float:
    """The ramp a replay of a plan of ``model`` uses on a simulated part ``size_m`` metres
    across: the dynamic model's plans at the speed they are valid for (``MIN_RAMP_T0``), the
    quasi-static models' at ``default_s`` (their tips carry no momentum however slow)."""
    return MIN_RAMP_T0 * math.sqrt(size_m / G) if model == "dynamic" else default_s


def speed_problems(speed: dict | None, wobble_s: float) -> list:
    """The flag of a part whose plan needs ``speed`` (a ``table_speed`` record, None for
    the quasi-static models) on a feeder that takes ``wobble_s`` seconds a wobble:
    [(code, reason)]."""
    if speed is None or speed["min_wobble_s"] is None or wobble_s >= speed["min_wobble_s"]:
        return []
    return [("table_too_fast",
             f"a wobble of {wobble_s:g} s leaves at most {wobble_s / 2:g} s to tilt the table and as long to bring it "
             f"back; the dynamic model assumes the table hardly moves while the part falls and rocks, and it was "
             f"checked in the simulator at ramps of {speed['min_ramp_t0']:.3g} natural times sqrt(d/g), "
             f"{speed['min_ramp_s']:.3g} s for this part: set [feeder] wobble_s to at least "
             f"{speed['min_wobble_s']:.3g} s")]


def ramp_words(speed: dict) -> str:
    """How slowly to tilt, in words for an operator (a ``table_speed`` record)."""
    if speed["min_ramp_s"] is None:
        unknown = "the catalog's 'units' (--units) not given" if speed["units"] is None else \
            f"units {speed['units']!r} not a known length unit"
        return (f"tilt the table over at least {speed['min_ramp_t0']:.3g} natural times sqrt(d/g) and take as long "
                f"back (d the part's bounding-box diagonal; {unknown}, so not in seconds)")
    return (f"tilt the table over at least {speed['min_ramp_s']:.3g} s and take as long back "
            f"({speed['min_ramp_t0']:.3g} natural times sqrt(d/g) of {speed['natural_time_s']:.3g} s: the speed the "
            "dynamic model was checked at in the simulator)")


def _g(x: float | None) -> float | None:
    return None if x is None else float(f"{x:.6g}")
