"""Determinism: the same spec and generator version give byte-identical files, whatever the
hash seed, working directory, spec location or output path; and generated files carry no
machine-specific text (absolute paths, user or host names, dates, times)."""

from __future__ import annotations

import getpass
import os
import re
import shutil
import socket
import subprocess
import sys

import pytest

from conftest import EXAMPLES, GOLDEN_ROOT, ROOT, subprocess_env

CHEAP_SPECS = ("sphere_on_sphere", "harmonic_on_plane")
FILES = ("casadi_kernels.py", "manifest.json", "numpy_kernels.py")

FORBIDDEN = {
    "absolute path /work": re.compile(r"/work"),
    "absolute path /tmp": re.compile(r"/tmp"),
    "absolute path /home": re.compile(r"/home"),
    "absolute path /root": re.compile(r"/root"),
    "a date YYYY-MM-DD": re.compile(r"(?<!\d)\d{4}-\d{2}-\d{2}(?!\d)"),
    "a time HH:MM:SS": re.compile(r"(?<!\d)\d{1,2}:\d{2}:\d{2}(?!\d)"),
    "a carriage return": re.compile(r"\r"),
}


def _word(name):
    return re.compile(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])")


def machine_patterns(*extra_paths) -> dict:
    """FORBIDDEN plus this machine's user/host names and the given paths."""
    patterns = dict(FORBIDDEN)
    patterns[f"the checkout path {ROOT}"] = re.compile(re.escape(str(ROOT)))
    for path in extra_paths:
        patterns[f"the path {path}"] = re.compile(re.escape(str(path)))
    names = {"user name": getpass.getuser(), "host name": socket.gethostname(),
             "node name": os.uname().nodename}
    for what, name in names.items():
        if name and len(name) >= 2:
            patterns[f"the {what} {name!r}"] = _word(name)
            short = name.split(".")[0]
            if short != name and len(short) >= 2:
                patterns[f"the {what} {short!r}"] = _word(short)
    return patterns


def leaks(text: str, patterns: dict) -> list[str]:
    found = []
    for what, pattern in patterns.items():
        for match in pattern.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            found.append(f"line {line}: {what}: {text.splitlines()[line - 1][:120]!r}")
            break
    return found


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_two_processes_with_different_hash_seeds_cwds_and_paths_agree(tmp_path):
    # Run A: seed 0; specs copied next to it and given relative; relative output root.
    cwd_a = tmp_path / "a"
    (cwd_a / "specs").mkdir(parents=True)
    for name in CHEAP_SPECS:
        shutil.copyfile(EXAMPLES / f"{name}.yaml", cwd_a / "specs" / f"{name}.yaml")
    out_a = cwd_a / "out"
    args_a = [f"specs/{name}.yaml" for name in CHEAP_SPECS] + ["-o", "out"]
    # Run B: seed 12345; a different, deeper cwd; the checkout's specs by absolute path; absolute output.
    cwd_b = tmp_path / "b" / "somewhere" / "else"
    cwd_b.mkdir(parents=True)
    out_b = tmp_path / "elsewhere" / "generated_here"
    args_b = [str(EXAMPLES / f"{name}.yaml") for name in CHEAP_SPECS] + ["-o", str(out_b)]

    procs = [subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "generate", *args, "-q"], cwd=cwd,
                              env=subprocess_env(PYTHONHASHSEED=seed), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
             for cwd, args, seed in ((cwd_a, args_a, "0"), (cwd_b, args_b, "12345"))]
    try:
        outputs = [p.communicate(timeout=240) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    for p, (out, err) in zip(procs, outputs):
        assert p.returncode == 0, f"exit {p.returncode}\n{out}\n{err}"

    tree_a, tree_b = _tree(out_a), _tree(out_b)
    assert sorted(tree_a) == sorted(f"{n}/{f}" for n in CHEAP_SPECS for f in FILES)
    assert sorted(tree_a) == sorted(tree_b)
    different = [name for name in tree_a if tree_a[name] != tree_b[name]]
    assert not different, (f"PYTHONHASHSEED=0 and =12345 (different cwd/paths) gave different bytes for "
                           f"{different}")

    patterns = machine_patterns(tmp_path, cwd_a, cwd_b, out_a, out_b)
    for name, data in tree_a.items():
        found = leaks(data.decode("utf-8"), patterns)
        assert not found, f"{name} leaks machine-specific text:\n" + "\n".join(found)


COMMITTED = sorted(p.relative_to(GOLDEN_ROOT).as_posix() for p in GOLDEN_ROOT.rglob("*")
                   if p.is_file() and "__pycache__" not in p.parts)


def test_there_are_committed_files_to_scan():
    assert len(COMMITTED) >= 3 * 5, COMMITTED


@pytest.mark.parametrize("name", COMMITTED)
def test_committed_file_has_no_paths_names_or_timestamps(name):
    text = (GOLDEN_ROOT / name).read_bytes().decode("utf-8")
    found = leaks(text, machine_patterns())
    assert not found, f"generated/{name} contains machine-specific text:\n" + "\n".join(found)


def test_leak_patterns_catch_what_they_should():
    patterns = machine_patterns("/x/y")
    for bad in ("see /work/main/x", "/tmp/abc", "/home/alice", "/root/x", "built 2024-05-01",
                "at 12:34:56", "a\r\nb", "path /x/y/z"):
        assert leaks(bad, patterns), bad
    assert not leaks("x = a[..., 0]\nsha256: d8c482d63eba52\nu_o = ±π/2\n1e-9\n", patterns)
