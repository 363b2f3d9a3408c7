"""nhgen's command line: thin argument parsing over the ``gen`` package.

Exit codes: 0 success; 1 ``--check`` found outputs that would change (or a run failed);
2 a bad spec or bad usage (the message names file:line, key path, what was expected);
130 interrupted (Ctrl-C). Option values are checked by argparse before any derivation.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
MIN_T = 1e-3  # the shortest interval length / horizon `nhgen plan -T` accepts


# -- option value checks (argparse ``type=``: a bad value is a usage error, exit 2) --------


def _whole(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number; got {text!r}") from None


def positive_int(text) -> int:
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1; got {text!r}")
    return value


def seed(text) -> int:
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative whole number (a seed); got {text!r}")
    return value


def _finite(text) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number; got {text!r}")
    return value


def probability(text) -> float:
    value = _finite(text)
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"expected a probability strictly between 0 and 1; got {text!r}")
    return value


def tolerance(text) -> float:
    value = _finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a tolerance > 0; got {text!r}")
    return value


def horizon(text) -> float:
    value = _finite(text)
    if value < MIN_T:
        raise argparse.ArgumentTypeError(f"expected a finite time >= {MIN_T:g}; got {text!r}")
    return value


def backend_list(text) -> tuple:
    from gen.backends import BACKENDS, names_text

    names = [b.strip() for b in text.split(",") if b.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected at least one of {', '.join(BACKENDS)}; got {text!r}")
    for i, name in enumerate(names):
        if name not in BACKENDS:
            raise argparse.ArgumentTypeError(f"unknown backend {name!r}; expected {names_text()}")
        if name in names[:i]:
            raise argparse.ArgumentTypeError(f"expected each backend at most once; got {name!r} twice")
    return tuple(names)


def _file_under_a_file(path: Path):
    """The first existing ancestor of ``path`` that is not a folder, or None."""
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def output_dir(text) -> str:
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"expected a folder; {text!r} is an existing file")
    blocker = _file_under_a_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"expected a folder path; {str(blocker)!r} is a file, not a folder")
    return text


def output_file(text) -> str:
    path = Path(text)
    if not text or path.is_dir():
        raise argparse.ArgumentTypeError(f"expected a file name; {text!r} is an existing folder")
    blocker = _file_under_a_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"expected a file path; {str(blocker)!r} is a file, not a folder")
    return text


def plot_file(text) -> str:
    output_file(text)
    try:
        from matplotlib.backend_bases import FigureCanvasBase

        formats = sorted(FigureCanvasBase.get_supported_filetypes())
    except ImportError:  # plotting then fails later with its own message
        return text
    suffix = Path(text).suffix.lower().lstrip(".")
    if suffix not in formats:
        raise argparse.ArgumentTypeError(
            f"expected a file name ending in a format matplotlib writes "
            f"({', '.join('.' + f for f in formats)}); got {text!r}")
    return text

DESCRIPTION = """\
nhgen derives rolling-contact kinematics symbolically from a YAML spec and emits fast
numpy and CasADi kernels.

  nhgen generate examples/sphere_on_sphere.yaml      # writes generated/sphere_on_sphere/
  nhgen generate examples/*.yaml --check             # exit 1 (with a diff) if outputs would change
  nhgen describe examples/sphere_on_sphere.yaml      # states, inputs, forms, fields
  nhgen analyze examples/sphere_on_sphere.yaml       # controllability, P. Hall basis
  nhgen regrasp examples/planar3r_regrasp.yaml       # toss-and-catch plan with SKIP
  nhgen simulate examples/push_block.yaml            # stick/slip time-stepping of a pushed block
"""


def _progress(quiet):
    if quiet:
        return None
    return lambda message: print(f"  … {message}", file=sys.stderr, flush=True)


def cmd_generate(args) -> int:
    from gen.emit import write_tree_atomic
    from gen.freshness import check_outputs, prune, stray_folders
    from gen.pipeline import generate
    from gen.spec import load_spec

    if _same_names(load_spec(path) for path in args.specs):
        return EXIT_BAD_INPUT
    results = []
    for spec_path in args.specs:
        if not args.quiet:
            print(f"generating {spec_path}", file=sys.stderr)
        result = generate(spec_path, args.backend, _progress(args.quiet), force=args.force)
        for note in result.notes:
            print(f"note: {note}", file=sys.stderr)
        results.append(result)
    out_root = Path(args.output)
    strays, others = stray_folders(out_root, {r.name for r in results}) if args.prune else ([], [])
    for folder in others:
        print(f"note: {folder} is not an nhgen output (no nhgen manifest.json); --prune leaves it",
              file=sys.stderr)
    if args.check:
        lines = check_outputs(results, out_root)
        for line in lines:
            sys.stdout.write(line)
        for folder in strays:
            print(f"{folder}: no given spec produces it; would be removed (--prune)")
        changed = len(lines) + len(strays)
        if changed:
            print(f"nhgen: {changed} generated file(s) would change; run `nhgen generate` to refresh",
                  file=sys.stderr)
            return EXIT_FAILED
        print(f"up to date: {len(results)} spec(s) in {out_root}/")
        return EXIT_OK
    for result in results:
        folder = out_root / result.name
        write_tree_atomic(folder, result.files)
        for name in sorted(result.files):
            print(f"wrote {folder / name}")
    prune(strays)
    for folder in strays:
        print(f"removed {folder} (no given spec produces it)")
    if results and not args.quiet:
        first = out_root / results[0].name
        print("\nuse the kernels from Python:\n"
              "    from gen.runtime import load_kernels\n"
              f"    k = load_kernels({str(first)!r})\n" + _kernel_usage(results[0].module))
    return EXIT_OK


def _kernel_usage(module) -> str:
    """One example call of ``module``'s main kernel, and the command that uses the kernels."""
    from gen.ir import PARAMETER
    from gen.kinds import PROBLEM_KINDS

    names = [kern.name for kern in module.kernels]
    if "vector_fields" in names:
        line = "    G = k.vector_fields(x)   # x: (..., len(k.STATE)) → (..., n, m)"
    elif "psi" in names:
        line = "    psi = k.psi(lam, sigma)  # regrasp constraints"
    else:
        kern = module.kernels[0]
        args = ", ".join(arg.name for arg in kern.args if arg.role != PARAMETER)
        line = f"    out = k.{kern.name}({args})  # {kern.shape} per point"
    kind = PROBLEM_KINDS.get(module.kind)
    commands = [c for c in (kind.commands if kind else ()) if c not in ("analyze", "describe")]
    if commands:
        line += f"; then `nhgen {commands[0]} SPEC`"
    return line


def _same_names(specs) -> bool:
    """True (after saying so) when two specs share a ``name:``, i.e. one output folder."""
    first = {}
    for spec in specs:
        if spec.name in first:
            print(f"nhgen: {first[spec.name]} and {spec.path} both have name: {spec.name}; expected "
                  f"one spec per name (each writes <output>/{spec.name}/); nothing written",
                  file=sys.stderr)
            return True
        first[spec.name] = spec.path
    return False


def _kernels_for(spec, spec_path, out_root, quiet, choice="auto"):
    """The generated module of a loaded spec, regenerated first if missing or stale:
    ``--kernels`` ``choice`` (gen.runtime.planner_kernels), the choice printed once."""
    from gen.freshness import ensure_fresh
    from gen.runtime import planner_kernels

    notify = None if quiet else (lambda message: print(message, file=sys.stderr))
    folder = ensure_fresh(spec, spec_path, out_root, notify, _progress(quiet))
    say = _progress(quiet) or (lambda message: None)
    say(f"loading the kernels from {folder}/")
    chosen = planner_kernels(folder, choice)  # KernelChoiceError: main() reports it
    say(chosen.message)
    return folder, chosen.module


def _write_json(path, data) -> Path:
    import json

    from gen.emit.write import write_file_atomic

    return write_file_atomic(path, json.dumps(data, indent=2) + "\n")


def _outputs_clash(args) -> str | None:
    """Why the output files of ``plan``/``regrasp`` may not be written, or None.

    An output may not be the spec itself (``--out spec.yaml`` would replace it) nor another
    output of the same run.
    """
    from gen.emit.write import same_file

    outputs = [("--out", args.out)] + ([("--plot", args.plot)] if args.plot else [])
    for i, (option, path) in enumerate(outputs):
        if same_file(path, args.spec):
            return f"{option} {path} is the spec file itself; choose another output file"
        for other, other_path in outputs[:i]:
            if same_file(path, other_path):
                return f"{option} and {other} are the same file ({path})"
    return None


def _not_for_kind(spec, command) -> bool:
    """True (after saying so) when the kind of ``spec`` (gen.kinds) does not take ``command``."""
    from gen.kinds import kind_of

    kind = kind_of(spec)
    if command in kind.commands:
        return False
    instead = " or ".join(f"`nhgen {other} {spec.path}`" for other in kind.commands)
    print(f"nhgen: {spec.path} is a {kind.kind} spec: `nhgen {command}` does not apply; "
          f"use {instead or f'`nhgen generate {spec.path}`'}", file=sys.stderr)
    return True


def _no_matplotlib(written) -> bool:
    """True (after saying so) when --plot cannot be drawn because matplotlib is missing;
    ``written``: what was written before the plot (the message says it is there)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(f"nhgen: --plot needs matplotlib, which is not installed; the {written} was written", file=sys.stderr)
        return True
    return False


def _not_explorable(spec, command) -> bool:
    """True (after saying so) when ``spec`` is not a radial_harmonics object rolling on one
    plane finger, the only system ``nhgen explore`` and ``nhgen study`` simulate (specs of
    other kinds, e.g. a regrasp arm, have no object at all)."""
    if getattr(spec.object, "kind", None) == "radial_harmonics" and len(spec.fingers or ()) == 1:
        return False
    print(f"nhgen: {spec.path}: {command} needs a radial_harmonics object and one plane finger "
          "(like examples/harmonic_on_plane.yaml)", file=sys.stderr)
    return True


def _choose_method(args, spec, folder, k):
    """The planner to run, or None (after saying why the asked-for one does not apply)."""
    from gen.planners.registry import choose

    method, why = choose(args.method, k, spec.name, spec.path)
    if method is None:
        print(f"nhgen: {why}", file=sys.stderr)
        return None
    if args.method == "auto" and not args.quiet:
        print(f"method: {method} ({why})", file=sys.stderr)
    return method


def _finish(args, plan, plot) -> int:
    """Write plan.json, print the plan's summary, and the plot if asked for."""
    out = _write_json(args.out, plan.as_json())
    for line in plan.summary():
        print(line)
    print(f"plan written to {out}")
    if args.plot:
        from gen.emit.write import atomic_path

        with atomic_path(args.plot) as tmp:
            plot(tmp)
        print(f"plot written to {args.plot}")
    return EXIT_OK


def _spec_for(args, command):
    """The spec of ``args.spec`` for ``command``, or None after saying why not (exit 2): an
    output that would overwrite the spec or the other output, or a kind the command does not take."""
    from gen.spec import load_spec

    clash = _outputs_clash(args)
    if clash:
        print(f"nhgen: {clash}", file=sys.stderr)
        return None
    spec = load_spec(args.spec)
    return None if _not_for_kind(spec, command) else spec


def cmd_plan(args) -> int:
    import numpy as np

    from gen.planners.registry import PLANNERS
    from gen.planners.states import StateSyntaxError, parse_state

    spec = _spec_for(args, "plan")
    if spec is None:
        return EXIT_BAD_INPUT
    from gen.contact.system import check_names, state_names

    check_names(spec)
    try:  # fully, against the state the kernels will have, before any (re)generation
        parse_state(args.from_, state_names(spec), "--from")
        parse_state(args.to, state_names(spec), "--to")
    except StateSyntaxError as err:
        print(f"nhgen: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    folder, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    try:
        x0 = parse_state(args.from_, k.STATE, "--from")
        xf = parse_state(args.to, k.STATE, "--to")
    except StateSyntaxError as err:
        print(f"nhgen: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    method = _choose_method(args, spec, folder, k)
    if method is None:
        return EXIT_BAD_INPUT
    options = {"T": args.T, "variant": args.variant, "progress": _progress(args.quiet)}
    truth = None
    if args.execute_on:  # before planning: a wrong TRUE_SPEC costs no work
        truth = _true_kernels(args, k)
        if truth is None:
            return EXIT_BAD_INPUT
    try:
        plan = PLANNERS[method].plan(k, x0, xf, options)
    except Exception as err:  # PlanningError, SingularityError: say what and where
        print(f"nhgen: planning failed: {err}", file=sys.stderr)
        return EXIT_FAILED
    plan.for_problem(spec.name, k.STATE, x0, xf)
    if truth is not None:
        status = _execute_on(args, spec, k, truth, x0, xf, plan, options)
        if status != EXIT_OK:
            return status

    def plot(path):
        from gen.planners.plot import object_chart, plot_plan

        t, xs = plan.trajectory
        chart = object_chart(spec.object) if getattr(spec, "object", None) is not None else None
        plot_plan(t, np.asarray(xs), k.STATE, path, f"{spec.name}: {method} plan", plan.interval,
                  k=k, chart=chart)

    return _finish(args, plan, plot)


def _true_kernels(args, k):
    """``(spec, kernels)`` of ``plan --execute-on TRUE``, or None after saying why not."""
    from gen.spec import load_spec

    true_spec = load_spec(args.execute_on)
    if _not_for_kind(true_spec, "plan"):
        return None
    _, true_k = _kernels_for(true_spec, args.execute_on, args.output, args.quiet)
    if (tuple(true_k.STATE), tuple(true_k.INPUTS)) != (tuple(k.STATE), tuple(k.INPUTS)):
        print(f"nhgen: --execute-on {args.execute_on}: its state {true_k.STATE} and inputs {true_k.INPUTS} differ "
              f"from {args.spec}'s {k.STATE}, {k.INPUTS}", file=sys.stderr)
        return None
    return true_spec, true_k


def _execute_on(args, spec, k, truth, x0, xf, plan, options) -> int:
    """``plan --execute-on TRUE``: run the plan on TRUE's kernels and replan (on SPEC's) from the
    reached state until the goal error there is below --tol; the rounds go into plan.json."""
    from gen.planners.execute import close_loop, nearest_goal
    from gen.planners.registry import PLANNERS

    true_spec, true_k = truth
    first = [plan]

    def plan_from(x):
        if first:
            return first.pop()
        return PLANNERS[args.replan_method].plan(k, x, nearest_goal(k, x, xf), options)

    say = None if args.quiet else (lambda line: print(f"  … {line}", file=sys.stderr))
    try:
        rounds, converged = close_loop(plan_from, true_k, k, x0, xf, tol=args.tol, max_rounds=args.rounds, say=say)
    except Exception as err:  # PlanningError, PlannerSingularity: say what and where
        print(f"nhgen: replanning failed: {err}", file=sys.stderr)
        return EXIT_FAILED
    plan.extra["execution"] = {"on": true_spec.name, "tol": args.tol, "replan_method": args.replan_method,
                               "converged": converged, "rounds": [r.as_json() for r in rounds]}
    plan.summary_lines.append(
        f"executed on {true_spec.name} (the plan's model is {spec.name}): goal error after each round "
        + ", ".join(f"{r.error:.2e}" for r in rounds)
        + (f"; below {args.tol:g} after {len(rounds)} round(s)" if converged else f"; NOT below {args.tol:g}"))
    if not converged:
        _write_json(args.out, plan.as_json())
        print("\n".join(plan.summary()))
        print(f"nhgen: the goal error on {true_spec.name} stayed {rounds[-1].error:.3e} >= {args.tol:g} after "
              f"{len(rounds)} round(s) (a round that does not halve the error stops the loop: the estimate is "
              f"too poor); plan written to {args.out}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def chunk_size(text) -> int:
    """``regrasp --chunk-size``: a whole multiple of the sweep's seed block."""
    from gen.sweep import BLOCK

    value = _whole(text)
    if value < BLOCK or value % BLOCK:
        raise argparse.ArgumentTypeError(f"expected a whole multiple of {BLOCK} samples; got {text!r}")
    return value


def scheduler_address(text) -> str:
    """``regrasp --scheduler``: a dask.distributed scheduler address such as tcp://host:8786."""
    if not text.strip() or any(c.isspace() for c in text):
        raise argparse.ArgumentTypeError(f"expected a scheduler address such as tcp://host:8786; got {text!r}")
    return text


def _sweep_for(args):
    """The sweep options of ``regrasp``: --serial, --workers, --scheduler, $NHGEN_SCHEDULER."""
    from gen.sweep import SweepOptions

    return SweepOptions(serial=args.serial, workers=args.workers, scheduler=args.scheduler,
                        chunk_size=args.chunk_size)


def cmd_regrasp(args) -> int:
    import numpy as np

    from gen.planners.registry import PLANNERS, PlanFailed
    from gen.spec import load_spec

    clash = _outputs_clash(args)
    if clash:
        print(f"nhgen: {clash}", file=sys.stderr)
        return EXIT_BAD_INPUT
    spec = load_spec(args.spec)
    if _not_for_kind(spec, "regrasp"):
        return EXIT_BAD_INPUT
    folder, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    r = spec.regrasp
    if tuple(k.SIGMA) != r.sigma_names:
        print(f"nhgen: {folder} has σ = {k.SIGMA}, not the spec's box entries {r.sigma_names}", file=sys.stderr)
        return EXIT_FAILED
    p = np.array(list(k.PARAMS.values()), float)  # the spec's arm and task values (regenerated if stale)
    overrides = {"p_feasible": args.p_feasible, "smax": args.smax}
    if args.samples is not None:
        overrides["n_samples"] = args.samples
    from gen.planners.skip import SkipOptions, sample_count
    from gen.sweep import ProgressLine, SweepError

    overrides["sweep"] = _sweep_for(args)
    total = args.samples or sample_count(SkipOptions().p_max, args.p_feasible)
    line = None if args.quiet else ProgressLine(total)
    overrides["on_chunk"] = line
    options = {"p": p, "cost": r.cost, "seed": args.seed, "box": r.box, "overrides": overrides,
               "progress": _progress(args.quiet)}
    try:
        plan = PLANNERS["skip"].plan(k, r.lower, r.upper, options)
    except PlanFailed as err:
        print(f"nhgen: {spec.name}: {err}", file=sys.stderr)
        return EXIT_FAILED
    except SweepError as err:
        print(f"nhgen: {spec.name}: {err}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if line is not None:
            line.close()
    plan.for_problem(spec.name, k.SIGMA)
    sigma, t_r, t_g = plan.raw.sigma, plan.extra["t_r"], plan.extra["t_g"]

    def plot(path):
        from gen.planners.plot import plot_regrasp, plot_regrasp_spatial

        draw = plot_regrasp_spatial if hasattr(k, "skeleton") else plot_regrasp  # a spatial arm: 3-D view
        draw(k, sigma, p, path, f"{spec.name}: t_r = {t_r:.3f} s, t_g = {t_g:.3f} s, "
                     f"at rest at {plan.extra['t_rest']:.3f} s")

    return _finish(args, plan, plot)


def timing_noise(text) -> float:
    """``throw --timing-noise``: a standard deviation in seconds, finite and >= 0."""
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a standard deviation >= 0 [s]; got {text!r}")
    return value


def trial_count(text) -> int:
    """``throw --trials``: a whole number >= 0 (0: the nominal throw only)."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0; got {text!r}")
    return value


def cmd_throw(args) -> int:
    """Simulate a throw: spec, kernels (regenerated when stale), report, throw.json, plot."""
    from gen.planners import throw as throwing

    clash = _outputs_clash(args)
    if clash:
        print(f"nhgen: {clash}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from gen.spec import load_spec

    spec = load_spec(args.spec)
    if _not_for_kind(spec, "throw"):
        return EXIT_BAD_INPUT
    folder, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    noise = k.THROW["noise"]
    trials = noise["trials"] if args.trials is None else args.trials
    seed_ = noise["seed"] if args.seed is None else args.seed
    sigma = noise["timing"] if args.timing_noise is None else args.timing_noise
    from gen.sweep import ProgressLine, SweepError

    line = None if args.quiet or not trials else ProgressLine(trials, unit="trials", found="hits")
    try:
        data, lines, runs = throwing.report(k, None, trials, seed_, sigma, spec.name, _progress(args.quiet),
                                            sweep=_sweep_for(args), on_chunk=line)
    except SweepError as err:  # no scheduler, or a chunk failed on a worker
        print(f"nhgen: {spec.name}: {err}", file=sys.stderr)
        return EXIT_FAILED
    except (RuntimeError, ValueError, FloatingPointError) as err:  # e.g. a joint motion that is not finite
        print(f"nhgen: {spec.name}: the simulation failed: {err}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if line is not None:
            line.close()
    out = _write_json(args.out, data)
    for line in lines:
        print(line)
    print(f"throw written to {out}")
    if args.plot:
        from gen.emit.write import atomic_path

        with atomic_path(args.plot) as tmp:
            throwing.plot_throw(k, runs, tmp, f"{spec.name}: released at t = {data['nominal']['t_release'] or float('nan'):.4f} s "
                                f"({data['nominal']['cause']})")
        print(f"plot written to {args.plot}")
    if data["nominal"]["cause"] not in throwing.RELEASED:
        print(f"nhgen: {spec.name}: the ball is not thrown ({data['nominal']['cause']})", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def cmd_analyze(args) -> int:
    from gen.contact import build_system
    from gen.lie.report import format_report
    from gen.pipeline import analyze_spec
    from gen.spec import LieSpec, load_spec

    spec = load_spec(args.spec)
    if _not_for_kind(spec, "analyze"):
        return EXIT_BAD_INPUT
    if spec.kind == "grasp":  # strata and the decoupling condition (5) (gen/grasp/report.py)
        from gen.grasp.report import format_grasp_report

        print(format_grasp_report(spec, _progress(args.quiet), samples=min(args.samples, 20)))
        return EXIT_OK
    depth = args.depth if args.depth is not None else (spec.lie or LieSpec()).depth
    from gen.lie.budget import check_depth_argument, check_spec_depth

    if args.depth is not None:  # the Lie stage's limit, checked before any derivation
        problem = check_depth_argument(spec, depth, args.force, _progress(args.quiet))
        if problem:
            print(f"nhgen: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    else:
        check_spec_depth(spec, depth, args.force, _progress(args.quiet))
    system = build_system(spec, _progress(args.quiet))
    report = analyze_spec(spec, system, depth, _progress(args.quiet), samples=args.samples)
    print(format_report(report, system))
    return EXIT_OK


def cmd_describe(args) -> int:
    from gen.describe import describe
    from gen.spec import load_spec

    if _not_for_kind(load_spec(args.spec), "describe"):
        return EXIT_BAD_INPUT
    print(describe(args.spec, latex=args.latex, progress=_progress(args.quiet)))
    return EXIT_OK


# -- explore / reconstruct (gen.reconstruct; docs/theory.md §8) ---------------------------


def noise_level(text) -> float:
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a noise level >= 0; got {text!r}")
    return value


def degree(text) -> int:
    from gen.reconstruct.harmonics import MAX_DEGREE

    value = _whole(text)
    if not 0 <= value <= MAX_DEGREE:
        raise argparse.ArgumentTypeError(f"expected a degree between 0 and {MAX_DEGREE}; got {text!r}")
    return value


def regularisation(text):
    if text.strip().lower() == "gcv":
        return "gcv"
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a lambda >= 0 or 'gcv'; got {text!r}")
    return value


def cmd_explore(args) -> int:
    import tempfile

    from gen.emit.write import atomic_path, same_file
    from gen.reconstruct import data
    from gen.reconstruct.explore import explore
    from gen.spec import load_spec

    if same_file(args.out, args.spec):
        print(f"nhgen: --out {args.out} is the spec file itself; choose another output file", file=sys.stderr)
        return EXIT_BAD_INPUT
    spec = load_spec(args.spec)
    if _not_explorable(spec, "explore"):
        return EXIT_BAD_INPUT
    if args.steps < 2 * args.runs:
        print(f"nhgen: --steps {args.steps} is fewer than 2 samples for each of the {args.runs} runs", file=sys.stderr)
        return EXIT_BAD_INPUT
    _, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    shape = spec.object.shape
    true_object = {"surface": "radial_harmonics", "normalization": shape.get("normalization", "orthonormal"),
                   "scale": float(shape.get("scale", 1)),
                   "coefficients": [[int(l), int(s), float(f)] for l, s, f in shape["coefficients"]]}
    with tempfile.TemporaryDirectory(prefix="nhgen-explore-") as work:
        regrasps = []
        for j, (axis, angle) in enumerate(REGRASP_TURNS[:args.runs - 1], start=2):
            from gen.reconstruct.rotate import axis_rotation, turned_kernels

            Q = axis_rotation(axis, angle)
            if not args.quiet:
                print(f"run {j}: generating the kernels of the object turned {angle:g} deg about its body "
                      f"{axis} axis (numpy, in a temporary folder)", file=sys.stderr)
            regrasps.append((Q, turned_kernels(true_object, Q, f"{spec.name}_turn{j}", work, _progress(args.quiet))))
        try:
            arrays, header = explore(k, args.steps, args.noise, args.seed, dt=args.dt, progress=_progress(args.quiet),
                                     regrasps=regrasps)
        except ValueError as err:
            print(f"nhgen: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except RuntimeError as err:
            print(f"nhgen: {err}", file=sys.stderr)
            return EXIT_FAILED
    header.update({"spec": str(args.spec), "object": true_object})
    with atomic_path(args.out) as tmp:
        data.save(tmp, arrays, header)
    runs = "" if args.runs == 1 else f" in {args.runs} runs ({', '.join(str(r['stop'] - r['start']) for r in header['runs'])} samples)"
    print(f"{args.steps} samples over {arrays['t'][-1]:g} s{runs}, noise sigma {args.noise:g}; written to {args.out}")
    return EXIT_OK


# the known turn of each further grasp (run 2, run 3): about the body axis, in degrees. Run 2
# puts the first chart's poles (the body z axis) on its equator; run 3 the body y axis, the
# poles of run 2's chart, on its own equator (its poles are the body x axis).
REGRASP_TURNS = (("x", 90.0), ("y", 90.0))


def spec_name(text) -> str:
    from gen.reconstruct.spec import NAME

    if not NAME.fullmatch(text):
        raise argparse.ArgumentTypeError("expected a spec name (a letter, then letters, digits or _, "
                                         f"at most 64 characters); got {text!r}")
    return text


def penalty_exponent(text) -> float:
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a penalty exponent r >= 0; got {text!r}")
    return value


def cmd_reconstruct(args) -> int:
    import numpy as np

    from gen.emit.write import atomic_path, same_file, write_file_atomic
    from gen.reconstruct import data
    from gen.reconstruct.fit import FitError, fit
    from gen.reconstruct.reckon import dead_reckon
    from gen.reconstruct.spec import spec_text, summary

    outputs = [("--out", args.out)] + [(o, p) for o, p in (("--plot", args.plot), ("--grid", args.grid)) if p]
    for option, path in outputs:
        if same_file(path, args.data):
            print(f"nhgen: {option} {path} is the data file itself; choose another output file", file=sys.stderr)
            return EXIT_BAD_INPUT
    for i, (first, a) in enumerate(outputs):
        for second, b in outputs[i + 1:]:
            if same_file(a, b):
                print(f"nhgen: {first} and {second} are the same file ({a})", file=sys.stderr)
                return EXIT_BAD_INPUT
    name = args.name or Path(args.out).stem.replace("-", "_")
    try:
        spec_name(name)
    except argparse.ArgumentTypeError as err:
        print(f"nhgen: the spec name from --out {args.out}: {err}; pass --name", file=sys.stderr)
        return EXIT_BAD_INPUT
    progress = _progress(args.quiet)
    try:
        arrays, header = data.load(args.data)
        if progress:
            progress(f"dead reckoning {len(arrays['t'])} samples")
        points = dead_reckon(arrays, header)
        if progress:
            progress(f"fitting N = {args.degree}, lambda = {args.lam}")
        result = fit(points.u, points.v, points.rho, args.degree, args.lam, args.r, zonal=args.zonal)
    except (data.DataError, FitError) as err:
        print(f"nhgen: {args.data}: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    write_file_atomic(args.out, spec_text(name, result, Path(args.data).name, points.drift))
    for line in summary(result, points.drift):
        print(line)
    true = header.get("object")
    if true:
        from gen.reconstruct.harmonics import radius

        truth = {(l, s): f for l, s, f in true["coefficients"]}
        fitted = result.as_dict()
        err = max(abs(fitted.get(ls, 0.0) - truth.get(ls, 0.0)) for ls in set(fitted) | set(truth))
        rng = np.random.default_rng(0)
        u, v = rng.uniform(-np.pi, np.pi, 20000), np.arcsin(rng.uniform(-1, 1, 20000))
        rms = float(np.sqrt(np.mean((result.radius(u, v) - radius(truth, u, v)) ** 2)))
        print(f"against the true object: max coefficient error {err:.3g}, RMS radial error {rms:.3g} (whole sphere)")
    print(f"spec written to {args.out}")
    if args.plot:
        from gen.reconstruct.plot import plot_fit

        if _no_matplotlib("spec"):
            return EXIT_FAILED
        with atomic_path(args.plot) as tmp:
            plot_fit(tmp, result, points.points, {(l, s): f for l, s, f in true["coefficients"]} if true else None)
        print(f"plot written to {args.plot}")
    if args.grid:
        from gen.reconstruct.plot import GRID_DEGREES, GRID_LAMBDAS, plot_grid

        try:
            fits = {(N, lam): fit(points.u, points.v, points.rho, N, lam, args.r, zonal=args.zonal)
                    for N in GRID_DEGREES for lam in GRID_LAMBDAS}
        except FitError as err:
            print(f"nhgen: --grid: {err}; the spec was written", file=sys.stderr)
            return EXIT_FAILED
        with atomic_path(args.grid) as tmp:
            plot_grid(tmp, fits, points.u, points.v, points.rho,
                      {(l, s): f for l, s, f in true["coefficients"]} if true else None)
        print(f"grid of fits written to {args.grid}")
    return EXIT_OK


# -- study (gen.reconstruct.study: explore + reconstruct over (noise, seed) x (N, lambda) on gen.sweep) --


def _list_of(text, one, what):
    """Comma-separated values, each checked by ``one``, none twice."""
    items = [part.strip() for part in str(text).split(",")]
    if not items or any(not part for part in items):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {what}; got {text!r}")
    values = []
    for part in items:
        try:
            value = one(part)
        except argparse.ArgumentTypeError as err:
            raise argparse.ArgumentTypeError(f"{part!r} in {text!r}: {err}") from None
        if value in values:
            raise argparse.ArgumentTypeError(f"expected each value at most once; got {part!r} twice in {text!r}")
        values.append(value)
    return tuple(values)


def degree_list(text) -> tuple:
    """``study --degrees``: e.g. 5,7,9."""
    return _list_of(text, degree, "degrees")


def lambda_list(text) -> tuple:
    """``study --lambdas``: numbers >= 0 and 'gcv', e.g. 0,0.002,0.05,gcv."""
    return _list_of(text, regularisation, "lambdas (numbers >= 0 or gcv)")


def noise_list(text) -> tuple:
    """``study --noise``: e.g. 0,0.003,0.01."""
    return _list_of(text, noise_level, "noise levels")


def study_file(text) -> str:
    """``study --out``: a .csv or .json file."""
    from gen.reconstruct.study_report import FORMATS

    output_file(text)
    if Path(text).suffix.lower() not in FORMATS:
        raise argparse.ArgumentTypeError(f"expected a file name ending in {' or '.join(FORMATS)}; got {text!r}")
    return text


def _study_sweep(args):
    """The sweep options of ``study``: --serial, --workers, --scheduler, $NHGEN_SCHEDULER (its
    --chunk-size counts explorations, not samples: run_study takes it apart)."""
    from gen.sweep import SweepOptions

    return SweepOptions(serial=args.serial, workers=args.workers, scheduler=args.scheduler)


def cmd_study(args) -> int:
    import contextlib
    import tempfile

    from gen.emit.write import atomic_path, write_file_atomic
    from gen.reconstruct.study import StudyGrid, run_study, true_coefficients
    from gen.reconstruct.study_report import plot_study, progress_line, summary_lines, table_text
    from gen.spec import load_spec
    from gen.sweep import SweepError

    if args.steps < 2 * args.runs:
        print(f"nhgen: --steps {args.steps} is fewer than 2 samples for each of the {args.runs} runs", file=sys.stderr)
        return EXIT_BAD_INPUT
    spec = load_spec(args.spec)
    if _not_explorable(spec, "study"):
        return EXIT_BAD_INPUT
    _, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    shape = spec.object.shape
    true_object = {"normalization": shape.get("normalization", "orthonormal"), "scale": float(shape.get("scale", 1)),
                   "coefficients": [[int(l), int(s), float(f)] for l, s, f in shape["coefficients"]]}
    grid = StudyGrid(noises=args.noise, seeds=args.seeds, degrees=args.degrees, lambdas=args.lambdas, steps=args.steps,
                     dt=args.dt, runs=args.runs, r=args.r, seed=args.seed)
    sweep = _study_sweep(args)
    say = None if args.quiet else (lambda message: print(message, file=sys.stderr, flush=True))
    with contextlib.ExitStack() as stack:
        work = args.turned_dir or stack.enter_context(tempfile.TemporaryDirectory(prefix="nhgen-study-"))
        turned = []
        for j, (axis, angle) in enumerate(REGRASP_TURNS[:args.runs - 1], start=2):
            from gen.reconstruct.rotate import axis_rotation, turned_kernels

            Q = axis_rotation(axis, angle)
            if say:
                say(f"run {j}: generating the kernels of the object turned {angle:g} deg about its body {axis} axis "
                    f"(numpy, in {work})")
            turned.append((Q, turned_kernels(true_object, Q, f"{spec.name}_turn{j}", work, _progress(args.quiet))))
        line = None if args.quiet else progress_line(grid.tasks)
        try:
            study = run_study(k, true_coefficients(true_object), grid, turned=turned, sweep=sweep,
                              chunk_size=args.chunk_size, on_task=line, say=say)
        except SweepError as err:  # no scheduler, or a chunk failed on a worker
            print(f"nhgen: {spec.name}: {err}", file=sys.stderr)
            return EXIT_FAILED
        finally:
            if line is not None:
                line.close()
    write_file_atomic(args.out, table_text(study, args.out, spec.name))
    for text in summary_lines(study):
        print(text)
    print(f"study written to {args.out}")
    if args.plot:
        if _no_matplotlib("study"):
            return EXIT_FAILED
        with atomic_path(args.plot) as tmp:
            plot_study(tmp, study, f"{spec.name}: whole-sphere RMS radius error, {grid.seeds} seeds, {grid.steps} samples, "
                                   f"{grid.runs} run(s)")
        print(f"plot written to {args.plot}")
    return EXIT_OK


def rotation(text):
    """``AXIS:ANGLE`` for ``nhgen gait --rotate``: AXIS x, y, z (optionally signed) or three
    numbers 'a,b,c'; ANGLE in degrees."""
    axis_text, sep, angle_text = str(text).rpartition(":")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected AXIS:ANGLE (e.g. z:180 or -1,1,1:60); got {text!r}")
    named = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}
    sign, name = (-1, axis_text[1:]) if axis_text.startswith("-") and axis_text[1:] in named else (1, axis_text)
    if name in named:
        axis = tuple(sign * a for a in named[name])
    else:
        try:
            axis = tuple(float(part) for part in axis_text.split(","))
        except ValueError:
            axis = ()
        if len(axis) != 3 or not all(math.isfinite(a) for a in axis) or not any(axis):
            raise argparse.ArgumentTypeError(f"AXIS: expected x, y, z or three numbers a,b,c not all 0; "
                                             f"got {axis_text!r}")
    try:
        angle = float(angle_text)
    except ValueError:
        angle = math.nan
    if not math.isfinite(angle) or angle == 0:
        raise argparse.ArgumentTypeError(f"ANGLE: expected a non-zero number of degrees; got {angle_text!r}")
    return axis, angle


def cmd_gait(args) -> int:
    import numpy as np

    spec = _spec_for(args, "gait")
    if spec is None:
        return EXIT_BAD_INPUT
    folder, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    from gen.planners.gait import GaitError, plan_gait, plan_json, plot_gait

    axis, degrees = args.rotate
    say = _progress(args.quiet)
    try:
        plan = plan_gait(k, np.array(axis, float), math.radians(degrees), say=say)
    except GaitError as err:
        print(f"nhgen: {spec.name}: {err}", file=sys.stderr)
        return EXIT_FAILED
    data = {"spec": spec.name, **plan_json(plan, k)}
    out = _write_json(args.out, data)
    lifts = sum(1 for step in plan.steps if step.kind == "lift")
    print(f"{spec.name}: gait turning the object {degrees:g}° about ({', '.join(f'{a:g}' for a in axis)})")
    print(f"  {plan.segments} segments, {len(plan.steps)} flows, {lifts} lifts of {plan.lift_height:g}; "
          f"at least {plan.min_contacts} fingers in contact")
    print(f"  orientation error {plan.orientation_error:.3g} rad; contact coordinates within "
          f"{plan.contact_error:.3g} of the nominal path; worst force-closure margin {plan.worst_margin:.3g}")
    if plan.clearance is not None or plan.fingertip_distance is not None:
        tips = (f"fingertips at least {plan.fingertip_distance:.3g} apart ({' and '.join(plan.fingertip_pair)})"
                if plan.fingertip_distance is not None else "fingertips not checked (not spheres)")
        print(f"  lifted fingers clear the object by {plan.clearance:.3g}; {tips}" if plan.clearance is not None
              else f"  {tips}")
    print(f"plan written to {out}")
    if args.plot:
        from gen.emit.write import atomic_path

        with atomic_path(args.plot) as tmp:
            plot_gait(plan, k, tmp, f"{spec.name}: {degrees:g}° gait")
        print(f"plot written to {args.plot}")
    return EXIT_OK


def cmd_simulate(args) -> int:
    """Time-step a contact_dynamics spec's task (gen.planners.hybrid) and report its modes."""
    spec = _spec_for(args, "simulate")
    if spec is None:
        return EXIT_BAD_INPUT
    if spec.contact.task is None:
        print(f"nhgen: {args.spec} has no contact_dynamics.task: nothing to simulate", file=sys.stderr)
        return EXIT_BAD_INPUT
    folder, k = _kernels_for(spec, args.spec, args.output, args.quiet, args.kernels)
    from gen.planners.hybrid import plot_simulation, simulate_task

    say = _progress(args.quiet) or (lambda message: None)
    say(f"simulating {spec.name} ({args.method})")
    result = simulate_task(k, method=args.method, tol=args.tol)
    out = _write_json(args.out, result.as_json(spec.name))
    for line in result.summary(spec.name):
        print(line)
    print(f"simulation written to {out}")
    if args.plot:
        from gen.emit.write import atomic_path

        with atomic_path(args.plot) as tmp:
            plot_simulation(result, tmp, f"{spec.name}: block path and contact modes")
        print(f"plot written to {args.plot}")
    if result.failure:
        print(f"nhgen: {spec.name}: simulation stopped: {result.failure}", file=sys.stderr)
        return EXIT_FAILED
    if max(abs(result.error)) > args.tol:
        print(f"nhgen: {spec.name}: goal not reached within --tol {args.tol:g} m", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _parents() -> dict:
    """argparse parent parsers for the options several commands share."""
    quiet = argparse.ArgumentParser(add_help=False)
    quiet.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    force = argparse.ArgumentParser(add_help=False)
    force.add_argument("--force", action="store_true",
                       help="lift the Lie stage's size limit (lie.depth or --depth; see README, Limits)")
    kernels = argparse.ArgumentParser(add_help=False)
    kernels.add_argument("-o", "--output", default="generated", metavar="DIR", type=output_dir,
                         help="where the generated kernels live, (re)generated when missing or stale "
                              "(default generated/)")
    kernels.add_argument("--kernels", choices=("auto", "numpy", "c"), default="auto",
                         help="kernels to plan on: auto (default) takes the compiled C ones when the folder "
                              "has them (generate with --backend numpy,casadi,c) and they build, else numpy; "
                              "numpy or c force one (c fails when it cannot be built)")
    outputs = argparse.ArgumentParser(add_help=False)
    outputs.add_argument("--out", default="plan.json", metavar="FILE", type=output_file,
                         help="plan file (default plan.json; schema in README, Planning)")
    outputs.add_argument("--plot", metavar="FILE.png", type=plot_file,
                         help="also plot the plan (any format matplotlib writes: .png, .pdf, .svg, …)")
    return {"quiet": quiet, "force": force, "kernels": kernels, "outputs": outputs}


def _sweep_options(parser, work: str, serial_work: str) -> None:
    """--workers | --scheduler | --serial (mutually exclusive) of a command that runs on gen.sweep;
    ``work`` / ``serial_work`` say what the cluster / this process then does."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help=f"{work} on a local cluster of N worker processes, one thread each "
                            "(default: the machine's cores; a single chunk runs in this process)")
    where.add_argument("--scheduler", type=scheduler_address, default=None, metavar="ADDRESS",
                       help="use the dask.distributed scheduler at ADDRESS (tcp://host:8786) instead "
                            "(default: $NHGEN_SCHEDULER when set and --workers is not given)")
    where.add_argument("--serial", action="store_true", help=f"no dask: {serial_work} in this process")


def build_parser() -> argparse.ArgumentParser:
    from gen.planners.registry import motion_planners

    shared = _parents()
    parser = argparse.ArgumentParser(prog="nhgen", description=DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="store_true", help="print the generator version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    g = sub.add_parser("generate", parents=[shared["quiet"], shared["force"]], help="derive a spec and write its kernels",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Derive each SPEC and write generated/<name>/{numpy_kernels.py, "
                                   "casadi_kernels.py, manifest.json} atomically.",
                       epilog="examples:\n"
                              "  nhgen generate examples/sphere_on_sphere.yaml\n"
                              "  nhgen generate examples/*.yaml -o /tmp/kernels --backend numpy\n"
                              "  nhgen generate examples/*.yaml --check   # CI: exit 1 if outputs are stale")
    g.add_argument("specs", nargs="+", metavar="SPEC", help="YAML spec file(s)")
    g.add_argument("-o", "--output", default="generated", metavar="DIR", type=output_dir,
                   help="output root, a folder (default: generated/)")
    from gen.backends import BACKENDS, DEFAULT_BACKENDS

    g.add_argument("--backend", default=",".join(DEFAULT_BACKENDS), metavar="LIST", type=backend_list,
                   help=f"comma-separated backends, each at most once: {', '.join(BACKENDS)} "
                        f"(default: {','.join(DEFAULT_BACKENDS)})")
    g.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 with a diff if the outputs would change")
    g.add_argument("--prune", action="store_true",
                   help="also remove the nhgen outputs under DIR that no given SPEC produces "
                        "(with --check: only report them, exit 1 if any)")
    g.set_defaults(func=cmd_generate)

    a = sub.add_parser("analyze", parents=[shared["quiet"], shared["force"]], help="controllability: growth vector, nilpotency, extended basis",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Compute the Lie brackets of SPEC's vector fields up to a depth, "
                                   "the growth vector and LARC rank, nilpotency, the degree of "
                                   "nonholonomy, and an extended basis spanning the tangent space, "
                                   "and say in plain words whether the system is controllable.",
                       epilog="examples:\n"
                              "  nhgen analyze examples/sphere_on_sphere.yaml\n"
                              "  nhgen analyze examples/chained_form.yaml --depth 5")
    a.add_argument("spec", metavar="SPEC")
    a.add_argument("--depth", type=positive_int, default=None,
                   help="bracket degree >= 1 (default: the spec's lie.depth, else 3)")
    a.add_argument("--samples", type=positive_int, default=200,
                   help="seeded sample states (>= 1) for numeric ranks and singular points (default 200)")
    a.set_defaults(func=cmd_analyze)

    pl = sub.add_parser("plan", parents=[shared["outputs"], shared["kernels"], shared["quiet"]], help="plan a motion on the generated kernels and check it by simulation",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Steer SPEC's system from --from to --to. States are comma-separated "
                                    "values in the generated module's STATE order, or name=value pairs; "
                                    "values may be constant expressions such as -pi/4. The kernels are "
                                    "(re)generated first when missing or stale. The final state and error "
                                    "come from an independent simulation of the generated ODE.",
                        epilog="examples:\n"
                               "  nhgen plan examples/harmonic_on_plane.yaml \\\n"
                               "      --from 'x_f=0,y_f=0,u_o=-pi/4,v_o=pi/4,psi=0' \\\n"
                               "      --to 'x_f=2,y_f=1,u_o=pi/4,v_o=-pi/4,psi=0' --plot plan.png\n"
                               "  nhgen plan examples/chained_form.yaml --method ls --from 0,0,0,0 --to 1,0.5,-0.5,0.3\n"
                               "  nhgen plan estimate.yaml --from ... --to ... --execute-on examples/harmonic_on_plane.yaml")
    pl.add_argument("spec", metavar="SPEC")
    pl.add_argument("--from", dest="from_", required=True, metavar="STATE")
    pl.add_argument("--to", required=True, metavar="STATE")
    planners = motion_planners()
    pl.add_argument("--method", choices=("auto", *planners), default="auto",
                    help="; ".join(f"{name}: {planner.help}" for name, planner in planners.items())
                         + "; auto (default): the first that applies, in that order")
    pl.add_argument("--variant", choices=("auto", "1-A", "1-B", "steps"), default="auto",
                    help="triangular plan, after Remark 1 of Bicchi et al. (1995): 1-A (12 intervals, v_f != v_0), "
                         "1-B (14, v_f = v_0), steps (their steps 1-3, 22 intervals); auto picks 1-A or 1-B")
    pl.add_argument("-T", "--T", type=horizon, default=1.0,
                    help=f"interval length (triangular) / horizon (ls): finite, >= {MIN_T:g} (default 1)")
    pl.add_argument("--execute-on", metavar="TRUE_SPEC", default=None,
                    help="execute the plan on another spec's kernels (the true object, when SPEC is an estimate "
                         "written by `nhgen reconstruct`) and replan on SPEC from the state reached there until "
                         "the goal error on TRUE_SPEC is below --tol; the rounds are printed and written to plan.json")
    pl.add_argument("--tol", type=tolerance, default=1e-6, help="goal error for --execute-on (default 1e-6)")
    pl.add_argument("--rounds", type=positive_int, default=8, help="most plans for --execute-on (default 8)")
    pl.add_argument("--replan-method", choices=tuple(planners), default="ls",
                    help="planner of the corrections after the first plan (default ls: local steering, whose "
                         "input shrinks with the distance left)")
    pl.set_defaults(func=cmd_plan)

    rg = sub.add_parser("regrasp", parents=[shared["outputs"], shared["kernels"], shared["quiet"]], help="plan a toss and catch of a regrasp spec with SKIP",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Plan SPEC's dynamic regrasp (a 'regrasp:' spec) with SKIP over the spec's "
                                    "box Σ and cost: N uniform samples, adaptive feasibility checks, then "
                                    "projected gradient descent. The samples are drawn and checked in chunks "
                                    "on a local dask cluster (--workers), an existing one (--scheduler, "
                                    "$NHGEN_SCHEDULER) or in this process (--serial, or a single chunk); "
                                    "the plan is the same in every case. The kernels are (re)generated first "
                                    "when missing or stale. Exit 1 when no sample is feasible.",
                        epilog="examples:\n"
                               "  nhgen regrasp examples/planar3r_regrasp.yaml --seed 0 --plot toss.png\n"
                               "  nhgen regrasp examples/planar3r_regrasp.yaml --seed 1 --out toss.json\n"
                               "  nhgen regrasp examples/planar3r_regrasp.yaml --samples 100000 --workers 2\n"
                               "  nhgen regrasp examples/planar3r_regrasp.yaml --samples 100000 --scheduler tcp://host:8786")
    rg.add_argument("spec", metavar="SPEC")
    rg.add_argument("--seed", type=seed, default=0, help="the sampler's seed, >= 0 (default 0)")
    rg.add_argument("--p-feasible", type=probability, default=0.01, metavar="P",
                    help="stated lower bound on the feasible fraction of Σ, in (0, 1); sets N "
                         "(default 0.01: 459 samples)")
    rg.add_argument("--samples", type=positive_int, default=None, metavar="N",
                    help="override the number of samples (>= 1)")
    _sweep_options(rg, "check the samples", "check every chunk")
    rg.add_argument("--smax", choices=("certified", "grid"), default="certified",
                    help="the slope bound of the adaptive check: certified (interval arithmetic on the emitted "
                         "dpsi_dlam, per lambda piece: cannot step over a violation; default) or grid (1.5 x the "
                         "largest slope on 257 lambda: the heuristic)")
    rg.add_argument("--chunk-size", type=chunk_size, default=10_000, metavar="N",
                    help="samples per task, a multiple of 250 (default 10000); the result does not depend on it")
    rg.set_defaults(func=cmd_regrasp)

    th = sub.add_parser("throw", parents=[shared["kernels"], shared["quiet"]], help="simulate a throw of a throw: spec",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Simulate SPEC's throw (a 'throw:' spec) on its generated kernels: the ball is "
                                    "held until the hand opens, rolls between the two fingers until the normal "
                                    "force reaches zero (or it reaches the fingertips), then flies to the net's "
                                    "plane. Prints the release time, velocity and where the ball crosses the "
                                    "net's plane, the end effector's largest speed and acceleration against the "
                                    "limits, and, over --trials throws with seeded timing noise on the opening, "
                                    "the hit rate (and that of a rigid release without rolling). The trials run in "
                                    "chunks on a local dask cluster (--workers), an existing one (--scheduler, "
                                    "$NHGEN_SCHEDULER) or in this process (--serial, or a single chunk); the "
                                    "results are the same in every case. The kernels are "
                                    "(re)generated first when missing or stale. Exit 1 when the nominal ball is "
                                    "not thrown.",
                        epilog="examples:\n"
                               "  nhgen throw examples/throw_ball.yaml --plot throw.png\n"
                               "  nhgen throw examples/throw_ball.yaml --trials 5000 --seed 1 --timing-noise 0.01\n"
                               "  nhgen throw examples/throw_ball.yaml --trials 100000 --workers 2\n"
                               "  nhgen throw examples/throw_ball.yaml --trials 100000 --scheduler tcp://host:8786")
    th.add_argument("spec", metavar="SPEC")
    th.add_argument("--out", default="throw.json", metavar="FILE", type=output_file,
                    help="result file (default throw.json; keys in README, Throwing)")
    th.add_argument("--plot", metavar="FILE.png", type=plot_file,
                    help="also plot the throw, the rolling phase and the trials' crossings")
    th.add_argument("--trials", type=trial_count, default=None, metavar="N",
                    help="throws with timing noise, >= 0 (default: the spec's noise.trials; 0: none)")
    th.add_argument("--seed", type=seed, default=None, help="the noise's seed, >= 0 (default: the spec's noise.seed)")
    th.add_argument("--timing-noise", type=timing_noise, default=None, metavar="SIGMA",
                    help="standard deviation of the opening time [s], >= 0 (default: the spec's noise.timing)")
    _sweep_options(th, "run the trials", "run every chunk")
    th.add_argument("--chunk-size", type=chunk_size, default=10_000, metavar="N",
                    help="trials per task, a multiple of 250 (default 10000); the result does not depend on it")
    th.set_defaults(func=cmd_throw)

    ga = sub.add_parser("gait", parents=[shared["quiet"], shared["kernels"]], help="plan a finger gait turning a grasped object (grasp: specs)",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Plan and simulate a stratified finger gait (Goodwine's five steps) that "
                                    "turns the object of a grasp: spec while the fingers stay at their "
                                    "stations, lifting one at a time; force closure is checked at every "
                                    "stratum switch and a plan that loses it is refused.",
                        epilog="examples:\n"
                               "  nhgen gait examples/four_fingers_sphere.yaml --rotate -1,1,1:60\n"
                               "  nhgen gait examples/four_fingers_sphere.yaml --rotate z:180 --plot gait.png")
    ga.add_argument("spec", metavar="SPEC")
    ga.add_argument("--rotate", required=True, type=rotation, metavar="AXIS:ANGLE",
                    help="palm-frame axis (x, y, z, -x, ... or a,b,c) and angle in degrees")
    ga.add_argument("--out", default="plan.json", metavar="FILE", type=output_file,
                    help="plan file (default plan.json)")
    ga.add_argument("--plot", metavar="FILE.png", type=plot_file,
                    help="also plot the turned angle and the fingers' gaps")
    ga.set_defaults(func=cmd_gait)

    d = sub.add_parser("describe", parents=[shared["quiet"]], help="print a spec's states, inputs, forms and fields",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="examples:\n"
                              "  nhgen describe examples/sphere_on_sphere.yaml\n"
                              "  nhgen describe examples/harmonic_on_plane.yaml --latex",
                       description="Derive SPEC and print its state and input order, parameters, "
                                   "each surface's metric, curvature and torsion forms, and G(x).")
    d.add_argument("spec", metavar="SPEC")
    d.add_argument("--latex", action="store_true", help="print LaTeX instead of pretty text")
    d.set_defaults(func=cmd_describe)

    ex = sub.add_parser("explore", parents=[shared["kernels"], shared["quiet"]], help="simulate exploring SPEC's object by rolling it on one flat finger",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Roll SPEC's (true) radial_harmonics object without slipping on one flat finger "
                                    "at rest, along random smooth (sums of sinusoids) relative angular velocities, "
                                    "by integrating the generated kernels; add seeded Gaussian noise to the measured "
                                    "contact points and finger poses; write an exploration .npz (README, Exploring "
                                    "and reconstructing). With --runs 2 or 3 the object is released and grasped "
                                    "again turned by a known rotation between runs (the turned object's kernels are "
                                    "generated in a temporary folder, ~10 s each), so the data cover the whole sphere.",
                        epilog="examples:\n"
                               "  nhgen explore examples/harmonic_on_plane.yaml --steps 40000 --dt 0.001 --noise 0.003 --seed 1 --out data.npz\n"
                               "  nhgen explore examples/harmonic_on_plane.yaml --runs 2 --steps 40000 --dt 0.001 --noise 0.003 --seed 1 --out data.npz")
    ex.add_argument("spec", metavar="SPEC")
    ex.add_argument("--steps", type=positive_int, default=40000, help="samples K (default 40000)")
    ex.add_argument("--dt", type=horizon, default=0.001, help=f"sample interval, >= {MIN_T:g} (default 0.001)")
    ex.add_argument("--noise", type=noise_level, default=0.0, help="noise sigma in length units, >= 0 (default 0)")
    ex.add_argument("--seed", type=seed, default=0, help="seed >= 0 (default 0)")
    ex.add_argument("--runs", type=int, choices=range(1, len(REGRASP_TURNS) + 2), default=1, metavar="R",
                    help="grasps of the object, 1, 2 or 3 (default 1): between runs the gripper releases it and "
                         "grasps it again turned 90 deg about its body x axis (run 2), then y (run 3), so the "
                         "data reach the caps the first chart's poles keep the rolling from; the --steps are "
                         "shared by the runs")
    ex.add_argument("--out", default="exploration.npz", metavar="FILE", type=output_file,
                    help="exploration file (default exploration.npz)")
    ex.set_defaults(func=cmd_explore)

    rc = sub.add_parser("reconstruct", parents=[shared["quiet"]], help="fit a radial_harmonics spec to exploration data",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Dead-reckon the object's pose from DATA, map the contact points into its body "
                                    "frame and fit (1/k) sum (rho_i - sum f_ls Y_ls)^2 + (lambda/4pi) sum [l(l+1)]^r f_ls^2 "
                                    "(orthonormal Y_ls: both terms means over the sphere; stacked least squares); write a radial_harmonics spec with the fit's residual, "
                                    "coefficient uncertainties and coverage in its description.",
                        epilog="examples:\n"
                               "  nhgen reconstruct data.npz --degree 9 --lambda gcv --out object.yaml --plot fit.png\n"
                               "  nhgen reconstruct data.npz --degree 4 --zonal --lambda gcv --out estimate.yaml")
    rc.add_argument("data", metavar="DATA")
    rc.add_argument("--degree", type=degree, default=9, help="highest degree N (default 9)")
    rc.add_argument("--lambda", dest="lam", type=regularisation, default=0.002,
                    help="regularisation weight >= 0, or 'gcv' (generalised cross-validation) (default 0.002)")
    rc.add_argument("--r", type=penalty_exponent, default=1.0, help="penalty exponent r >= 0 (default 1)")
    rc.add_argument("--zonal", action="store_true",
                    help="fit only the s = 0 harmonics: the object is known to be a body of revolution about its "
                         "body z axis (then the fitted spec has a triangular form and `nhgen plan` can use the "
                         "triangular planner on it)")
    rc.add_argument("--name", default=None, type=spec_name,
                    help="spec name: a letter, then letters, digits or _ (default: the --out file's stem)")
    rc.add_argument("--out", default="object.yaml", metavar="FILE", type=output_file, help="spec file (default object.yaml)")
    rc.add_argument("--plot", metavar="FILE.png", type=plot_file, help="also plot the fit (like Fig. 4 of the paper)")
    rc.add_argument("--grid", metavar="FILE.png", type=plot_file,
                    help="also plot fits over N = 5, 7, 9 and lambda = 2e-5, 2e-3, 5e-2 (meridian profiles "
                         "with the data and, when known, the true surface): the trade-off of the paper's Fig. 4")
    rc.set_defaults(func=cmd_reconstruct)
    st = sub.add_parser("study", parents=[shared["kernels"], shared["quiet"]],
                        help="explore and reconstruct SPEC's object over noise levels, seeds, degrees N and lambdas",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="A reconstruction study of SPEC's (true) radial_harmonics object: for each noise "
                                    "level and seed, one simulated exploration (as `nhgen explore`: rolling on one flat "
                                    "finger, seeded noise, --runs grasps) dead-reckoned into body-frame points, then "
                                    "fitted at every (N, lambda) of the grid (as `nhgen reconstruct`; the exploration is "
                                    "not repeated per fit). Each fit is measured against the spec's true object: the "
                                    "largest and the RMS coefficient error, the whole-sphere RMS radius error (an exact "
                                    "quadrature), the RMS residual on the data and, for gcv, the lambda GCV chose. The "
                                    "explorations run on a local dask cluster (--workers), an existing one (--scheduler, "
                                    "$NHGEN_SCHEDULER) or in this process (--serial, or a single exploration); the table "
                                    "is the same bytes in every case. Prints the best (N, lambda) per noise level and "
                                    "the grid of errors; writes the table (--out .csv or .json) and, with --plot, the "
                                    "error against N per lambda, a panel per noise level (README, Reconstruction "
                                    "studies). Exit 1 when the sweep fails.",
                        epilog="examples:\n"
                               "  nhgen study examples/harmonic_on_plane.yaml --degrees 2,4,6 --lambdas 0,0.002,gcv \\\n"
                               "      --noise 0,0.003 --seeds 2 --steps 8000 --out study.csv --plot study.png\n"
                               "  nhgen study examples/harmonic_on_plane.yaml --runs 2 --steps 60000 --degrees 5,7,9 \\\n"
                               "      --lambdas 0,0.002,0.05,gcv --noise 0,0.003,0.01 --seeds 4 --workers 2 --out study.json\n"
                               "  nhgen study examples/harmonic_on_plane.yaml --scheduler tcp://host:8786 --seeds 16 \\\n"
                               "      --runs 2 --turned-dir /shared/nhgen-turned --out study.csv")
    st.add_argument("spec", metavar="SPEC")
    st.add_argument("--degrees", type=degree_list, default=(5, 7, 9), metavar="N,N,...",
                    help="degrees N of the fits, comma-separated (default 5,7,9)")
    st.add_argument("--lambdas", type=lambda_list, default=(0.0, 0.002, 0.05, "gcv"), metavar="L,L,...",
                    help="regularisation weights >= 0 and/or gcv, comma-separated (default 0,0.002,0.05,gcv)")
    st.add_argument("--noise", type=noise_list, default=(0.0, 0.003, 0.01), metavar="S,S,...",
                    help="noise sigmas in length units, >= 0, comma-separated (default 0,0.003,0.01)")
    st.add_argument("--seeds", type=positive_int, default=4, help="explorations per noise level, >= 1 (default 4)")
    st.add_argument("--seed", type=seed, default=0,
                    help="master seed >= 0: the explorations' seeds are spawned from it (default 0)")
    st.add_argument("--steps", type=positive_int, default=40000, help="samples per exploration (default 40000)")
    st.add_argument("--dt", type=horizon, default=0.001, help=f"sample interval, >= {MIN_T:g} (default 0.001)")
    st.add_argument("--runs", type=int, choices=range(1, len(REGRASP_TURNS) + 2), default=1, metavar="R",
                    help="grasps per exploration, 1, 2 or 3, as `nhgen explore --runs` (default 1)")
    st.add_argument("--r", type=penalty_exponent, default=1.0, help="penalty exponent r >= 0 (default 1)")
    _sweep_options(st, "run the explorations", "run every exploration")
    st.add_argument("--chunk-size", type=positive_int, default=1, metavar="E",
                    help="explorations per task, >= 1 (default 1); the table does not depend on it")
    st.add_argument("--turned-dir", type=output_dir, default=None, metavar="DIR",
                    help="where --runs 2|3 generate the turned object's kernels (default: a temporary folder, "
                         "removed at the end); on a remote cluster a folder every worker reads at the same path")
    st.add_argument("--out", default="study.csv", metavar="FILE", type=study_file,
                    help="result table, .csv or .json (default study.csv)")
    st.add_argument("--plot", metavar="FILE.png", type=plot_file,
                    help="also plot the whole-sphere error against N, a line per lambda, a panel per noise level")
    st.set_defaults(func=cmd_study)
    sm = sub.add_parser("simulate", parents=[shared["kernels"], shared["quiet"]],
                        help="time-step a contact_dynamics spec's task through its friction LCP",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Simulate SPEC's task (a 'contact_dynamics:' spec with a task) on the generated "
                                    "kernels: every step solves the frictional LCP of v(t+dt) = K F + b with "
                                    "Lemke's method or projected Gauss-Seidel and reports each contact's mode "
                                    "(stick, slip+, slip-, apart); a PD law with a desired contact force drives "
                                    "the arm. Exit 1 when a step's LCP has no answer (reported) or the final "
                                    "(x, l) misses the goal by more than --tol.",
                        epilog="examples:\n"
                               "  nhgen simulate examples/push_block.yaml --plot push.png\n"
                               "  nhgen simulate examples/push_block.yaml --method pgs --out push.json")
    sm.add_argument("spec", metavar="SPEC")
    sm.add_argument("--method", choices=("lemke", "pgs"), default="lemke",
                    help="LCP solver per step: lemke (default; exact pivoting, lexicographic) or pgs")
    sm.add_argument("--tol", type=tolerance, default=0.01, help="goal tolerance on x and l [m] (default 0.01)")
    sm.add_argument("--out", default="simulation.json", metavar="FILE", type=output_file,
                    help="per-step record (default simulation.json; schema nhgen.simulate/1)")
    sm.add_argument("--plot", metavar="FILE.png", type=plot_file,
                    help="also plot the block's path in the (x, l) plane coloured by the contact modes")
    sm.set_defaults(func=cmd_simulate)
    return parser


def main(argv=None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("nhgen: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _main(argv) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from gen import __version__

        print(f"nhgen {__version__}")
        return EXIT_OK
    if not args.command:  # a usage error: the help goes to stderr, like argparse's own errors
        parser.print_help(sys.stderr)
        print("nhgen: error: a COMMAND is required", file=sys.stderr)
        return EXIT_BAD_INPUT
    from gen.runtime import KernelChoiceError
    from gen.spec import SpecError

    try:
        return args.func(args)
    except SpecError as err:
        print(f"nhgen: bad spec\n{err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KernelChoiceError as err:  # --kernels c that cannot be had
        print(f"nhgen: {err}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
