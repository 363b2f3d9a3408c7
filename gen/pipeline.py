"""The whole path for one spec: load → derive → kernel IR → rendered files.

Functions here return text; writing is the separate, atomic step in ``gen.emit.write``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from . import __version__
from .assemble import system_module
from .contact import build_system
from .backends import BACKENDS, DEFAULT_BACKENDS
from .emit import render_files
from .emit.render import module_bodies
from .ir import KernelModule, ModuleMetadata, NameClash, TriangularInfo
from .kinds import kind_of
from .fingerprint import dependencies
from .spec import load_spec


@dataclass(frozen=True)
class GeneratedModule:
    """The files of one spec, ready to be written under ``generated/<name>/``."""

    name: str
    files: dict  # relative file name → text
    module: KernelModule
    notes: tuple = ()  # things the user should hear even with -q (no extended system, ...)


def spec_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def lie_depth(spec):
    """The depth a spec's ``lie:`` asks for, or None without a Lie stage."""
    if not spec.lie:
        return None
    return spec.lie.depth


def lie_report(spec, system, progress=None):
    """The Lie analysis a spec asks for with ``lie: {depth, basis}``, or None."""
    if not spec.lie:
        return None
    return analyze_spec(spec, system, lie_depth(spec), progress)


def analyze_spec(spec, system, depth, progress=None, **options):
    """:func:`gen.lie.analyze` of ``system`` with the spec's ``lie.basis``; a label that is not a
    P. Hall element up to ``depth`` is a SpecError at ``lie.basis[i]``."""
    from .lie import BasisLabelError, analyze

    try:
        return analyze(system, depth, spec.lie.basis if spec.lie else None, progress, **options)
    except BasisLabelError as err:
        raise spec.error(("lie", "basis", err.index),
                         f"a P. Hall basis label such as [g1,g2] up to degree {depth} on g1..g{err.m}",
                         f"{err.label!r} ({err.reason})") from None


def regrasp_kernel_module(spec, progress=None, force=False):
    """``(KernelModule, notes)``: the SKIP constraint kernels of a ``regrasp:`` spec (arm,
    motion, Ψ, ∂Ψ/∂λ, ...). The builder of the ``regrasp`` kind (gen.kinds)."""
    from .dynamics import Link, planar_arm
    from .regrasp import regrasp_module, regrasp_motion

    say = progress or (lambda message: None)
    r = spec.regrasp
    if r.spatial:
        return _spatial_regrasp_module(spec, say)
    say(f"deriving the dynamics of a planar {len(r.links)}-R arm")
    arm = planar_arm([Link(*link) for link in r.links], gravity=r.gravity)
    say("building the regrasp motion and its constraints")
    motion = regrasp_motion(arm, r.task, **r.options)  # σ's layout: r.sigma_names
    try:
        return regrasp_module(spec.name, motion, spec_hash(spec.source_text), spec.description or None), ()
    except NameClash as clash:
        raise _located_clash(spec, clash) from None


def _spatial_regrasp_module(spec, say):
    """The regrasp kernels of a spatial arm, a preset or the spec's DH rows (gen.regrasp.spatial)."""
    from .dynamics import presets
    from .regrasp.spatial import dh_chain_points, spatial_regrasp_motion
    from .regrasp.spatial_constraints import spatial_regrasp_module

    r = spec.regrasp
    if r.preset is not None:
        say(f"deriving the dynamics of the {r.preset} preset")
        arm = getattr(presets, r.preset)(gravity=r.gravity)
        rows, _ = getattr(presets, f"{r.preset}_rows")()
    else:
        say("deriving the dynamics of the spec's 6-axis DH arm")
        rows, arm = _dh_spec_arm(spec)
    say("building the spatial regrasp motion and its constraints")
    motion = spatial_regrasp_motion(arm, r.task, dh_chain_points(rows, arm), rows=rows, **r.options)
    try:
        return spatial_regrasp_module(spec.name, motion, spec_hash(spec.source_text), spec.description or None), ()
    except NameClash as clash:
        raise _located_clash(spec, clash) from None


def _dh_spec_arm(spec):
    """``(rows, arm)``: the :class:`gen.dynamics.DH` rows and :func:`gen.dynamics.dh_arm` of a
    spec's ``arm: {dh: [...]}``, as :func:`gen.dynamics.presets.puma560_rows` makes them: a
    non-zero length or COM coordinate is a parameter, a zero one the arm's structure (an exact
    0); masses and inertias are parameters; α is the spec's exact constant. An arm without the
    spherical wrist the construction needs (:func:`gen.regrasp.wrist.spherical_wrist`) is a
    SpecError at ``regrasp.arm.dh``."""
    import sympy

    from .dynamics import DH, SpatialLink, dh_arm
    from .regrasp.wrist import spherical_wrist

    r = spec.regrasp

    def length(x):
        return float(x) if x != 0 else sympy.S(0)

    rows = [DH(a=length(row.a), alpha=row.alpha, d=length(row.d), com=tuple(length(c) for c in row.com))
            for row in r.dh]
    links = [SpatialLink(float(row.mass), tuple(float(x) for x in row.inertia)) for row in r.dh]
    arm = dh_arm(rows, links, gravity=r.gravity, name=spec.name)
    try:
        spherical_wrist(arm)
    except ValueError as err:
        raise spec.error(("regrasp", "arm", "dh"), "six DH rows whose joints 4-6 form a spherical wrist with the "
                         "tool origin at the wrist centre (as the PUMA 560's)", str(err)) from None
    return rows, arm


def build_module(spec, progress=None, force=False):
    """``(KernelModule, notes)`` for ``spec``, by the builder of its kind (``gen.kinds``). A Lie
    stage over the limits of ``gen.lie.budget`` is refused (SpecError) before any derivation
    unless ``force``."""
    return kind_of(spec).build(spec, progress, force=force)


def rolling_module(spec, progress=None, force=False):
    """The builder of the ``rolling`` kind: contacts, Lie stage, triangular form, kernels."""
    return _control_module(spec, progress, force, triangular_form_applies=True)


def fields_module(spec, progress=None, force=False):
    """The builder of the ``fields`` kind: the given vector fields, Lie stage, kernels."""
    return _control_module(spec, progress, force, triangular_form_applies=False)


def _control_module(spec, progress, force, triangular_form_applies):
    if spec.lie:
        from .lie.budget import check_spec_depth

        check_spec_depth(spec, lie_depth(spec), force, progress)
    say = progress or (lambda message: None)
    system = build_system(spec, progress)
    report = lie_report(spec, system, progress)
    triangular, why_not = None, None
    if triangular_form_applies:
        say("looking for the strictly triangular form")
        from .triangular import NotTriangular, triangular_form

        try:
            triangular = triangular_form(system)
        except NotTriangular as err:
            why_not = str(err)
    say("assembling the kernels")
    lie = None
    if report is not None:
        from .lie.kernels import summary

        lie = summary(report)
    metadata = ModuleMetadata(
        convention=system.convention, lie=lie,
        triangular=(TriangularInfo(z=tuple(s.name for s in triangular.z_states)) if triangular
                    else TriangularInfo(unavailable=why_not or "not a rolling-contact spec")))
    try:
        module = system_module(system, spec_hash(spec.source_text), spec.description or "", report,
                               triangular, spec.kind, metadata, progress)
    except NameClash as clash:
        raise _located_clash(spec, clash) from None
    notes = ()
    if report is not None:
        if report.extended_problem:
            notes = (f"{spec.name}: no extended system emitted: {report.extended_problem}"
                     + ("; the system is holonomic (not controllable)" if not report.controllable else ""),)
    return module, notes


def _located_clash(spec, clash: NameClash):
    """The SpecError for a name clash the kernel IR found, at the parameter if one is involved."""
    path = ("parameters", clash.name) if clash.name in spec.parameters else ()
    return spec.error(path, "names that are used for one thing each", str(clash),
                      "rename the parameter (names like rho_o, K_o_11 and d_rho_o__v_o are "
                      "generated for surfaces' radii and form entries)")


def manifest(module: KernelModule, backends, files) -> str:
    """``manifest.json``: what was generated from which spec; ``outputs`` lists per backend
    the files it wrote and the one :func:`gen.runtime.load_kernels` imports (with which loader)."""
    outputs = {}
    for name in backends:
        b = BACKENDS[name]
        outputs[name] = {"files": [o for _, o in b.outputs(module.name)], "entry": b.entry_file(module.name),
                         "loader": b.loader}
    data = {
        "generator": "nhgen",
        "generator_version": __version__,
        "spec_name": module.name,
        "spec_sha256": module.spec_hash,
        "kind": module.kind,
        **dependencies(backends),  # output_version, templates_sha256 (gen/fingerprint.py)
        "backends": list(backends),
        "outputs": outputs,
        "files": {name: hashlib.sha256(text.encode("utf-8")).hexdigest() for name, text in sorted(files.items())},
        "state": list(module.state),
        "inputs": list(module.inputs),
        "params": dict(module.params),
        "kernels": [k.name for k in module.kernels],
    }
    if module.metadata.lie is not None:
        data["lie"] = module.metadata.lie.as_dict()
    triangular = module.metadata.triangular
    data["triangular_form"] = triangular.as_dict() if triangular is not None else None
    return json.dumps(data, indent=2, sort_keys=False, ensure_ascii=False) + "\n"


def generate(spec_path, backends=DEFAULT_BACKENDS, progress=None, force=False) -> GeneratedModule:
    """Load ``spec_path`` and render its modules for ``backends`` (``force``: see build_module)."""
    say = progress or (lambda message: None)
    spec = load_spec(spec_path)
    module, notes = build_module(spec, progress, force)
    files = {}
    bodies = None
    for backend in backends:
        say(f"rendering {', '.join(o for _, o in BACKENDS[backend].outputs(module.name))}")
        try:
            if bodies is None:
                bodies = module_bodies(module)  # one CSE per kernel, printed by every backend
            files.update(render_files(module, backend, bodies))
        except NameClash as clash:
            raise _located_clash(spec, clash) from None
    files["manifest.json"] = manifest(module, backends, files)
    return GeneratedModule(spec.name, files, module, notes)
