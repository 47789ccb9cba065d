"""Import a file under scripts/ as a module, for tests of a benchmark's parts."""
from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[2] / 'scripts'


def load_script(name: str) -> ModuleType:
    """scripts/NAME.py, loaded fresh (scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
