"""Kernel IR → source files through the jinja2 templates of each backend (:data:`gen.backends.BACKENDS`)."""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

import jinja2

from .. import __version__
from ..backends import BACKENDS, Backend
from ..ir import PARAMETER, KernelModule, check_names, local_name  # noqa: F401  (check_names re-exported)
from .nest import split_body
from .statements import ConstantPool, kernel_body


def templates_dir() -> Path:
    """The templates folder: shipped as ``gen/templates`` when installed, ``templates/`` in a checkout."""
    try:
        shipped = resources.files("gen") / "templates"
        if shipped.is_dir():
            return Path(str(shipped))
    except (ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parents[2] / "templates"


def docstring_text(text: str) -> str:
    """``text`` escaped for the inside of a plain (non-raw) triple-quoted Python string.

    Spec text (a ``description``) reaches generated modules' docstrings; every backslash and
    double quote is escaped and every non-printable character (NUL, CR, U+2028, …) becomes
    an escape sequence, so no text can end the string or change how it is read, and the
    docstring's value is ``text`` exactly.
    """
    out = []
    for ch in str(text):
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif ch == "\n" or ch.isprintable():
            out.append(ch)
        elif ord(ch) < 0x100:
            out.append(f"\\x{ord(ch):02x}")
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
    return "".join(out)


def c_comment_text(text: str) -> str:
    """``text`` made safe inside a C ``/* … */`` comment: every ``*/`` is broken (``* /``) and
    every non-printable character but the newline is written as ``\\uXXXX`` text, so no text
    can end the comment (nor bring a NUL or a stray line break into the source)."""
    out = []
    for ch in str(text):
        if ch == "\n" or ch.isprintable():
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}" if ord(ch) < 0x10000 else f"\\U{ord(ch):08x}")
    return "".join(out).replace("*/", "* /")


def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["docstring"] = docstring_text
    env.filters["c_comment"] = c_comment_text
    from ..backends.printers import c_name

    env.filters["cname"] = c_name
    return env


def _index(shape, flat):
    """Row-major flat index → the index tuple printed after ``out[..., ``."""
    if len(shape) == 1:
        return (flat,)
    return divmod(flat, shape[1])


def _arg_context(a):
    return {"name": a.name, "size": len(a.symbols), "description": a.description, "role": a.role,
            "parameter": a.role == PARAMETER}


def module_bodies(module: KernelModule):
    """``(pool, bodies)``: the constant pool and each kernel's CSE'd body (name → KernelBody;
    kernels that select columns of another have none). Backend-independent, so one
    generation computes them once and every backend prints them."""
    pool = ConstantPool()
    memo: dict = {}  # constant hoisting, shared: the kernels of a module repeat definitions
    free: dict = {}  # and their statements' free symbols
    bodies = {k.name: kernel_body(k, pool, memo, free) for k in module.kernels if k.select is None}
    return pool, bodies


class _MemoPrinter:
    """``doprint`` of one backend's printer, memoised by expression: kernels that share their
    definitions (``Kernel.shared_definitions``) print each one once. The printers are pure
    functions of the expression (hoisted bodies hold no Floats, so equal means identical).
    ``unsorted(expr)``: the same printer with ``order="none"`` (``Kernel.sorted_terms`` False:
    sums and products in their arguments' canonical order, not sorted again)."""

    def __init__(self, factory):
        self._factory = factory
        self._printers: dict = {}
        self._memo: dict = {}

    def _print(self, expr, order):
        key = (expr, order)
        text = self._memo.get(key)
        if text is None:
            printer = self._printers.get(order)
            if printer is None:
                printer = self._printers[order] = self._factory()
                if order is not None:
                    printer._settings["order"] = order
            text = self._memo[key] = printer.doprint(expr)
        return text

    def doprint(self, expr):
        return self._print(expr, None)

    def unsorted(self, expr):
        return self._print(expr, "none")


def _kernel_context(kernel, bodies, printer):
    """What the templates see of one kernel; flags come from the IR (roles, checks_domain)."""
    state, parameter = kernel.state, kernel.parameter
    common = {
        "name": kernel.name,
        "doc": kernel.doc,
        "args": [_arg_context(a) for a in kernel.args],
        "shape": list(kernel.shape),
        "output_name": kernel.output_name,
        "checked": kernel.checks_domain,
        "state_arg": state.name if state is not None else None,
        "param_arg": parameter.name if parameter is not None else None,
        "has_p": parameter is not None,
        # the arguments that are arrays (all but the parameter vector, which has defaults)
        "arrays": [a.name for a in kernel.args if a.role != PARAMETER],
    }
    if kernel.select is not None:
        columns = list(kernel.select[1])
        # consecutive columns are also given as a slice: a view of the source's result, no copy
        run = f"{columns[0]}:{columns[-1] + 1}" if columns == list(range(columns[0], columns[0] + len(columns))) else None
        return {**common, "select": {"source": kernel.select[0], "columns": columns, "slice": run}}
    body = bodies[kernel.name]
    doprint = printer.doprint if kernel.sorted_terms else printer.unsorted
    used = set()
    for _, e in body.temporaries:
        used |= body.free_symbols(e)
    for e in body.outputs:
        used |= body.free_symbols(e)
    unpack = []
    for arg in kernel.args:
        for i, s in enumerate(arg.symbols):
            if s in used:
                unpack.append({"arg": arg.name, "index": i, "name": local_name(s),
                               "parameter": arg.role == PARAMETER})
    return {
        **common,
        "shape_tuple": repr(tuple(kernel.shape)),
        "unpack": unpack,
        "nest": _nest_context(kernel, body),
        "temporaries": [(local_name(t), doprint(e)) for t, e in body.temporaries],
        "outputs": [{"index": list(_index(kernel.shape, i)), "expr": doprint(e)}
                    for i, e in enumerate(body.outputs)],
        "select": None,
    }


def _nest_context(kernel, body):
    """The per-group / per-point split of a kernel with inner arguments (:mod:`gen.emit.nest`)
    as the templates see it, indices into the kernel context's ``temporaries`` and
    ``outputs``; None for a kernel without inner arguments."""
    inner = kernel.inner_arguments
    if not inner:
        return None
    split = split_body(body, [s for a in inner for s in a.symbols], [s for a in kernel.args for s in a.symbols])
    group_used = set(split.hoisted)
    for i in split.group:
        group_used |= body.free_symbols(body.temporaries[i][1])
    for i in split.group_outputs:
        group_used |= body.free_symbols(body.outputs[i])
    point_used = set()
    for i in split.point:
        point_used |= body.free_symbols(body.temporaries[i][1])
    for i in split.point_outputs:
        point_used |= body.free_symbols(body.outputs[i])

    def entries(args, used):
        return [{"arg": a.name, "index": i, "name": local_name(s), "parameter": a.role == PARAMETER}
                for a in args for i, s in enumerate(a.symbols) if s in used]

    names = {a.name for a in inner}
    return {
        "inner": [_arg_context(a) for a in inner],
        "group_unpack": entries([a for a in kernel.args if a.name not in names], group_used),
        "point_unpack": entries(inner, point_used),
        "group": list(split.group),
        "point": list(split.point),
        "hoisted": [local_name(s) for s in split.hoisted],
        "group_outputs": list(split.group_outputs),
        "point_outputs": list(split.point_outputs),
    }


def _module_context(module: KernelModule) -> dict:
    """What the templates see of the module: its schema and which sections it has."""
    standard = {}
    for role in ("state", "input", "parameter"):
        args = [a for a in module.arguments() if a.role == role]
        if len(args) == 1:
            standard[role] = _arg_context(args[0])
    return {
        "has_domain": module.has_domain,
        # "x (..., n) in STATE order, u ... INPUTS, p ... PARAMS": a module whose kernels share
        # one state, one input and one parameter argument
        "standard": standard if len(standard) == 3 else None,
        "arguments": [_arg_context(a) for a in module.arguments()],
        "domain_param": (module.domain_kernel is not None and module.domain_kernel.parameter is not None),
        "param_arg": standard.get("parameter", {}).get("name")
                     or next((a.name for a in module.arguments() if a.role == PARAMETER), None),
    }


def _backend(backend) -> Backend:
    if isinstance(backend, Backend):
        return backend
    try:
        return BACKENDS[backend]
    except KeyError:
        raise ValueError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}") from None


def render_files(module: KernelModule, backend, bodies=None) -> dict[str, str]:
    """``{file name: text}`` of ``module`` for ``backend`` (a name or a Backend); deterministic.
    ``bodies``: :func:`module_bodies` of ``module`` when the caller renders several backends."""
    backend = _backend(backend)
    printer = _MemoPrinter(backend.printer)
    pool, bodies = bodies if bodies is not None else module_bodies(module)
    kernels = [_kernel_context(k, bodies, printer) for k in module.kernels]
    uses = {}
    for other in backend.uses:  # backends whose templates this one includes (c includes numpy)
        other_printer = _MemoPrinter(_backend(other).printer)
        uses[other] = {"kernels": [_kernel_context(k, bodies, other_printer) for k in module.kernels],
                       "constants": pool.items(), "options": _backend(other).options}
    literals = {
        "state": repr(tuple(module.state)),
        "inputs": repr(tuple(module.inputs)),
        "params": repr(dict(module.params)),
        "domain": [repr(d) for d in module.domain],
        "kernels": repr(tuple(k.name for k in module.kernels)),
        "constants": [(name, repr(value)) for name, value in module.constants.items()],
    }
    env = environment()
    files = {}
    for template_name, output in backend.outputs(module.name):
        files[output] = env.get_template(template_name).render(
            module=module,
            info=_module_context(module),
            version=__version__,
            template=template_name,
            backend=backend.name,
            options=backend.options,
            kernels=kernels,
            literals=literals,
            constants=pool.items(),
            uses=uses,
        )
    return files


def render_module(module: KernelModule, backend) -> str:
    """Source text of ``module`` for a single-file ``backend`` (``numpy`` or ``casadi``)."""
    files = render_files(module, backend)
    if len(files) != 1:
        raise ValueError(f"backend {_backend(backend).name!r} renders {len(files)} files; use render_files")
    return next(iter(files.values()))


def text_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
