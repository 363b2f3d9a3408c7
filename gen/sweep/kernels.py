"""Generated kernels on the workers: by their module folder, never pickled.

A loaded kernel module cannot travel to a worker process (it is a module). A task carries a
:class:`KernelRef` instead — the folder of the generated module (``<DIR>/<name>/``), the
backend and the sha256 of the backend's entry file — and the worker imports the module with
:func:`gen.runtime.load_kernels` on first use (cached per process). So the workers need
nhgen installed (``gen.runtime``, numpy; casadi only for the casadi backend) and the
folder readable *at the same path*: on a LocalCluster that is always so; on a remote
cluster put the generated folder on a shared file system (or copy it to the same path on
every worker host). A worker whose file differs from the client's (another version at the
same path) refuses with a clear error instead of computing something else.
"""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

__all__ = ["KernelRef", "kernel_ref"]

_LOADED: dict = {}  # (folder, backend, sha256) → module, per worker process


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _backend_of(folder: Path, file_name: str) -> str:
    """The backend whose entry file is ``file_name``, from the folder's manifest (else the
    conventional ``<backend>_kernels.py`` name)."""
    try:
        outputs = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))["outputs"]
        for backend, out in outputs.items():
            if out.get("entry") == file_name:
                return backend
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    if file_name.endswith("_kernels.py"):
        return file_name[: -len("_kernels.py")]
    raise ValueError(f"{folder / file_name} is not the entry file of a generated backend")


@dataclass(frozen=True)
class KernelRef:
    """Where a worker finds a generated module: ``folder`` (absolute), ``backend``, and the
    ``sha256`` of the entry file the client loaded."""

    folder: str
    backend: str
    file: str
    sha256: str

    def load(self):
        """The module (imported once per process); RuntimeError if the file is missing or is
        not the client's."""
        key = (self.folder, self.backend, self.sha256)
        if key not in _LOADED:
            from gen.runtime import load_kernels

            path = Path(self.folder) / self.file
            if not path.is_file():
                raise RuntimeError(f"this worker has no {path}: the workers need the generated folder at the "
                                   "same path as the client (a shared file system)")
            if _sha256(path) != self.sha256:
                raise RuntimeError(f"{path} on this worker differs from the client's (sha256 mismatch): "
                                   "regenerate or copy the same folder to every worker")
            module = load_kernels(self.folder, self.backend)
            build = getattr(module, "build", None)
            if callable(build):  # the c backend: build (or find in the cache) its library here,
                build()          # and keep to the worker's one thread (its kernels take threads=)
                module = _OneThread(module)
            _LOADED[key] = module
        return _LOADED[key]


class _OneThread:
    """A compiled module whose kernels run on the calling thread only (``threads=1``): a
    worker process has one thread, and the workers already use the machine's cores."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        value = getattr(self._module, name)
        if name in getattr(self._module, "KERNELS", ()):
            return functools.partial(value, threads=1)
        return value


def kernel_ref(module) -> KernelRef:
    """The :class:`KernelRef` of a module loaded by :func:`gen.runtime.load_kernels`."""
    path = Path(getattr(module, "__file__", "") or "")
    if not path.is_file():
        raise ValueError(f"{module!r} has no file on disk: load generated kernels with gen.runtime.load_kernels")
    path = path.resolve()
    return KernelRef(str(path.parent), _backend_of(path.parent, path.name), path.name, _sha256(path))
