"""Parts-feeder design analyzer: which faces a tilting table can orient a part onto, and how.

Implements Erdmann, Mason & Vanecek, "Mechanical Parts Orienting: The Case of a
Polyhedron on a Table" (Algorithmica 1993) for catalogs of part meshes.
"""
__version__ = "0.2.0"

from .analyze import PartPlan, PlanParams, Target, analyze_part  # noqa: E402
from .errors import AnalyzerError, GeometryError, MeshError  # noqa: E402
from .probability import drop_distribution, wobble_kernel  # noqa: E402
from .strategy import Strategy  # noqa: E402
from .yields import best_yields, cycle_yields  # noqa: E402

__all__ = [
    "AnalyzerError", "GeometryError", "MeshError", "PartPlan", "PlanParams", "Strategy", "Target",
    "analyze_part", "best_yields", "cycle_yields", "drop_distribution", "wobble_kernel", "__version__",
]
