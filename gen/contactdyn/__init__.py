"""Contact-mode dynamics (Robotics 2010, chapter A): a planar arm, a free body and frictional
contacts → the time-stepping kernels of eqs. (41)–(49).

    from gen.contactdyn import build_module     # the builder of the contact_dynamics kind
    module, notes = build_module(spec)          # KernelModule; run time: gen.planners.hybrid

:mod:`gen.contactdyn.model` derives the model (reusing :func:`gen.dynamics.planar_arm`),
:mod:`gen.contactdyn.kernels` lists the kernels.
"""

from __future__ import annotations

import dataclasses

from .kernels import contact_module, step_block_layout
from .model import ContactModel, contact_model

__all__ = ["ContactModel", "build_module", "contact_model", "contact_module"]


def build_module(spec, progress=None, force=False):
    """``(KernelModule, notes)`` of a ``contact_dynamics:`` spec (the kind's builder, gen.kinds)."""
    from ..ir import NameClash
    from ..pipeline import _located_clash, spec_hash

    say = progress or (lambda message: None)
    problem = spec.contact
    say("deriving the contact dynamics" + (f" of a planar {len(problem.arm.links)}-R arm and a {problem.body.shape}"
                                            if problem.arm else f" of a {problem.body.shape}"))
    model = contact_model(problem)
    arm = problem.arm
    n = len(arm.links) if arm else 0
    constants = {
        "CONTACTS": model.contacts,
        "CONTACT_KINDS": model.kinds,
        "MU": tuple(None if s is None else s.name for s in model.mu),
        "FACE_LENGTH": model.face_length,
        "N_ARM": n,
        "BODY_STATE": tuple(s.name for s in model.xi[n:]),
        "DT": model.dt.name,
        "Q_MIN": arm.q_min if arm else (),
        "Q_MAX": arm.q_max if arm else (),
        "TAU_MIN": arm.tau_min if arm else (),
        "TAU_MAX": arm.tau_max if arm else (),
        "TASK": dataclasses.asdict(problem.task) if problem.task else None,
        "STEP_BLOCKS": tuple((name, shape) for name, shape, _ in step_block_layout(model)),
    }
    description = spec.description or (f"Contact dynamics: {len(model.contacts)} contacts "
                                       f"({', '.join(model.contacts)}), {model.N} generalised coordinates")
    try:
        return contact_module(spec.name, model, spec_hash(spec.source_text), description, constants), ()
    except NameClash as clash:
        raise _located_clash(spec, clash) from None
