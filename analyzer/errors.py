"""Errors the analyzer raises for bad input; each says what is wrong in words a user can act on."""


class AnalyzerError(Exception):
    """Base class: the input cannot be analysed (the message says why)."""


class MeshError(AnalyzerError):
    """The file cannot be read as a mesh (missing, empty, corrupt, not a mesh)."""


class GeometryError(AnalyzerError):
    """The mesh is read but is not a solid the planner can use (flat, degenerate, NaN)."""
