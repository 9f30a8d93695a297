"""A script of validation/ loaded as a module, for the tests that run its small versions."""
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

VALIDATION = Path(__file__).resolve().parent.parent / "validation"


def load_script(name: str) -> ModuleType:
    """validation/<name>.py as the module ``name``."""
    spec = importlib.util.spec_from_file_location(name, VALIDATION / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (dataclasses look their module up there)
    spec.loader.exec_module(module)
    return module
