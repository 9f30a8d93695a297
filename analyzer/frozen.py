"""Read-only numpy arrays for the planner's frozen records.

``dataclass(frozen=True)`` stops rebinding a field, not writing into an array it holds;
the records promise immutable results (a cached plan must not be edited by whoever reads
it), so their arrays are made read-only when the record is built.
"""
from __future__ import annotations

from dataclasses import fields

import numpy as np


def readonly(a: np.ndarray) -> np.ndarray:
    """``a`` with its write flag cleared (the same object; views of it stay writable
    only if they were made before)."""
    a.setflags(write=False)
    return a


class ReadOnlyArrays:
    """Mixin for frozen dataclasses: every numpy array held by a field, directly or in a
    tuple, is made read-only after construction."""

    def __post_init__(self):
        for name in _field_names(type(self)):
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                readonly(value)
            elif isinstance(value, tuple):
                for item in value:
                    if isinstance(item, np.ndarray):
                        readonly(item)


#: Each record class's field names (``dataclasses.fields`` builds its list anew per call,
#: and a plan builds a few dozen records).
_FIELDS: dict = {}


def _field_names(cls) -> tuple:
    names = _FIELDS.get(cls)
    if names is None:
        names = _FIELDS[cls] = tuple(f.name for f in fields(cls))
    return names
