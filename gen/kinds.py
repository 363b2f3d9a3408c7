"""The registry of problem kinds: what a spec describes, how it is read, how it is built.

A spec's top-level keys pick its kind (the first kind in :data:`PROBLEM_KINDS` whose
``keys`` it has; ``rolling``, with no keys, is the default). Each kind names, as
``"module:function"`` references resolved when first used,

* ``reader(reader, data, text) -> spec`` in the spec layer (``gen.spec.*``): plain, typed data
  with the kind's ``kind`` tag, a subclass of :class:`gen.spec.SpecBase`;
* ``builder(spec, progress, force=False) -> (KernelModule, notes)`` in the generator layer,

and the CLI commands that apply to it. This module imports nothing of ``gen``: the spec layer
reads it to dispatch ``load_spec``, the generator layer to dispatch ``build_module``, and
neither imports the other (tests/test_imports.py). Adding a kind: ARCHITECTURE.md,
"Problem kinds".
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

# Commands apart from ``generate`` (which every kind has).
ANALYSIS = ("plan", "analyze", "describe")


@dataclass(frozen=True)
class ProblemKind:
    kind: str
    keys: tuple[str, ...]  # top-level keys that mark a spec of this kind (() for the default)
    reader: str  # "gen.spec.<module>:<function>"
    builder: str  # "<module>:<function>" in the generator layer
    commands: tuple[str, ...]  # the nhgen commands besides generate that take it
    doc: str

    def read(self, reader, data, text):
        return _resolve(self.reader)(reader, data, text)

    def build(self, spec, progress=None, force=False):
        return _resolve(self.builder)(spec, progress, force=force)


PROBLEM_KINDS = {kind.kind: kind for kind in (
    ProblemKind("fields", ("system",), "gen.spec.fields:read_fields_spec", "gen.pipeline:fields_module",
                ANALYSIS, "a driftless system given by its vector fields (system:)"),
    ProblemKind("regrasp", ("regrasp",), "gen.spec.regrasp:read_regrasp_spec",
                "gen.pipeline:regrasp_kernel_module", ("regrasp",),
                "a planar n-R arm or a spatial 6-axis arm (preset or DH rows) tossing an object and catching it at a "
                "new grasp (regrasp:)"),
    ProblemKind("grasp", ("grasp",), "gen.spec.grasp:read_grasp_spec", "gen.grasp:build_module",
                ("analyze", "gait"), "fingers holding one object, breaking and making contact (grasp:)"),
    ProblemKind("contact_dynamics", ("contact_dynamics",), "gen.spec.contactdyn:read_contact_dynamics_spec",
                "gen.contactdyn:build_module", ("simulate",), "a planar arm, a free body and frictional contacts, time-stepped (contact_dynamics:)"),
    ProblemKind("throw", ("throw",), "gen.spec.throw:read_throw_spec", "gen.throw:build_module", ("throw",),
                "a planar arm throwing a ball that rolls between two fingers until it leaves (throw:)"),
    ProblemKind("rolling", (), "gen.spec.rolling:read_rolling_spec", "gen.pipeline:rolling_module",
                ANALYSIS, "an object and fingers rolling on each other (object:, fingers:)"),
)}


def recognise(data: dict) -> ProblemKind:
    """The kind of a spec from its top-level mapping: the first whose keys it has, else the
    default (the kind without keys)."""
    for kind in PROBLEM_KINDS.values():
        if kind.keys and any(key in data for key in kind.keys):
            return kind
    return next(kind for kind in PROBLEM_KINDS.values() if not kind.keys)


def kind_of(spec) -> ProblemKind:
    """The registry entry of a loaded spec (by its ``kind`` tag)."""
    return PROBLEM_KINDS[spec.kind]


def kind_for_command(command: str) -> ProblemKind | None:
    """The first kind that takes ``command`` (e.g. ``regrasp``), or None."""
    return next((kind for kind in PROBLEM_KINDS.values() if command in kind.commands), None)


_RESOLVED: dict[str, object] = {}


def _resolve(reference: str):
    if reference not in _RESOLVED:
        module, _, name = reference.partition(":")
        _RESOLVED[reference] = getattr(importlib.import_module(module), name)
    return _RESOLVED[reference]
