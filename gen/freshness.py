"""What a generated folder depends on, whether it is stale, and ``generate --check`` / ``--prune``.

A folder ``<out>/<name>/`` is fresh when its ``manifest.json`` records

* ``spec_sha256``: the sha256 of the spec's text;
* ``generator_version``: ``gen.__version__``;
* ``output_version``: :data:`OUTPUT_VERSION`, a number bumped *by hand*, by convention, in the
  commit that changes what the derivation code (gen/spec, geometry, contact, lie, triangular,
  dynamics, regrasp, assemble, ir, emit) emits for an unchanged spec and unchanged templates
  (the goldens' diff in that commit shows it is needed);
* ``templates_sha256``: the sha256 of the template files the recorded backends render
  (the shared ``templates/*.j2``, then ``templates/<backend>/**``, backends and files in sorted order, each as its relative path,
  a NUL, its bytes, a NUL).

All four equal to today's values: fresh. The templates are hashed because a template edit
changes every output but nothing else in the manifest; the derivation code is *not* hashed,
because a refactor there (most commits) would otherwise churn every golden manifest without
changing a kernel. ``nhgen plan`` / ``nhgen regrasp`` regenerate a stale folder and say why.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from .fingerprint import OUTPUT_VERSION, dependencies, templates_hash  # noqa: F401  (re-exported)


def stale_reason(spec, folder) -> str | None:
    """Why ``folder`` (``<out>/<spec.name>``) must be regenerated for ``spec``, or None if fresh."""
    from . import __version__
    from .pipeline import spec_hash

    folder = Path(folder)
    manifest = folder / "manifest.json"
    if not manifest.is_file():
        return f"{folder} has no manifest.json"
    try:
        data = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return f"{manifest} is not readable JSON"
    if not isinstance(data, dict):
        return f"{manifest} is not an nhgen manifest"
    if data.get("spec_sha256") != spec_hash(spec.source_text):
        return f"{spec.path} changed since {folder} was written"
    if data.get("generator_version") != __version__:
        return (f"the generator version changed ({data.get('generator_version')} → {__version__}) "
                f"since {folder} was written")
    if data.get("output_version") != OUTPUT_VERSION:
        return (f"the generator's output version changed ({data.get('output_version')} → {OUTPUT_VERSION}) "
                f"since {folder} was written")
    backends = data.get("backends") or ["numpy", "casadi"]
    if data.get("templates_sha256") != templates_hash(backends):
        return f"templates changed since {folder} was written"
    return None


def recorded_backends(folder) -> tuple:
    """The backends the folder's manifest says were generated (those this nhgen knows), in
    their recorded order; the defaults (numpy, casadi) without a readable manifest."""
    from .backends import BACKENDS, DEFAULT_BACKENDS

    try:
        names = json.loads((Path(folder) / "manifest.json").read_text(encoding="utf-8"))["backends"]
        known = tuple(name for name in names if isinstance(name, str) and name in BACKENDS)
    except (OSError, ValueError, KeyError, TypeError):
        known = ()
    return known or tuple(DEFAULT_BACKENDS)


def ensure_fresh(spec, spec_path, out_root, notify=None, progress=None) -> Path:
    """``<out_root>/<spec.name>``, (re)generated first when missing or stale — with the backends
    it was generated with (:func:`recorded_backends`: a folder made with ``--backend
    numpy,casadi,c`` keeps its compiled kernels), numpy and casadi for a new folder.

    ``notify(message)`` hears why (unless the folder simply does not exist yet) and the
    "generating …" line; None: silent.
    """
    from .emit import write_tree_atomic
    from .pipeline import generate

    folder = Path(out_root) / spec.name
    reason = stale_reason(spec, folder)
    if reason is not None:
        if notify and (folder / "manifest.json").is_file():
            notify(f"{reason}: regenerating")
        if notify:
            notify(f"generating {spec_path} → {folder}/")
        result = generate(spec_path, recorded_backends(folder), progress)
        write_tree_atomic(folder, result.files)
    return folder


# -- generate --check / --prune ---------------------------------------------------------------


def _diff(old: str, new: str, name: str) -> str:
    import difflib

    return "".join(difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                        f"{name} (on disk)", f"{name} (would be generated)"))


def check_outputs(results, out_root) -> list:
    """The report lines (diffs, "… differs", "… would be removed") of what writing ``results``
    (GeneratedModules) under ``out_root`` would change; [] when up to date. Writes nothing."""
    out_root = Path(out_root)
    lines = []
    for result in results:
        folder = out_root / result.name
        # __pycache__ appears when the kernels are imported; it is not an output.
        on_disk = ({p.name for p in folder.iterdir() if p.name != "__pycache__"}
                   if folder.is_dir() else set())
        for name, text in sorted(result.files.items()):
            path = folder / name
            old = path.read_text(encoding="utf-8") if path.is_file() else ""
            if old != text:
                lines.append(_diff(old, text, str(path)) or f"{path}: differs\n")
        for extra in sorted(on_disk - set(result.files)):
            lines.append(f"{folder / extra}: would be removed\n")
    return lines


def is_output(folder) -> bool:
    """True for a folder nhgen wrote: it holds a manifest.json saying ``"generator": "nhgen"``."""
    try:
        data = json.loads((Path(folder) / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("generator") == "nhgen"


def stray_folders(out_root, names) -> tuple:
    """``(outputs, others)``: folders under ``out_root`` that none of ``names`` produces, split into
    nhgen outputs (``--prune`` removes them) and anything else (never touched)."""
    out_root = Path(out_root)
    if not out_root.is_dir():
        return [], []
    outputs, others = [], []
    for folder in sorted(out_root.iterdir()):
        if not folder.is_dir() or folder.name in names or folder.name.startswith(".") or folder.name == "__pycache__":
            continue
        (outputs if is_output(folder) else others).append(folder)
    return outputs, others


def prune(folders) -> None:
    for folder in folders:
        shutil.rmtree(folder)
