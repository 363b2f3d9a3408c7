"""nhgen's command line: thin argument parsing over the ``gen`` package.

Exit codes: 0 success; 1 ``--check`` found outputs that would change (or a run failed);
2 a bad spec or bad usage (the message names file:line, key path, what was expected).
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

DESCRIPTION = """\
nhgen derives rolling-contact kinematics symbolically from a YAML spec and emits fast
numpy and CasADi kernels.

  nhgen generate examples/sphere_on_sphere.yaml      # writes generated/sphere_on_sphere/
  nhgen generate examples/*.yaml --check             # exit 1 (with a diff) if outputs would change
  nhgen describe examples/sphere_on_sphere.yaml      # states, inputs, forms, fields
  nhgen analyze examples/sphere_on_sphere.yaml       # controllability, P. Hall basis
"""


def _progress(quiet):
    if quiet:
        return None
    return lambda message: print(f"  … {message}", file=sys.stderr, flush=True)


def _diff(old: str, new: str, name: str) -> str:
    return "".join(difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                        f"{name} (on disk)", f"{name} (would be generated)"))


def cmd_generate(args) -> int:
    from gen.emit import write_tree_atomic
    from gen.pipeline import generate

    backends = tuple(b.strip() for b in args.backend.split(",") if b.strip())
    for b in backends:
        if b not in ("numpy", "casadi"):
            print(f"nhgen: unknown backend {b!r}; expected numpy and/or casadi", file=sys.stderr)
            return EXIT_BAD_INPUT
    results = []
    for spec_path in args.specs:
        if not args.quiet:
            print(f"generating {spec_path}", file=sys.stderr)
        result = generate(spec_path, backends, _progress(args.quiet))
        for note in result.notes:
            print(f"note: {note}", file=sys.stderr)
        results.append(result)
    out_root = Path(args.output)
    if args.check:
        changed = 0
        for result in results:
            folder = out_root / result.name
            # __pycache__ appears when the kernels are imported; it is not an output.
            on_disk = ({p.name for p in folder.iterdir() if p.name != "__pycache__"}
                       if folder.is_dir() else set())
            for name, text in sorted(result.files.items()):
                path = folder / name
                old = path.read_text(encoding="utf-8") if path.is_file() else ""
                if old != text:
                    changed += 1
                    sys.stdout.write(_diff(old, text, str(path)) or f"{path}: differs\n")
            for extra in sorted(on_disk - set(result.files)):
                changed += 1
                print(f"{folder / extra}: would be removed")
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
    if results and not args.quiet:
        first = out_root / results[0].name
        print("\nuse the kernels from Python:\n"
              "    from gen.runtime import load_kernels\n"
              f"    k = load_kernels({str(first)!r})\n"
              "    G = k.vector_fields(x)   # x: (..., len(k.STATE)) → (..., n, m)")
    return EXIT_OK


def cmd_analyze(args) -> int:
    from gen.contact import build_system
    from gen.lie import analyze
    from gen.lie.report import format_report
    from gen.spec import load_spec

    spec = load_spec(args.spec)
    system = build_system(spec, _progress(args.quiet))
    depth = args.depth or int((spec.lie or {}).get("depth", 3))
    report = analyze(system, depth, (spec.lie or {}).get("basis"), _progress(args.quiet),
                     samples=args.samples)
    print(format_report(report, system))
    return EXIT_OK


def cmd_describe(args) -> int:
    from gen.describe import describe

    print(describe(args.spec, latex=args.latex))
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nhgen", description=DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="store_true", help="print the generator version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    g = sub.add_parser("generate", help="derive a spec and write its kernels",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Derive each SPEC and write generated/<name>/{numpy_kernels.py, "
                                   "casadi_kernels.py, manifest.json} atomically.",
                       epilog="examples:\n"
                              "  nhgen generate examples/sphere_on_sphere.yaml\n"
                              "  nhgen generate examples/*.yaml -o /tmp/kernels --backend numpy\n"
                              "  nhgen generate examples/*.yaml --check   # CI: exit 1 if outputs are stale")
    g.add_argument("specs", nargs="+", metavar="SPEC", help="YAML spec file(s)")
    g.add_argument("-o", "--output", default="generated", metavar="DIR",
                   help="output root (default: generated/)")
    g.add_argument("--backend", default="numpy,casadi", metavar="LIST",
                   help="comma-separated backends: numpy, casadi (default: both)")
    g.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 with a diff if the outputs would change")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    g.set_defaults(func=cmd_generate)

    a = sub.add_parser("analyze", help="controllability: growth vector, nilpotency, extended basis",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Compute the Lie brackets of SPEC's vector fields up to a depth, "
                                   "the growth vector and LARC rank, nilpotency, the degree of "
                                   "nonholonomy, and an extended basis spanning the tangent space, "
                                   "and say in plain words whether the system is controllable.",
                       epilog="examples:\n"
                              "  nhgen analyze examples/sphere_on_sphere.yaml\n"
                              "  nhgen analyze examples/chained_form.yaml --depth 5")
    a.add_argument("spec", metavar="SPEC")
    a.add_argument("--depth", type=int, default=None,
                   help="bracket degree (default: the spec's lie.depth, else 3)")
    a.add_argument("--samples", type=int, default=200,
                   help="seeded sample states for numeric ranks and singular points (default 200)")
    a.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    a.set_defaults(func=cmd_analyze)

    d = sub.add_parser("describe", help="print a spec's states, inputs, forms and fields",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="examples:\n"
                              "  nhgen describe examples/sphere_on_sphere.yaml\n"
                              "  nhgen describe examples/harmonic_on_plane.yaml --latex",
                       description="Derive SPEC and print its state and input order, parameters, "
                                   "each surface's metric, curvature and torsion forms, and G(x).")
    d.add_argument("spec", metavar="SPEC")
    d.add_argument("--latex", action="store_true", help="print LaTeX instead of pretty text")
    d.set_defaults(func=cmd_describe)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from gen import __version__

        print(f"nhgen {__version__}")
        return EXIT_OK
    if not args.command:
        parser.print_help()
        return EXIT_BAD_INPUT
    from gen.spec import SpecError

    try:
        return args.func(args)
    except SpecError as err:
        print(f"nhgen: bad spec\n{err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
