"""Number formats of the report: angles that keep their significant digits (a 0.004° window
is not 0.00) and face lists that stay short.  Degrees in, text out."""
from __future__ import annotations

import math


def deg(x: float | None, dash: str = "—") -> str:
    """An angle or angle difference in degrees: two decimals from 1° up, three significant
    digits below (0.125, 0.004, 0.0001), '0' for zero and ``dash`` for None."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return dash
    if x == 0:
        return "0"
    if abs(x) >= 1:
        return f"{x:.2f}"
    decimals = 2 - math.floor(math.log10(abs(x)))
    text = f"{x:.{decimals}f}"
    return text.rstrip("0").rstrip(".") if decimals > 2 else text


def faces(ids, limit: int = 8) -> str:
    """'{0, 3, 5}', or '{0, 3, …} (12 faces)' beyond ``limit``."""
    ids = list(ids)
    more = f", …}} ({len(ids)} faces)" if len(ids) > limit else "}"
    return "{" + ", ".join(map(str, ids[:limit])) + more


def share(p: float | None, dash: str = "—") -> str:
    """A probability as a percentage with four significant digits ('99.93 %', '0.003107 %'),
    '< 0.0001 %' below that, ``dash`` for None."""
    if p is None:
        return dash
    value = 100 * p
    if value == 0 or value >= 1e-4:
        return f"{value:.4g} %"
    return "< 0.0001 %"


def seconds(s: float | None, dash: str = "—") -> str:
    """A duration in seconds: '38 s', '0.5 s', '1,234 s'."""
    if s is None:
        return dash
    return f"{s:,.0f} s" if s >= 10 else f"{s:.3g} s"


#: What a repetition count of None means (markov.LIMIT: the chain needs more than 2**40
#: wobbles to settle with the feeder's probability).
NEVER = "more than 10¹²"


def times(n: int | None) -> str:
    """'once', '19 times', or 'more than 10¹² times' (a step that practically never settles)."""
    return f"{NEVER} times" if n is None else "once" if n == 1 else f"{n} times"


def wobbles(n: int | None) -> str:
    """'1 wobble', '19 wobbles', or 'more than 10¹² wobbles'."""
    return f"{NEVER} wobbles" if n is None else f"{n} wobble" + ("" if n == 1 else "s")
