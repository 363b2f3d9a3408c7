"""Kernel IR → module source text through the jinja2 templates of each backend."""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

import jinja2

from .. import __version__
from ..ir import KernelModule
from .printers import PRINTERS, local_name
from .statements import ConstantPool, kernel_body

BACKENDS = {"numpy": "numpy_kernels.py", "casadi": "casadi_kernels.py"}


def templates_dir() -> Path:
    """The templates folder: shipped as ``gen/templates`` when installed, ``templates/`` in a checkout."""
    try:
        shipped = resources.files("gen") / "templates"
        if shipped.is_dir():
            return Path(str(shipped))
    except (ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parents[2] / "templates"


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def _index(shape, flat):
    """Row-major flat index → the index tuple printed after ``out[..., ``."""
    if len(shape) == 1:
        return (flat,)
    return divmod(flat, shape[1])


def _kernel_context(kernel, pool, printer):
    if kernel.select is not None:
        return {"name": kernel.name, "doc": kernel.doc, "shape": list(kernel.shape),
                "output_name": kernel.output_name, "checked": True,
                "args": [{"name": a.name, "size": len(a.symbols), "description": a.description}
                         for a in kernel.args],
                "select": {"source": kernel.select[0], "columns": list(kernel.select[1])}}
    body = kernel_body(kernel, pool)
    used = set()
    for _, e in body.temporaries:
        used |= e.free_symbols
    for e in body.outputs:
        used |= e.free_symbols
    unpack = []
    for arg in kernel.args:
        for i, s in enumerate(arg.symbols):
            if s in used:
                unpack.append({"arg": arg.name, "index": i, "name": local_name(s)})
    return {
        "name": kernel.name,
        "doc": kernel.doc,
        "args": [{"name": a.name, "size": len(a.symbols), "description": a.description} for a in kernel.args],
        "shape": list(kernel.shape),
        "shape_tuple": repr(tuple(kernel.shape)),
        # Kernels of the state check the domain first; domain_margins itself and kernels
        # without a state (phall_rhs) do not.
        "has_p": any(a.name == "p" for a in kernel.args),
        "checked": kernel.name != "domain_margins" and any(a.name == "x" for a in kernel.args),
        "output_name": kernel.output_name,
        "unpack": unpack,
        "temporaries": [(local_name(t), printer.doprint(e)) for t, e in body.temporaries],
        "outputs": [{"index": list(_index(kernel.shape, i)), "expr": printer.doprint(e)}
                    for i, e in enumerate(body.outputs)],
        "select": None,
    }


def render_module(module: KernelModule, backend: str) -> str:
    """Source text of ``module`` for ``backend`` (``numpy`` or ``casadi``); deterministic."""
    printer = PRINTERS[backend]()
    pool = ConstantPool()
    kernels = [_kernel_context(k, pool, printer) for k in module.kernels]
    literals = {
        "state": repr(tuple(module.state)),
        "inputs": repr(tuple(module.inputs)),
        "params": repr(dict(module.params)),
        "domain": [repr(d) for d in module.domain],
        "kernels": repr(tuple(k.name for k in module.kernels)),
        "constants": [(name, repr(value)) for name, value in module.constants.items()],
    }
    template = environment().get_template(f"{backend}/module.py.j2")
    return template.render(
        module=module,
        version=__version__,
        template=f"{backend}/module.py.j2",
        kernels=kernels,
        literals=literals,
        constants=pool.items(),
    )


def text_hash(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
