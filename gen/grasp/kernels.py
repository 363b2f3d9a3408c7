"""Kernels of a grasp: the bottom stratum's system (``vector_fields``, ``rhs``, domain,
forms, as a rolling module), then per stratum ``vector_fields_<S>`` with the column labels in
``STRATA``, ``lift_fields`` (column i lifts finger i), ``extended_fields`` (eq. (14)), the
CFS equations ``phall_rhs_m<m>`` of the fingers' extended systems (see ``FINGER_LIE``) and each
finger's block of the extended fields ``finger_fields_<f>``."""

from __future__ import annotations

import time

import sympy

from ..assemble import system_module
from ..contact import ControlSystem
from ..geometry.surface import bind_abstract
from ..ir import Kernel, KernelModule, ModuleMetadata
from .system import build_grasp_system


def _hash(text):
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _value(expr, gs) -> float:
    return float(sympy.N(sympy.sympify(expr).subs({s: sympy.Float(v) for s, v in gs.params.items()})))


def bottom_system(gs) -> ControlSystem:
    """S_B as a :class:`ControlSystem` over the grasp's whole state (the rolling assembler's input)."""
    c, b = gs.contacts, gs.bottom
    return ControlSystem(gs.name, gs.states, b.inputs, gs.params, b.fields, c.forms, c.domain,
                         c.contacts, c.convention, c.abstract, gs.boxes)


def build_module(spec, progress=None, force=False):
    """``(KernelModule, notes)`` of a ``grasp:`` spec (the builder of the ``grasp`` kind)."""
    say = progress or (lambda message: None)
    start = time.perf_counter()
    gs = build_grasp_system(spec, progress)
    say(f"stratified system: {len(gs.strata)} strata, {gs.n} states "
        f"({time.perf_counter() - start:.1f} s)")
    system = bottom_system(gs)
    say("assembling the kernels of S_B")
    module = system_module(system, _hash(spec.source_text), spec.description or "", None, None, "grasp",
                           ModuleMetadata(convention=system.convention), progress)
    x, p = module.kernels[0].args
    kernels = list(module.kernels)

    def make(name, matrix, shape, doc):
        entries, definitions = bind_abstract(list(matrix), system.abstract)
        return Kernel(name, (x, p), sympy.Matrix(matrix.rows, matrix.cols, entries), shape, "G", doc,
                      tuple(definitions), checks_domain=True)

    for s in gs.strata:
        say(f"kernels of stratum {s.name}")
        kernels.append(make(f"vector_fields_{s.name}", s.fields, (gs.n, len(s.inputs)),
                            f"Vector fields of stratum {s.name} (in contact: {', '.join(s.stratum.contacts)}"
                            + (f"; lifted: {', '.join(s.stratum.lifted)}" if s.stratum.lifted else "")
                            + f"): columns labelled by STRATA[{s.name!r}]['inputs']. "
                            f"Shape (..., {gs.n}, {len(s.inputs)})."))
    lift = sympy.Matrix.hstack(*[gs.lifts[f] for f in gs.fingers])
    kernels.append(make("lift_fields", lift, (gs.n, len(gs.fingers)),
                        "Lift fields: column i is ∂/∂h of finger FINGERS[i] (it leaves the stratum "
                        f"where that finger touches; its negative lowers it). Shape (..., {gs.n}, "
                        f"{len(gs.fingers)})."))
    from .extended import extended_system

    def make_cfs(name, args, matrix, shape, doc):
        return Kernel(name, args, matrix, shape, "hdot", doc)

    ext = extended_system(gs, spec, progress=progress)
    kernels.append(make("extended_fields", ext.fields, (gs.n, len(ext.labels)),
                        "Extended stratified system on S_B (Goodwine n.d.-a, eq. (14)): columns labelled by "
                        "EXTENDED_FIELDS — S_B's fields, chosen fields of higher strata ('S:input'), "
                        f"then Lie brackets (fictitious inputs). Shape (..., {gs.n}, {len(ext.labels)})."))
    finger_lie, cfs = finger_cfs(ext, gs, {f.name: f.contact for f in spec.fingers}, make_cfs, progress)
    kernels += cfs
    for i, finger in enumerate(gs.fingers):
        # a finger's fields act on its own contact rows only: the planners flow them on those
        basis = finger_lie[finger]["basis"]
        block = ext.fields[5 * i:5 * i + 5, [ext.labels.index(label) for label in basis]]
        kernels.append(make(f"finger_fields_{finger}", block, (5, len(basis)),
                            f"Finger {finger}'s extended fields on its own contact coordinates "
                            f"({', '.join(s.name for s in gs.states[5 * i:5 * i + 5])}; the other rows of "
                            f"these EXTENDED_FIELDS columns are zero): columns FINGER_LIE[{finger!r}]['basis']. "
                            f"Shape (..., 5, {len(basis)})."))
    strata = {s.name: {"contacts": list(s.stratum.contacts), "lifted": list(s.stratum.lifted),
                       "inputs": list(s.inputs)} for s in gs.strata}
    constants = {**module.constants, "FINGERS": list(gs.fingers), "STRATA": strata,
                 "MIN_CONTACTS": spec.min_contacts,
                 "EXTENDED_FIELDS": list(ext.labels), "EXTENDED_REAL": ext.real,
                 "EXTENDED_DIMENSION": ext.dimension,
                 "FRICTION": _value(spec.friction, gs), "TORSION": _value(spec.torsion, gs),
                 "CONTACT_MODELS": {f.name: f.contact for f in spec.fingers},
                 "OBJECT_SURFACE": spec.object.kind, "FINGER_LIE": finger_lie,
                 "FINGERTIP_RADII": {f.name: (_value(f.surface.shape["radius"], gs) if f.surface.kind == "sphere"
                                              else None) for f in spec.fingers},
                 "GAIT": {"station_angle_deg": _value(spec.station_angle, gs),
                          "lift_height": _value(spec.lift_height, gs),
                          "segment_angle_deg": _value(spec.segment_angle, gs)}}
    module = KernelModule(module.name, module.description, module.state, module.inputs, module.params,
                          module.domain, tuple(kernels), module.spec_hash, module.metadata, constants,
                          kind="grasp")
    return module, ()


def finger_cfs(ext, gs, models, make_cfs, progress=None):
    """``(FINGER_LIE, kernels)``: per finger the generators of its extended system (its S_B
    rolling inputs, then its higher-strata inputs, as EXTENDED_FIELDS labels) and its basis
    (those generators, then its brackets), the P. Hall basis of depth 2 on its generators
    and the BASIS_INDEX of its basis there; one ``phall_rhs_m<m>`` kernel (the CFS equation
    ḣ = A(h) v, gen.lie.cfs) per number m of generators.

    A finger's extended fields act on its own five contact coordinates only and depend on
    them only, so each finger's CFS equation is that of its own free nilpotent algebra (the
    pose's fields commute with every finger's)."""
    from ..contact.models import input_names
    from ..ir import AUXILIARY, Argument
    from ..lie.cfs import cfs_matrix
    from ..lie.hall import HallBasis
    from ..symbols import symbol
    from .system import LIFTED_MODEL

    out, kernels = {}, {}
    for finger in gs.fingers:
        rolling = {f"{name}_{finger}" for name in input_names(models[finger], False)}
        lifted = {f"{name}_{finger}" for name in LIFTED_MODEL}
        generators = [label for label in ext.labels[:ext.real] if label in rolling]
        generators += [label for label in ext.labels[:ext.real] if label.split(":")[-1] in lifted and ":" in label]
        names = [label.split(":")[-1] for label in generators]
        brackets = [label for label in ext.labels[ext.real:]
                    if label[0] == "[" and all(part in names for part in label[1:-1].split(","))]
        basis = HallBasis(len(generators), 2)
        index = list(range(len(generators)))
        for label in brackets:
            left, right = label[1:-1].split(",")
            index.append(basis.find(f"[g{names.index(left) + 1},g{names.index(right) + 1}]"))
        m = len(generators)
        out[finger] = {"generators": generators, "basis": generators + brackets,
                       "hall_basis": list(basis.labels), "basis_index": index, "phall_rhs": f"phall_rhs_m{m}"}
        if m not in kernels:
            h = Argument("h", tuple(symbol(f"h{i + 1}") for i in range(len(basis))),
                         "backward P. Hall coordinates, last axis in FINGER_LIE[f]['hall_basis'] order", AUXILIARY)
            v = Argument("v", tuple(symbol(f"v{i + 1}") for i in range(len(basis))),
                         "fictitious inputs, last axis in FINGER_LIE[f]['hall_basis'] order (zero outside "
                         "its basis_index)", AUXILIARY)
            A = cfs_matrix(basis, h.symbols, progress)
            kernels[m] = make_cfs(
                f"phall_rhs_m{m}", (h, v), A * sympy.Matrix(v.symbols), (len(basis),),
                f"Chen–Fliess–Sussmann equation ḣ = A(h) v of S = e^{{h_s B_s}} ⋯ e^{{h_1 B_1}} in the free "
                f"nilpotent Lie algebra of order 2 on {m} generators (a finger's extended system, "
                f"FINGER_LIE; docs/theory.md §5). Shape (..., {len(basis)}).")
    return out, list(kernels.values())
