"""The kernel IR: the seam between the symbolic model and the emitters.

A :class:`KernelModule` lists kernels whose outputs are sympy matrices of named, ordered
arguments. Meaning is carried by fields, never by names:

- every :class:`Argument` has a ``role`` (:data:`STATE`, :data:`INPUT`, :data:`PARAMETER`
  or :data:`AUXILIARY`): a parameter argument defaults to the module's PARAMS, its entries
  are the module's parameters in order;
- a :class:`Kernel` says whether it ``checks_domain`` (evaluates ``domain_margins`` first);
- a module has a ``kind`` (``rolling``, ``fields``, ``regrasp``, ``dynamics``, ...) and
  frozen :class:`ModuleMetadata` given at construction.

Everything validates itself on construction (``__post_init__``): an output or definition
that uses a symbol which is no argument entry or earlier definition, a domain check in a
module without ``domain_margins``, two things that would share a name in generated code —
each raises :class:`IRError` (or :class:`NameClash`) with a plain message. Emitters know
nothing of robotics: they print these objects and nothing else.
"""

from __future__ import annotations

import keyword
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import sympy

# -- roles ----------------------------------------------------------------------------------

STATE, INPUT, PARAMETER, AUXILIARY = "state", "input", "parameter", "auxiliary"
ROLES = (STATE, INPUT, PARAMETER, AUXILIARY)
ROLE_WORDS = {STATE: "a state", INPUT: "an input", PARAMETER: "a parameter"}

# The kernel that ``checks_domain`` kernels evaluate first.
DOMAIN_KERNEL = "domain_margins"

# Names the templates use; a spec symbol with one of these names is printed with a
# trailing underscore so it can never shadow them.
RESERVED = {"np", "ca", "x", "u", "p", "out", "check", "tol", "batch", "math", "params"}

# Names generated kernels bind themselves: no argument may be called so.
TEMPLATE_LOCALS = (RESERVED - {"x", "u", "p"}) | {"p_batch", "where", "margins"}

# Module-level names every generated module may define itself: constants must not shadow them.
MODULE_NAMES = frozenset({"STATE", "INPUTS", "PARAMS", "DOMAIN_CONDITIONS", "KERNELS", "DOMAIN_TOLERANCE",
                          "BLOCK", "SingularityError"})


def local_name(symbol: sympy.Symbol) -> str:
    """The name of ``symbol`` in generated code (reserved words get a trailing underscore)."""
    name = symbol.name
    if name in RESERVED or keyword.iskeyword(name) or (name.startswith("_") and not name.startswith(("_t", "_C"))):
        return name + "_"
    return name


class IRError(ValueError):
    """A kernel or module that cannot be emitted as it stands (the message says why)."""


class NameClash(IRError):
    """Two different things of one kernel would share a name in generated code.

    ``name`` is the clashing name; ``roles`` says what each of the two is (``a parameter``,
    ``a state``, ...), so the caller can locate the error in the spec.
    """

    def __init__(self, name: str, roles: tuple[str, str], kernel: str):
        super().__init__(f"the name {name!r} would be both {roles[0]} and {roles[1]} "
                         f"(in kernel {kernel})")
        self.name, self.roles, self.kernel = name, roles, kernel


def role_of(argument) -> str:
    """Plain words for an entry of ``argument`` (an :class:`Argument`)."""
    return ROLE_WORDS.get(argument.role, f"an entry of argument {argument.name!r}")


# -- arguments and kernels ------------------------------------------------------------------

@dataclass(frozen=True)
class Argument:
    """One kernel argument: a flat vector of symbols in a fixed order.

    ``name`` is the argument's name in generated code (``x``, ``u``, ``p``, ``sigma``);
    ``symbols`` give the meaning of each entry of its last axis; ``role`` is one of
    :data:`ROLES` and decides what emitters do with it (a parameter may be omitted).
    """

    name: str
    symbols: tuple[sympy.Symbol, ...]
    description: str
    role: str

    def __post_init__(self):
        object.__setattr__(self, "symbols", tuple(self.symbols))
        if self.role not in ROLES:
            raise IRError(f"argument {self.name!r}: role {self.role!r} is not one of {', '.join(ROLES)}")
        if not self.name.isidentifier() or keyword.iskeyword(self.name):
            raise IRError(f"argument name {self.name!r} is not a Python identifier")
        if self.name in TEMPLATE_LOCALS or self.name.startswith("_"):
            raise IRError(f"argument name {self.name!r} is reserved for generated code")
        for s in self.symbols:
            if not isinstance(s, sympy.Symbol):
                raise IRError(f"argument {self.name!r}: entry {s!r} is not a sympy Symbol")


def parameter_argument(symbols, name: str = "p") -> Argument:
    """The parameter argument of a module whose PARAMS are ``symbols`` (in that order)."""
    symbols = tuple(symbols)
    return Argument(name, symbols, "parameters, last axis (" + ", ".join(s.name for s in symbols)
                    + "); None uses PARAMS' defaults", PARAMETER)


def column(entries) -> sympy.Matrix:
    """``entries`` (a list or a matrix, read row-major) as an (n, 1) column."""
    entries = list(entries)
    return sympy.Matrix(len(entries), 1, entries)


def _free(expr) -> set:
    return sympy.sympify(expr).free_symbols


def prune_definitions(definitions, outputs, free=None) -> tuple:
    """The ``(symbol, expression)`` pairs of ``definitions`` that ``outputs`` need,
    transitively, in their original order (a kernel's ``definitions`` for those outputs).

    ``free``: an optional dict (definition symbol → its expression's free symbols), filled as
    it goes, for callers that prune the same definitions for many outputs."""
    free = {} if free is None else free
    needed = set()
    for e in outputs:
        needed |= _free(e)
    keep = []
    for s, e in reversed(list(definitions)):  # later definitions may use earlier ones, never the reverse
        if s in needed:
            keep.append((s, e))
            if s not in free:
                free[s] = _free(e)
            needed |= free[s]
    return tuple(reversed(keep))


@dataclass(frozen=True)
class Kernel:
    """A function of some arguments returning one matrix.

    ``shape`` is the output's trailing shape: ``(n,)`` for a vector, ``(r, c)`` for a matrix;
    ``output`` holds the entries in row-major order as a sympy Matrix of that shape (a
    column for vectors). ``output_name`` names the CasADi output. ``definitions`` are
    named intermediate values ``(symbol, expr)`` that the output may use (an object's
    radius ρ and its derivatives), in evaluation order; they depend on the arguments and
    earlier definitions only. ``checks_domain``: the kernel evaluates the module's
    ``domain_margins`` first (its state argument must then be that kernel's).
    ``select = (kernel name, columns)``: this kernel is those last-axis columns of an
    earlier kernel with the same arguments (build it with :func:`select_columns`).
    ``inner``: names of the arguments that vary fastest in the batches the kernel is made
    for (λ along a motion, for one sample σ at a time); what depends only on the other
    arguments (and the parameters) can then be evaluated once per group of points (the C
    backend's nested entry). ``None``: :attr:`inner_arguments` infers them, ``()``: none.
    ``shared_definitions``: the definitions are already in shared (CSE'd) form, so the emitter
    takes them as statements as they are and runs its CSE over the output entries only
    (:func:`gen.emit.statements.kernel_body`); a generator that builds its definitions as
    small named pieces (the regrasp constraints) saves a CSE of thousands of statements per
    kernel, and the same definition prints the same in every kernel. ``sorted_terms``: False
    prints sums and products in sympy's own (canonical, deterministic) argument order instead
    of sorting each one again (the printers' default order costs about half the printing time
    of a kernel with thousands of statements).
    """

    name: str
    args: tuple[Argument, ...]
    output: sympy.Matrix
    shape: tuple[int, ...]
    output_name: str
    doc: str
    definitions: tuple[tuple[sympy.Symbol, sympy.Expr], ...] = ()
    select: tuple | None = None
    checks_domain: bool = False
    inner: tuple[str, ...] | None = None
    shared_definitions: bool = False
    sorted_terms: bool = True

    def __post_init__(self):
        object.__setattr__(self, "args", tuple(self.args))
        object.__setattr__(self, "shape", tuple(int(n) for n in self.shape))
        object.__setattr__(self, "definitions", tuple((s, e) for s, e in self.definitions))
        where = f"kernel {self.name!r}"
        if not self.name.isidentifier() or keyword.iskeyword(self.name):
            raise IRError(f"{where}: the name is not a Python identifier")
        if not self.args:
            raise IRError(f"{where}: a kernel needs at least one argument")
        if len(self.shape) not in (1, 2) or any(n < 0 for n in self.shape):
            raise IRError(f"{where}: shape {self.shape} is not (n,) or (rows, columns)")
        size = 1
        for n in self.shape:
            size *= n
        if len(self.output) != size:
            raise IRError(f"{where}: output has {len(self.output)} entries, shape {self.shape} needs {size}")
        if sum(a.role == PARAMETER for a in self.args) > 1:
            raise IRError(f"{where}: more than one argument has the role {PARAMETER!r}")
        if all(a.role == PARAMETER for a in self.args):
            raise IRError(f"{where}: a kernel needs an argument besides the parameters (its batch)")
        if self.checks_domain and not any(a.role == STATE for a in self.args):
            raise IRError(f"{where}: checks_domain needs an argument with the role {STATE!r}")
        if self.select is not None:
            source, columns = self.select
            object.__setattr__(self, "select", (str(source), tuple(int(c) for c in columns)))
        if self.inner is not None:
            self._check_inner(where)
        check_names(self)
        self._check_symbols()

    def _check_inner(self, where):
        inner = tuple(str(n) for n in self.inner)
        object.__setattr__(self, "inner", inner)
        arrays = [a.name for a in self.args if a.role != PARAMETER]
        unknown = [n for n in inner if n not in arrays]
        if unknown or len(set(inner)) != len(inner):
            raise IRError(f"{where}: inner arguments {inner} must be distinct names of its arguments "
                          f"other than the parameters ({', '.join(arrays)})")
        if inner and len(inner) == len(self.args):
            raise IRError(f"{where}: inner arguments {inner} leave no argument to group the points by")

    def _check_symbols(self):
        """Every free symbol of a definition or output is an argument entry or earlier definition."""
        known = {s for a in self.args for s in a.symbols}
        for s, e in self.definitions:
            unknown = _free(e) - known
            if unknown:
                raise IRError(self._unknown(unknown, f"definition {s.name!r}"))
            known.add(s)
        unknown = set()
        for e in self.output:
            unknown |= _free(e) - known
        if unknown:
            raise IRError(self._unknown(unknown, "output"))

    def _unknown(self, unknown, what) -> str:
        names = ", ".join(sorted(s.name for s in unknown))
        args = ", ".join(a.name for a in self.args)
        return (f"kernel {self.name!r}: its {what} uses {names}, which is no entry of its arguments "
                f"({args}) nor an earlier definition")

    def entries(self) -> list[sympy.Expr]:
        return list(self.output)

    @property
    def parameter(self) -> Argument | None:
        return next((a for a in self.args if a.role == PARAMETER), None)

    @property
    def state(self) -> Argument | None:
        return next((a for a in self.args if a.role == STATE), None)

    @property
    def inner_arguments(self) -> tuple[Argument, ...]:
        """The arguments that vary fastest (see ``inner``), in argument order. Not declared
        (``inner`` None): a kernel of exactly two auxiliary arguments besides the parameters,
        one a scalar and the other a vector (``psi(lam, sigma, p)``), is swept along the
        scalar; any other kernel (states, inputs) has none."""
        if self.inner is not None:
            return tuple(a for a in self.args if a.name in self.inner)
        arrays = [a for a in self.args if a.role != PARAMETER]
        if len(arrays) == 2 and all(a.role == AUXILIARY for a in arrays):
            scalar = [a for a in arrays if len(a.symbols) == 1]
            vector = [a for a in arrays if len(a.symbols) > 1]
            if len(scalar) == 1 and len(vector) == 1:
                return tuple(scalar)
        return ()


def select_columns(source: Kernel, name: str, columns, output_name: str, doc: str) -> Kernel:
    """The kernel of ``columns`` (last axis) of matrix kernel ``source``; emitters call
    ``source`` instead of repeating its expressions."""
    columns = tuple(int(c) for c in columns)
    if len(source.shape) != 2:
        raise IRError(f"kernel {name!r}: can only select columns of a matrix kernel, {source.name!r} "
                      f"has shape {source.shape}")
    rows = source.shape[0]
    output = source.output.reshape(*source.shape).extract(list(range(rows)), list(columns))
    return Kernel(name, source.args, output, (rows, len(columns)), output_name, doc, source.definitions,
                  select=(source.name, columns), checks_domain=source.checks_domain, inner=source.inner)


def check_names(kernel: Kernel) -> None:
    """Raise NameClash unless every name the kernel's generated code binds is unique.

    A symbol may be an entry of one argument only (a parameter called like a state would
    be silently replaced by it); the local names of argument entries and definitions must
    differ from each other and from the kernel's argument names.
    """
    owner = {}  # local name → what it is
    for arg in kernel.args:
        if arg.name in owner:
            raise NameClash(arg.name, (owner[arg.name], f"the argument {arg.name!r}"), kernel.name)
        owner[arg.name] = f"the argument {arg.name!r}"
    for arg in kernel.args:
        for s in arg.symbols:
            role = f"{role_of(arg)} ({s.name})"
            local = local_name(s)
            if local in owner:
                raise NameClash(s.name, (owner[local], role), kernel.name)
            owner[local] = role
    for s, _ in kernel.definitions:
        local = local_name(s)
        if local in owner:
            raise NameClash(s.name, (owner[local], "a derived quantity (a radius or form entry)"),
                            kernel.name)
        owner[local] = "a derived quantity"


# -- module metadata -----------------------------------------------------------------------

@dataclass(frozen=True)
class LieSummary:
    """The Lie stage's results, for the manifest (see :func:`gen.lie.kernels.summary`)."""

    depth: int
    growth_vector: tuple[int, ...]
    rank_method: str
    controllable: bool
    nilpotent_order: int | None
    degree_of_nonholonomy: int | None
    basis: tuple[str, ...]

    def __post_init__(self):
        object.__setattr__(self, "growth_vector", tuple(self.growth_vector))
        object.__setattr__(self, "basis", tuple(self.basis))

    def as_dict(self) -> dict:
        return {"depth": self.depth, "growth_vector": list(self.growth_vector), "rank_method": self.rank_method,
                "controllable": self.controllable, "nilpotent_order": self.nilpotent_order,
                "degree_of_nonholonomy": self.degree_of_nonholonomy, "basis": list(self.basis)}


@dataclass(frozen=True)
class TriangularInfo:
    """Whether the module has the strictly triangular form: its ``z`` states, or why not."""

    z: tuple[str, ...] | None = None
    unavailable: str | None = None

    def __post_init__(self):
        if (self.z is None) == (self.unavailable is None):
            raise IRError("TriangularInfo: give exactly one of z (the form's states) and unavailable (why not)")
        if self.z is not None:
            object.__setattr__(self, "z", tuple(self.z))

    def as_dict(self) -> dict:
        return {"z": list(self.z)} if self.z is not None else {"unavailable": self.unavailable}


@dataclass(frozen=True)
class ModuleMetadata:
    """Plain facts about a module for its docstring and manifest (frozen, given at construction).

    ``convention``: how the inputs / arguments are to be read; ``lie``: the Lie stage's
    summary or None; ``triangular``: the triangular form's info or None (not applicable).
    """

    convention: str = ""
    lie: LieSummary | None = None
    triangular: TriangularInfo | None = None


# -- the module -----------------------------------------------------------------------------

KINDS = ("rolling", "fields", "regrasp", "dynamics", "grasp")


def _frozen(mapping) -> Mapping:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class KernelModule:
    """Everything one generated module contains.

    ``state`` / ``inputs`` name the module's STATE and INPUTS (empty when it has none: a
    regrasp module's σ is an auxiliary argument, not a state); ``params`` maps parameter
    names to defaults (spec order) and is what a parameter-role argument's entries are;
    ``domain`` lists the descriptions of the ``domain_margins`` kernel's entries, in order;
    ``constants`` are extra module constants (name → literal). ``kind`` says what problem
    the module is of (:data:`KINDS` lists the bundled ones; other strings are allowed).
    """

    name: str
    description: str
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    params: Mapping
    domain: tuple[str, ...]
    kernels: tuple[Kernel, ...]
    spec_hash: str
    metadata: ModuleMetadata = field(default_factory=ModuleMetadata)
    constants: Mapping = field(default_factory=dict)
    kind: str = "rolling"

    def __post_init__(self):
        for name in ("state", "inputs", "domain", "kernels"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "params", _frozen(self.params))
        object.__setattr__(self, "constants", _frozen(self.constants))
        if not isinstance(self.metadata, ModuleMetadata):
            raise IRError(f"module {self.name!r}: metadata must be a ModuleMetadata, got "
                          f"{type(self.metadata).__name__}")
        if not isinstance(self.kind, str) or not self.kind:
            raise IRError(f"module {self.name!r}: kind must be a non-empty string")
        self._validate()

    def _validate(self):
        where = f"module {self.name!r}"
        seen = {}
        for k in self.kernels:
            if k.name in seen:
                raise IRError(f"{where}: two kernels are named {k.name!r}")
            if k.select is not None:
                source = seen.get(k.select[0])
                if source is None:
                    raise IRError(f"{where}: kernel {k.name!r} selects columns of {k.select[0]!r}, "
                                  f"which is no earlier kernel")
                if source.args != k.args or source.checks_domain != k.checks_domain:
                    raise IRError(f"{where}: kernel {k.name!r} must have the arguments and domain check "
                                  f"of {source.name!r}, whose columns it selects")
                if len(source.shape) != 2 or any(not 0 <= c < source.shape[1] for c in k.select[1]):
                    raise IRError(f"{where}: kernel {k.name!r} selects columns {k.select[1]} that "
                                  f"{source.name!r} (shape {source.shape}) does not have")
            seen[k.name] = k
        params = tuple(self.params)
        states, inputs = set(self.state), set(self.inputs)
        for k in self.kernels:
            for a in k.args:
                names = tuple(s.name for s in a.symbols)
                if a.role == PARAMETER and names != params:
                    raise IRError(f"{where}: kernel {k.name!r}: parameter argument {a.name!r} has entries "
                                  f"{names}, the module's PARAMS are {params}")
                if a.role == STATE and not set(names) <= states:
                    raise IRError(f"{where}: kernel {k.name!r}: state argument {a.name!r} has entries "
                                  f"{sorted(set(names) - states)} that are not in the module's state")
                if a.role == INPUT and not set(names) <= inputs:
                    raise IRError(f"{where}: kernel {k.name!r}: input argument {a.name!r} has entries "
                                  f"{sorted(set(names) - inputs)} that are not in the module's inputs")
        domain = seen.get(DOMAIN_KERNEL)
        if domain is None:
            if self.domain:
                raise IRError(f"{where}: domain conditions {self.domain} need a {DOMAIN_KERNEL!r} kernel")
            checked = [k.name for k in self.kernels if k.checks_domain]
            if checked:
                raise IRError(f"{where}: kernels {', '.join(checked)} check the domain (checks_domain) "
                              f"but the module has no {DOMAIN_KERNEL!r} kernel")
        else:
            if domain.checks_domain:
                raise IRError(f"{where}: {DOMAIN_KERNEL!r} cannot check the domain itself")
            if domain.shape != (len(self.domain),):
                raise IRError(f"{where}: {DOMAIN_KERNEL!r} has shape {domain.shape}, but the module lists "
                              f"{len(self.domain)} domain conditions")
            allowed = (STATE, PARAMETER)
            if domain.state is None or any(a.role not in allowed for a in domain.args):
                raise IRError(f"{where}: {DOMAIN_KERNEL!r} must take a state argument (and the parameters) only")
            if tuple(s.name for s in domain.state.symbols) != self.state:
                raise IRError(f"{where}: the state argument of {DOMAIN_KERNEL!r} must be the module's state "
                              f"{self.state} in order")
            for k in self.kernels:
                if k.checks_domain and k.state != domain.state:
                    raise IRError(f"{where}: kernel {k.name!r} checks the domain but its state argument "
                                  f"differs from that of {DOMAIN_KERNEL!r}")
        for name in self.constants:
            if not name.isidentifier() or name in MODULE_NAMES or name in seen or name.startswith("_"):
                raise IRError(f"{where}: constant {name!r} is not a free module-level name")

    @property
    def has_domain(self) -> bool:
        """True when the module has a ``domain_margins`` kernel (and so domain helpers)."""
        return any(k.name == DOMAIN_KERNEL for k in self.kernels)

    @property
    def domain_kernel(self) -> Kernel | None:
        return next((k for k in self.kernels if k.name == DOMAIN_KERNEL), None)

    def arguments(self) -> tuple[Argument, ...]:
        """The distinct arguments of the module's kernels, in order of first use."""
        out = []
        for k in self.kernels:
            for a in k.args:
                if a not in out:
                    out.append(a)
        return tuple(out)

    def kernel(self, name: str) -> Kernel:
        for k in self.kernels:
            if k.name == name:
                return k
        raise KeyError(name)
