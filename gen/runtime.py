"""Import generated kernel modules by folder, without touching ``sys.path``.

    from gen.runtime import load_kernels
    k = load_kernels("generated/sphere_on_sphere")          # numpy_kernels.py
    G = k.vector_fields(x)                                   # (..., n, m)

The folder's ``manifest.json`` says which file each backend wrote and how it is loaded
(``outputs``); without a manifest (or an older one) the conventional ``<backend>_kernels.py``
is imported.

The planners run on whichever module they are given; :func:`planner_kernels` makes the
choice the CLI commands that plan make, once:

    choice = planner_kernels("generated/sphere_on_sphere", "auto")
    choice.module, choice.backend, choice.message   # the c module when built, else numpy

``auto`` takes the compiled ``c`` output when the folder's manifest lists it and its
library builds (or is cached), else the numpy one and says why; ``numpy`` and ``c`` force
one (``c`` raises :class:`KernelChoiceError` when it cannot be had). This module imports nothing of the generator (no sympy, no jinja2), and
generated modules themselves import only numpy or casadi.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path


def _load_python_module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


# How a backend's output is loaded: loader name (gen.backends.Backend.loader) → function of
# (path of the entry file, module name).
LOADERS = {"python_module": _load_python_module}


def _manifest_entry(folder: Path, backend: str):
    """``(file name, loader)`` of ``backend`` from the folder's manifest, or None."""
    try:
        data = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
        out = data["outputs"][backend]
        return str(out["entry"]), str(out["loader"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def load_kernels(folder, backend: str = "numpy"):
    """Import the ``backend`` output of generated folder ``folder`` as a fresh module."""
    folder = Path(folder)
    entry = _manifest_entry(folder, backend)
    file, loader = entry if entry is not None else (f"{backend}_kernels.py", "python_module")
    if loader not in LOADERS:
        raise ValueError(f"{folder / 'manifest.json'}: backend {backend!r} needs loader {loader!r}, "
                         f"which this nhgen does not have (known: {', '.join(sorted(LOADERS))})")
    path = folder / file
    if Path(file).is_absolute() or ".." in Path(file).parts:
        raise ValueError(f"{folder / 'manifest.json'}: backend {backend!r} names {file!r}, not a file of the folder")
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: run `nhgen generate` on its spec first")
    name = f"nhgen_generated_{folder.resolve().name}_{backend}"
    return LOADERS[loader](path, name)


KERNEL_CHOICES = ("auto", "numpy", "c")


class KernelChoiceError(ValueError):
    """The asked-for kernels cannot be loaded (``--kernels c`` without a built c output)."""


@dataclass(frozen=True)
class KernelChoice:
    """What :func:`planner_kernels` chose: ``module`` (the loaded kernels), ``backend``
    (``"c"`` or ``"numpy"``) and ``message``, one line saying which and why."""

    module: object
    backend: str
    message: str


def _compiled(module) -> bool:
    """True when a loaded c module runs its C library (not its numpy fallback)."""
    flag = getattr(module, "compiled", None)
    return bool(flag()) if callable(flag) else getattr(module, "_LIB", None) is not None


def planner_kernels(folder, choice: str = "auto") -> KernelChoice:
    """The kernels the planners run on, for generated folder ``folder``.

    ``choice``: ``"auto"`` — the ``c`` output when the manifest lists it and its library
    builds, else ``numpy``; ``"numpy"``; or ``"c"`` (raises :class:`KernelChoiceError` when the
    folder has no c output or its library does not build). A failed build is reported in
    ``message``, not as a warning.
    """
    folder = Path(folder)
    if choice not in KERNEL_CHOICES:
        raise KernelChoiceError(f"unknown kernels {choice!r}; expected {', '.join(KERNEL_CHOICES)}")
    if choice == "numpy":
        return KernelChoice(load_kernels(folder, "numpy"), "numpy", "kernels: numpy (asked for)")
    why = None
    if _manifest_entry(folder, "c") is None:
        why = (f"{folder} has no c output (generate it with --backend numpy,casadi,c for the "
               f"compiled planners)")
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a failed build: said below instead
            module = load_kernels(folder, "c")
        if _compiled(module):
            path = (getattr(module, "BUILD_INFO", None) or {}).get("path", "?")
            return KernelChoice(module, "c", f"kernels: compiled C ({path})")
        error = (getattr(module, "BUILD_ERROR", None) or "unknown reason").strip().splitlines()
        why = f"the C library did not build: {error[0] if error else 'unknown reason'}"
    if choice == "c":
        raise KernelChoiceError(f"--kernels c: {why}")
    return KernelChoice(load_kernels(folder, "numpy"), "numpy", f"kernels: numpy ({why})")
