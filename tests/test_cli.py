"""End-to-end behaviour of ``cli.py``: bad specs, atomic writes, help, describe, generate output."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import GOLDEN_ROOT, ROOT, run_cli

GOOD = """\
name: blob
description: a ball on a flat finger
parameters: {r_o: 1.0}
object:
  surface: sphere
  radius: r_o
fingers:
  - {name: f, surface: plane, contact: soft_finger}
"""
GOOD_LINES = GOOD.splitlines(True)
FILES = ("casadi_kernels.py", "manifest.json", "numpy_kernels.py")


def snapshot(root: Path) -> dict[str, bytes]:
    """Every entry below ``root`` (folders as None), so stray temp folders show up too."""
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


@dataclass
class Previous:
    work: Path  # cwd of the CLI runs; spec files are written here and named relatively
    out: Path  # output root holding blob/ from the good spec
    result: subprocess.CompletedProcess
    files: dict[str, bytes]


@pytest.fixture(scope="module")
def previous(tmp_path_factory) -> Previous:
    """The good spec (name: blob) generated once into an output root shared by this module."""
    work = tmp_path_factory.mktemp("cli_work")
    out = tmp_path_factory.mktemp("cli_out")
    (work / "good.yaml").write_text(GOOD, encoding="utf-8")
    result = run_cli("generate", "good.yaml", "-o", out, cwd=work)
    assert result.returncode == 0, result.stderr
    files = snapshot(out)
    assert sorted(files) == ["blob"] + [f"blob/{f}" for f in FILES]
    return Previous(work, out, result, files)


def _replace_line(number: int, new: str) -> str:
    lines = list(GOOD_LINES)
    lines[number - 1] = new
    return "".join(lines)


HOSTILE = "__import__('os').system('echo hi > PWNED')"

# id -> (spec text, line, key path, words of 'expected', words of 'got', words of the hint or None)
BAD_SPECS = {
    "unknown_key": (_replace_line(6, "  radiu: r_o\n"), 6, "object.radiu",
                    "one of the keys", "unknown key 'radiu'", "did you mean 'radius'?"),
    "unknown_symbol": (_replace_line(6, "  radius: r_x\n"), 6, "object.radius",
                       "an expression of numbers", "unknown symbol 'r_x'", "did you mean 'r_o'?"),
    "hostile_expression": (_replace_line(6, f'  radius: "{HOSTILE}"\n'), 6, "object.radius",
                           "an expression of numbers", "unknown function '__import__'", "functions: sin"),
    # the '{' opened on line 4 is never closed; PyYAML notices on line 5 and names line 4 in the hint
    "invalid_yaml": ("".join(GOOD_LINES[:3]) + "object: {surface: sphere, radius: r_o\n"
                     + "".join(GOOD_LINES[6:]), 5, "top level",
                     "valid YAML", "expected ',' or '}'", "flow mapping (from line 4)"),
    "refused_chart_empty_domain": (
        "".join(GOOD_LINES[:3]) + textwrap.dedent("""\
            object:
              surface: parametric
              c: [cos(u)*cos(v), -cos(u)*sin(v), sin(u)]
              domain: {u: [1.2, -1.2], v: [-3, 3]}
              interior_point: [0, 0, 0]
            """) + "".join(GOOD_LINES[6:]), 7, "object.domain.u",
        "[lo, hi] with lo < hi", "[6/5, -6/5]", None),
    "refused_chart_torus_minor_too_big": (
        _replace_line(3, "parameters: {R: 1.0, r: 2.0}\n").replace(
            "  surface: sphere\n  radius: r_o\n", "  surface: torus\n  major_radius: R\n  minor_radius: r\n"),
        7, "object.minor_radius", "a minor_radius smaller than the major_radius", "r = 2.00000", None),
}


def assert_spec_error(stderr: str, file: str, line: int, key_path: str, expected: str, got: str,
                      hint: str | None):
    """stderr reads ``nhgen: bad spec`` then ``FILE:LINE: KEYPATH: expected …; got …`` (+ hint)."""
    assert "Traceback" not in stderr, stderr
    assert stderr.startswith("nhgen: bad spec\n") or "\nnhgen: bad spec\n" in stderr, stderr
    pattern = re.compile(rf"^{re.escape(file)}:{line}: {re.escape(key_path)}: expected (?P<expected>.+?); "
                         rf"got (?P<got>.+)$", re.M)
    match = pattern.search(stderr)
    assert match, f"no '{file}:{line}: {key_path}: expected …; got …' line in stderr:\n{stderr}"
    assert expected in match["expected"], stderr
    assert got in match["got"], stderr
    if hint is not None:
        hints = re.findall(r"^  hint: (.+)$", stderr, re.M)
        assert any(hint in h for h in hints), stderr


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_bad_spec_exits_2_with_a_located_message_and_leaves_outputs_untouched(previous, case):
    text, line, key_path, expected, got, hint = BAD_SPECS[case]
    assert text.startswith("name: blob\n")  # the same name as the good spec: it would overwrite blob/
    name = f"bad_{case}.yaml"
    (previous.work / name).write_text(text, encoding="utf-8")

    result = run_cli("generate", name, "-o", previous.out, cwd=previous.work)

    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert_spec_error(result.stderr, name, line, key_path, expected, got, hint)
    assert snapshot(previous.out) == previous.files, "a bad spec changed the earlier outputs"
    assert "wrote" not in result.stdout
    if case == "hostile_expression":
        for folder in (previous.work, Path.cwd(), Path(tempfile.gettempdir()), ROOT):
            assert not (folder / "PWNED").exists(), f"the hostile expression ran: {folder / 'PWNED'}"


INWARD_CHART = "".join(GOOD_LINES[:3]) + textwrap.dedent("""\
    object:
      surface: parametric
      c: [cos(u)*cos(v), cos(u)*sin(v), sin(u)]
      domain: {u: [-1.2, 1.2], v: [-3, 3]}
      interior_point: [0, 0, 0]
    """) + "".join(GOOD_LINES[6:])


def test_inward_parametric_chart_is_refused_or_fixed(previous, tmp_path):
    """THEORY §2: a chart whose x × y points into the body (here the sphere chart without the
    minus sign, with interior_point at the centre) must be refused clearly or fixed, never
    emitted with an inward normal."""
    out = tmp_path / "out"
    shutil.copytree(previous.out, out)
    before = snapshot(out)
    (tmp_path / "inward.yaml").write_text(INWARD_CHART, encoding="utf-8")

    result = run_cli("generate", "inward.yaml", "-o", out, cwd=tmp_path)

    if result.returncode == 2:  # refused
        assert "Traceback" not in result.stderr
        assert re.search(r"^inward\.yaml:\d+: object(\.[a-z_]+)?: expected .+", result.stderr, re.M), result.stderr
        assert re.search(r"normal|orient|inward|outward", result.stderr), result.stderr
        assert snapshot(out) == before
        return
    assert result.returncode == 0, (result.returncode, result.stderr)
    from gen.runtime import load_kernels
    import numpy as np

    k = load_kernels(out / "blob")
    x = np.random.default_rng(0).uniform(-1.0, 1.0, size=(16, len(k.STATE)))
    normal = k.frame_object(x)[..., :, 2]
    outward = np.einsum("bi,bi->b", normal, k.position_object(x) - np.zeros(3))
    assert np.all(outward > 0), (
        "BUG: an inward-normal parametric chart was accepted (exit 0) and emitted with N pointing "
        f"into the body: N·(c − interior_point) = {np.round(outward, 3)}; nothing in gen/ uses "
        "Surface.outward / interior_point (the orientation check gen.geometry.orientation named in "
        "gen/geometry/catalogue.py does not exist)")


def test_inward_parametric_chart_without_interior_point_is_refused_or_fixed(previous, tmp_path):
    """The same inward chart with no interior_point: the generator cannot tell inside from
    outside, so it must refuse (e.g. require interior_point) or orient it by a documented
    default (checked here against the origin, like the radial kinds) -- never emit it as is."""
    out = tmp_path / "out"
    shutil.copytree(previous.out, out)
    before = snapshot(out)
    (tmp_path / "inward.yaml").write_text(INWARD_CHART.replace("  interior_point: [0, 0, 0]\n", ""),
                                          encoding="utf-8")

    result = run_cli("generate", "inward.yaml", "-o", out, cwd=tmp_path)

    if result.returncode == 2:
        assert "Traceback" not in result.stderr
        assert re.search(r"^inward\.yaml:\d+: object(\.[a-z_]+)?: expected .+", result.stderr, re.M), result.stderr
        assert snapshot(out) == before
        return
    assert result.returncode == 0, (result.returncode, result.stderr)
    from gen.runtime import load_kernels
    import numpy as np

    k = load_kernels(out / "blob")
    x = np.random.default_rng(0).uniform(-1.0, 1.0, size=(16, len(k.STATE)))
    outward = np.einsum("bi,bi->b", k.frame_object(x)[..., :, 2], k.position_object(x))
    assert np.all(outward > 0), (
        "BUG: a parametric chart without interior_point is not orientation-checked: this inward chart "
        f"(N·c = {np.round(outward, 3)}) was accepted (exit 0) and emitted with an inward normal "
        "(catalogue._parametric sets outward=None and orientation.chart_problem then checks nothing)")


DEGENERATE_CHART = "".join(GOOD_LINES[:3]) + textwrap.dedent("""\
    object:
      surface: parametric
      c: [u + v, u + v, 0]
      domain: {u: [-1, 1], v: [-1, 1]}
    """) + "".join(GOOD_LINES[6:])


def test_degenerate_parametric_chart_is_a_spec_error(previous):
    """c_u × c_v ≡ 0: not a surface chart; expect exit 2 and a located message, not a traceback."""
    (previous.work / "degenerate.yaml").write_text(DEGENERATE_CHART, encoding="utf-8")

    result = run_cli("generate", "degenerate.yaml", "-o", previous.out, cwd=previous.work)

    assert snapshot(previous.out) == previous.files
    tail = result.stderr.strip().splitlines()[-1:] or [""]
    assert result.returncode == 2 and "Traceback" not in result.stderr, (
        f"BUG: a degenerate parametric chart crashes the generator (exit {result.returncode}, "
        f"{tail[0]!r}) instead of a SpecError 'degenerate.yaml:6: object.c: expected a regular chart "
        f"(c_u × c_v ≠ 0) …' with exit 2")
    assert re.search(r"^degenerate\.yaml:\d+: object(\.c)?: expected ", result.stderr, re.M), result.stderr


# -- atomic writes ------------------------------------------------------------------------


def test_failure_while_writing_leaves_the_previous_folder_intact(previous, tmp_path, monkeypatch):
    import cli
    from gen.emit import write as write_module

    out = tmp_path / "out"
    spec = previous.work / "good.yaml"
    assert cli.main(["generate", str(spec), "-o", str(out), "-q"]) == 0
    before = snapshot(out)
    assert sorted(before) == ["blob"] + [f"blob/{f}" for f in FILES]

    real_open = open
    opened = []

    def open_then_fail(path, *args, **kwargs):
        opened.append(Path(path))
        if len(opened) > 1:
            raise OSError(28, "No space left on device (injected by the test)")
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(write_module, "open", open_then_fail, raising=False)
    with pytest.raises(OSError, match="injected"):
        cli.main(["generate", str(spec), "-o", str(out), "-q"])

    assert len(opened) == 2, "the patched open was not used inside write_tree_atomic's loop"
    assert opened[0].parent.parent == out and opened[0].parent.name.startswith(".blob.")
    assert snapshot(out) == before, "a failed write changed the previous outputs or left temp folders"


def test_failure_while_swapping_folders_restores_the_previous_folder(tmp_path, monkeypatch):
    from gen.emit import write as write_module
    from gen.emit import write_tree_atomic

    target = tmp_path / "out" / "blob"
    write_tree_atomic(target, {"a.py": "old a\n", "manifest.json": "{}\n"})
    before = snapshot(tmp_path / "out")

    class SwapFails:
        """``os`` whose second ``replace`` (staging → target) fails."""

        def __init__(self):
            self.calls = 0

        def __getattr__(self, name):
            return getattr(os, name)

        def replace(self, src, dst):
            self.calls += 1
            if self.calls == 2:
                raise OSError("injected swap failure")
            return os.replace(src, dst)

    flaky = SwapFails()
    monkeypatch.setattr(write_module, "os", flaky)
    with pytest.raises(OSError, match="injected swap failure"):
        write_tree_atomic(target, {"a.py": "new a\n", "b.py": "new b\n"})
    assert flaky.calls >= 2
    assert snapshot(tmp_path / "out") == before


def test_a_successful_write_replaces_the_folder_exactly(tmp_path):
    from gen.emit import write_tree_atomic

    target = tmp_path / "out" / "blob"
    write_tree_atomic(target, {"a.py": "old\n", "stale.py": "x\n"})
    write_tree_atomic(target, {"a.py": "new\n", "b.py": "b\n"})
    assert snapshot(tmp_path / "out") == {"blob": None, "blob/a.py": b"new\n", "blob/b.py": b"b\n"}


def test_written_folder_has_ordinary_permissions(tmp_path):
    """The output folder is created via tempfile.mkdtemp (mode 0700); after the swap it should
    have the permissions a plain mkdir gives (0777 & ~umask), like the files inside it."""
    from gen.emit import write_tree_atomic

    umask = os.umask(0)
    os.umask(umask)
    target = tmp_path / "out" / "blob"
    write_tree_atomic(target, {"a.py": "a\n"})
    expected = 0o777 & ~umask
    file_mode = (target / "a.py").stat().st_mode & 0o777
    assert file_mode == 0o666 & ~umask
    mode = target.stat().st_mode & 0o777
    assert mode == expected, (
        f"BUG (gen/emit/write.py): write_tree_atomic leaves {target.name}/ with mode {oct(mode)} (from "
        f"tempfile.mkdtemp), not {oct(expected)}; other users cannot read generated/<name>/")


# -- help, describe, generate's report ----------------------------------------------------


@pytest.mark.parametrize("command", ["", "generate", "describe"])
def test_help_exits_0_and_shows_examples(command):
    args = [command, "--help"] if command else ["--help"]
    result = run_cli(*args)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert out.startswith(f"usage: nhgen {command}".rstrip()), out
    shown = command or "generate"
    assert re.search(rf"nhgen {shown} examples/\S+\.yaml", out), (
        f"BUG: `nhgen {command} --help`".replace("  ", " ")
        + f" shows no example invocation (like `nhgen {shown} examples/sphere_on_sphere.yaml`):\n{out}")


def test_version():
    from gen import __version__

    result = run_cli("--version")
    assert (result.returncode, result.stdout.strip()) == (0, f"nhgen {__version__}")


def test_describe_prints_state_order_and_forms():
    import json

    manifest = json.loads((GOLDEN_ROOT / "sphere_on_sphere" / "manifest.json").read_text(encoding="utf-8"))
    result = run_cli("describe", "examples/sphere_on_sphere.yaml")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert out.startswith("sphere_on_sphere: ")
    assert f"state x   = ({', '.join(manifest['state'])})" in out
    assert f"inputs u  = ({', '.join(manifest['inputs'])})" in out
    assert "params p  = r_o=1, r_f=0.5" in out
    for label in ("finger f (sphere), chart (u_f, v_f):", "object (sphere), chart (u_o, v_o):"):
        assert label in out
        section = out.split(label, 1)[1]
        for form in ("metric form M =", "curvature form K =", "torsion form T ="):
            assert form in section
    assert "vector fields G(x)" in out
    assert "finger f: chart pole (u_f = ±π/2)" in out


def test_describe_latex_prints_latex():
    result = run_cli("describe", "examples/sphere_on_plane.yaml", "--latex")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "\\" in out
    assert "state x   = (x_f, y_f, u_o, v_o, psi)" in out
    assert r"\left[\begin{matrix}" in out
    assert r"\frac{1}{r_{o}}" in out  # K = I / r_o for the ball
    assert "⎡" not in out  # no pretty-printed matrices in LaTeX mode


def test_describe_of_a_bad_spec_exits_2(previous):
    text, line, key_path, expected, got, hint = BAD_SPECS["unknown_key"]
    (previous.work / "describe_bad.yaml").write_text(text, encoding="utf-8")
    result = run_cli("describe", "describe_bad.yaml", cwd=previous.work)
    assert result.returncode == 2
    assert_spec_error(result.stderr, "describe_bad.yaml", line, key_path, expected, got, hint)


def test_generate_prints_where_files_went_and_how_to_import_them(previous):
    out = previous.result.stdout
    for name in FILES:
        assert f"wrote {previous.out / 'blob' / name}" in out, out
    assert "from gen.runtime import load_kernels" in out
    match = re.search(r"^\s*k = load_kernels\((?P<arg>.+)\)\s*$", out, re.M)
    assert match, out
    assert match["arg"] == repr(str(previous.out / "blob"))
    assert "vector_fields" in out
    # the printed snippet works as printed (from the same cwd)
    snippet = ("import numpy as np\nfrom gen.runtime import load_kernels\n"
               f"k = load_kernels({match['arg']})\n"
               "G = k.vector_fields(np.zeros((4, len(k.STATE))))\n"
               "assert G.shape == (4, len(k.STATE), len(k.INPUTS)), G.shape\n"
               "print(k.STATE)\n")
    check = subprocess.run([sys.executable, "-c", snippet], cwd=previous.work, capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert check.returncode == 0, check.stderr
    assert "('x_f', 'y_f', 'u_o', 'v_o', 'psi')" in check.stdout


def test_generate_quiet_prints_only_the_written_files(previous, tmp_path):
    result = run_cli("generate", "good.yaml", "-o", tmp_path, "-q", cwd=previous.work)
    assert result.returncode == 0
    assert result.stderr == ""
    assert result.stdout.splitlines() == [f"wrote {tmp_path / 'blob' / name}" for name in FILES]
    assert snapshot(tmp_path) == previous.files  # same spec, same bytes


def test_unknown_backend_exits_2(previous):
    result = run_cli("generate", "good.yaml", "--backend", "numpy,fortran", "-o", previous.out, cwd=previous.work)
    assert result.returncode == 2
    assert "unknown backend 'fortran'" in result.stderr
    assert snapshot(previous.out) == previous.files


def test_generate_hint_names_a_kernel_of_the_kind_and_its_command(tmp_path):
    """A kind without vector_fields or psi (throw:) gets a call of a kernel it has, which
    works as printed, and the command that uses its kernels."""
    result = run_cli("generate", ROOT / "examples" / "throw_ball.yaml", "-o", tmp_path)
    assert result.returncode == 0, result.stderr
    line = next(line for line in result.stdout.splitlines() if "out = k." in line)
    assert "nhgen throw SPEC" in line, line
    call = line.split("#")[0].strip()
    assert call == "out = k.ball_in_hand(x, hand)", call
    snippet = ("import numpy as np\nfrom gen.runtime import load_kernels\n"
               f"k = load_kernels({str(tmp_path / 'throw_ball')!r})\n"
               "x, hand = np.zeros(2), np.zeros(12)\n" + call + "\nprint(np.shape(out))\n")
    check = subprocess.run([sys.executable, "-c", snippet], capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert check.returncode == 0, check.stderr
    assert check.stdout.strip() == "(4,)"
