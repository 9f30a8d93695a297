"""Read-only numpy arrays for the planner's frozen records.

``dataclass(frozen=True)`` stops rebinding a field, not writing into an array it holds;
the records promise immutable results (a cached plan must not be edited by whoever reads
it), so their arrays are made read-only when the record is built.
"""
from __future__ import annotations

from dataclasses import fields
from operator import attrgetter

import numpy as np


class ReadOnlyArrays:
    """Mixin for frozen dataclasses: every numpy array held by a field, directly or in a
    tuple, is made read-only after construction."""

    def __post_init__(self):
        for value in _field_values(type(self))(self):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            elif isinstance(value, tuple):
                for item in value:
                    if isinstance(item, np.ndarray):
                        item.setflags(write=False)


#: Per record class, a getter of all its fields' values at once (``dataclasses.fields``
#: builds its list anew per call, and a plan builds a few dozen records).
_GETTERS: dict = {}


def _field_values(cls):
    """The function giving a record's field values as a tuple (one attrgetter call)."""
    getter = _GETTERS.get(cls)
    if getter is None:
        names = [f.name for f in fields(cls)]
        if len(names) > 1:
            getter = attrgetter(*names)
        else:  # attrgetter of one name gives the value itself, not a tuple
            getter = lambda obj: tuple(getattr(obj, n) for n in names)  # noqa: E731
        _GETTERS[cls] = getter
    return getter
