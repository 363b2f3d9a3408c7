"""Atomic, deterministic writing of a generated tree.

Every file of an output folder is written into a fresh temporary sibling folder first; the
old folder is swapped out only when all files are complete, so a failure at any point
leaves the previous outputs untouched.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def write_tree_atomic(target: Path, files: dict[str, str]) -> None:
    """Replace folder ``target`` by exactly ``files`` (relative name → text)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(staging, 0o777 & ~umask)  # mkdtemp makes 0700; outputs are ordinary folders
    try:
        for name, text in sorted(files.items()):
            path = staging / name
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        old = None
        if target.exists():
            old = target.with_name(f".{target.name}.old")
            if old.exists():
                shutil.rmtree(old)
            os.replace(target, old)
        try:
            os.replace(staging, target)
        except BaseException:
            if old is not None:
                os.replace(old, target)
            raise
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
