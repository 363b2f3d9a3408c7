"""Import generated kernel modules by folder, without touching ``sys.path``.

    from gen.runtime import load_kernels
    k = load_kernels("generated/sphere_on_sphere")          # numpy_kernels.py
    G = k.vector_fields(x)                                   # (..., n, m)

Generated modules themselves import only numpy or casadi.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

FILES = {"numpy": "numpy_kernels.py", "casadi": "casadi_kernels.py"}


def load_kernels(folder, backend: str = "numpy"):
    """Import ``<folder>/numpy_kernels.py`` (or ``casadi_kernels.py``) as a fresh module."""
    path = Path(folder) / FILES[backend]
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: run `nhgen generate` on its spec first")
    name = f"nhgen_generated_{Path(folder).resolve().name}_{backend}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
