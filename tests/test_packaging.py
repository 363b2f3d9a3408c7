"""A non-editable install works on its own: templates are shipped, the console script is declared.

The checkout is copied first (without VCS data and build leftovers) because pip builds a
local directory in place, which would leave ``build/`` and ``nhgen.egg-info/`` in the checkout.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import shutil
import subprocess
import sys
import tomllib

import pytest

from conftest import EXAMPLES, GOLDEN_ROOT, ROOT

CHECK_INSTALLED = r"""
import pathlib, sys
site, spec, out = map(pathlib.Path, sys.argv[1:4])
import gen, cli
for module in (gen, cli):
    assert pathlib.Path(module.__file__).resolve().is_relative_to(site.resolve()), module.__file__
from gen.emit.render import templates_dir
assert templates_dir().resolve().is_relative_to(site.resolve()), templates_dir()
assert cli.main(["generate", str(spec), "-o", str(out), "-q"]) == 0
import numpy as np
from gen.runtime import load_kernels
k = load_kernels(out / "sphere_on_sphere")
assert pathlib.Path(k.__file__).resolve().is_relative_to(out.resolve()), k.__file__
x = np.random.default_rng(1).uniform(-1.0, 1.0, size=(7, len(k.STATE)))
G = k.vector_fields(x)
assert G.shape == (7, len(k.STATE), len(k.INPUTS)) == (7, 5, 2), G.shape
assert np.all(np.isfinite(G))
print("installed OK", G.shape)
"""


def _wheel_buildable_without_isolation() -> bool:
    """setuptools < 70.1 needs the separate ``wheel`` package to build a wheel."""
    if importlib.util.find_spec("wheel") is not None:
        return True
    version = importlib.metadata.version("setuptools")
    major, minor = (int(part) for part in version.split(".")[:2])
    return (major, minor) >= (70, 1)


def _clean_env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(extra)
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``pip install --no-deps [--no-build-isolation] --target <tmp>/site <copy of the checkout>``."""
    tmp = tmp_path_factory.mktemp("install")
    source = tmp / "nhgen-src"
    # .hypothesis: the example database, which tests running at the same time (pytest -n) may be
    # writing while it is copied
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", "build", "*.egg-info", "__pycache__", ".pytest_cache", ".venv", ".benchmarks", ".hypothesis"))
    site = tmp / "site"
    command = [sys.executable, "-m", "pip", "install", "--no-deps", "--target", str(site),
               "--disable-pip-version-check", "-q", str(source)]
    isolated_because = None
    if _wheel_buildable_without_isolation():
        command.insert(5, "--no-build-isolation")
    else:  # environment limitation, not a project bug: let pip fetch pyproject's build requirements
        isolated_because = "the `wheel` package is missing and setuptools < 70.1"
    result = subprocess.run(command, cwd=tmp, capture_output=True, text=True, timeout=300, env=_clean_env())
    assert result.returncode == 0, (f"{' '.join(command)} failed"
                                    f"{f' (build isolation used: {isolated_because})' if isolated_because else ''}"
                                    f":\n{result.stdout[-3000:]}\n{result.stderr[-5000:]}")
    return site


def test_installed_package_generates_and_runs_without_the_checkout(installed, tmp_path):
    site = installed
    work = tmp_path / "elsewhere"
    work.mkdir()
    spec = work / "sphere_on_sphere.yaml"
    shutil.copyfile(EXAMPLES / "sphere_on_sphere.yaml", spec)
    out = work / "out"
    for template in ("numpy/module.py.j2", "casadi/module.py.j2"):
        assert (site / "gen" / "templates" / template).is_file(), f"template {template} not installed"

    result = subprocess.run([sys.executable, "-c", CHECK_INSTALLED, str(site), str(spec), str(out)], cwd=work,
                            env=_clean_env(PYTHONPATH=str(site)), capture_output=True, text=True, timeout=300)

    assert result.returncode == 0, f"{result.stdout}\n{result.stderr[-5000:]}"
    assert "installed OK" in result.stdout
    for name in ("numpy_kernels.py", "casadi_kernels.py", "manifest.json"):
        assert (out / "sphere_on_sphere" / name).read_bytes() == (GOLDEN_ROOT / "sphere_on_sphere" / name).read_bytes(), (
            f"the installed generator produced a different {name} than the checkout's golden")


def test_every_module_and_template_of_the_checkout_is_installed(installed):
    site = installed
    missing = [p.relative_to(ROOT).as_posix() for p in sorted((ROOT / "gen").rglob("*.py"))
               if "__pycache__" not in p.parts and not (site / p.relative_to(ROOT)).is_file()]
    missing += [f"templates/{p.relative_to(ROOT / 'templates').as_posix()}"
                for p in sorted((ROOT / "templates").rglob("*")) if p.is_file() and "__pycache__" not in p.parts
                and not (site / "gen" / "templates" / p.relative_to(ROOT / "templates")).is_file()]
    assert not missing, (
        "BUG (pyproject.toml [tool.setuptools] packages / package-data): these checkout files are not in "
        f"a non-editable install: {missing}")


def test_console_script_is_declared_and_runs(installed, tmp_path):
    site = installed
    dist_infos = sorted(site.glob("nhgen-*.dist-info"))
    assert len(dist_infos) == 1, dist_infos
    entry_points = (dist_infos[0] / "entry_points.txt").read_text(encoding="utf-8")
    assert "[console_scripts]" in entry_points
    assert any(line.replace(" ", "") == "nhgen=cli:main" for line in entry_points.splitlines()), entry_points
    script = site / "bin" / "nhgen"
    if script.exists():  # pip --target puts scripts in <target>/bin
        assert os.access(script, os.X_OK)
        result = subprocess.run([str(script), "--help"], cwd=tmp_path, env=_clean_env(PYTHONPATH=str(site)),
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith("usage: nhgen")


def test_pyproject_readme_exists():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    readme = project.get("readme")
    if readme is None:
        return
    path = readme if isinstance(readme, str) else readme.get("file")
    assert path is None or (ROOT / path).is_file(), (
        f"BUG (pyproject.toml): [project] readme = {path!r} but {ROOT / path} does not exist; setuptools "
        f"warns \"File '.../{path}' cannot be found\" and builds the package without a long description")
