"""A spatial regrasp arm from DH rows in the spec (``regrasp: arm: {dh: [...]}``).

The rows here are the PUMA 560's published standard-DH table and inertial data (Corke &
Armstrong-Hélouvry 1994, the same numbers as tests/test_regrasp_spatial.py's table), written
out below; the spec otherwise is examples/puma560_regrasp.yaml. Its kernels must take the
preset example's values (the committed generated/puma560_regrasp, kept equal to the generator's
output by tests/test_golden.py); every bad DH key is a located SpecError; the generated text
does not depend on the hash seed."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

from conftest import ROOT
from gen.runtime import load_kernels
from gen.spec import load_spec
from gen.spec.errors import SpecError

EXAMPLE = ROOT / "examples" / "puma560_regrasp.yaml"
PRESET_FOLDER = ROOT / "generated" / "puma560_regrasp"
ARM_LINE = "  arm: {preset: puma560, gravity: 9.81}     # 6 axes, spherical wrist, gravity along -z\n"

# a [m], alpha [rad], d [m], COM in frame i [m], mass [kg], Ixx Iyy Izz about the COM [kg m^2]
PUMA_DH = """\
  arm:
    gravity: 9.81
    dh:
      - {a: 0, alpha: pi/2, d: 0.672, com: [0, 0, 0], mass: 0, inertia: [0, 0.35, 0]}
      - {a: 0.4318, alpha: 0, d: 0, com: [-0.3638, 0.006, 0.2275], mass: 17.4, inertia: [0.13, 0.524, 0.539]}
      - {a: 0.0203, alpha: -pi/2, d: 0.15005, com: [-0.0203, -0.0141, 0.070], mass: 4.8,
         inertia: [0.066, 0.086, 0.0125]}
      - {a: 0, alpha: pi/2, d: 0.4318, com: [0, 0.019, 0], mass: 0.82, inertia: [0.0018, 0.0013, 0.0018]}
      - {a: 0, alpha: -pi/2, d: 0, com: [0, 0, 0], mass: 0.34, inertia: [0.0003, 0.0004, 0.0003]}
      - {a: 0, alpha: 0, d: 0, com: [0, 0, 0.032], mass: 0.09, inertia: [0.00015, 0.00015, 0.00004]}
"""


def dh_spec_text(arm: str = PUMA_DH) -> str:
    text = EXAMPLE.read_text()
    assert ARM_LINE in text
    return text.replace("name: puma560_regrasp", "name: puma_dh_regrasp", 1).replace(ARM_LINE, arm, 1)


def write_spec(tmp_path, text, name="arm.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def line_of(text: str, needle: str) -> int:
    """1-based line of the first line containing ``needle``."""
    for number, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            return number
    raise AssertionError(needle)


def test_the_dh_rows_are_read_with_exact_angles(tmp_path):
    import sympy

    r = load_spec(write_spec(tmp_path, dh_spec_text())).regrasp
    assert r.spatial and r.preset is None and len(r.dh) == 6
    assert [row.alpha for row in r.dh] == [sympy.pi / 2, 0, -sympy.pi / 2, sympy.pi / 2, -sympy.pi / 2, 0]
    assert r.dh[2].d == 0.15005 and r.dh[1].com == (-0.3638, 0.006, 0.2275) and r.dh[5].inertia[2] == 4e-5
    assert r.sigma_names == load_spec(EXAMPLE).regrasp.sigma_names


# (replace this, by this, the key path, the line holding the needle)
BAD_DH = [
    ("not six rows", "      - {a: 0, alpha: 0, d: 0, com: [0, 0, 0.032], mass: 0.09, inertia: [0.00015, 0.00015, 0.00004]}\n",
     "", "regrasp.arm.dh", "    dh:", "5 rows"),
    ("a missing key", "mass: 0.82, ", "", "regrasp.arm.dh[3]", "{a: 0, alpha: pi/2, d: 0.4318", "without 'mass'"),
    ("an unknown key", "mass: 0.34,", "mass: 0.34, offset: 0.1,", "regrasp.arm.dh[4].offset", "mass: 0.34", "unknown key"),
    ("a non-number", "a: 0.4318,", "a: long,", "regrasp.arm.dh[1].a", "a: long", None),
    ("a non-number angle", "alpha: -pi/2, d: 0.15005", "alpha: [1], d: 0.15005", "regrasp.arm.dh[2].alpha",
     "alpha: [1]", None),
    ("a short com", "com: [0, 0.019, 0]", "com: [0, 0.019]", "regrasp.arm.dh[3].com", "com: [0, 0.019]", None),
    ("a negative mass", "mass: 17.4", "mass: -17.4", "regrasp.arm.dh[1].mass", "mass: -17.4", "-17.4"),
    ("a negative inertia", "inertia: [0.066, 0.086, 0.0125]", "inertia: [0.066, -0.086, 0.0125]",
     "regrasp.arm.dh[2].inertia[1]", "inertia: [0.066, -0.086", "-0.086"),
    ("both a preset and rows", "    gravity: 9.81\n", "    gravity: 9.81\n    preset: puma560\n", "regrasp.arm",
     "  arm:", "both"),
]


@pytest.mark.parametrize("case", BAD_DH, ids=[c[0] for c in BAD_DH])
def test_a_bad_dh_key_is_a_located_error(tmp_path, case):
    _, old, new, key_path, needle, got = case
    good = dh_spec_text()
    assert good.count(old) == 1, old
    text = good.replace(old, new)
    path = write_spec(tmp_path, text, "bad.yaml")
    with pytest.raises(SpecError) as err:
        load_spec(path)
    e = err.value
    assert e.file == str(path) and e.key_path == key_path, str(e)
    assert e.line == line_of(text, needle), str(e)
    assert str(e).startswith(f"{path}:{e.line}: {key_path}: expected "), str(e)
    if got is not None:
        assert got in str(e.got), str(e)


def test_an_arm_without_a_spherical_wrist_is_a_located_error(tmp_path):
    """The PUMA's rows with the tool 0.1 m beyond the wrist centre (d6 = 0.1): the tool origin moves
    with joints 4–6, which the construction refuses, located at regrasp.arm.dh."""
    from gen.pipeline import regrasp_kernel_module

    old = "      - {a: 0, alpha: 0, d: 0, com: [0, 0, 0.032]"
    text = dh_spec_text().replace(old, old.replace("d: 0,", "d: 0.1,"))
    assert text != dh_spec_text()
    spec = load_spec(write_spec(tmp_path, text, "offset.yaml"))  # the rows themselves are well formed
    with pytest.raises(SpecError) as err:
        regrasp_kernel_module(spec)
    e = err.value
    assert e.key_path == "regrasp.arm.dh" and e.line == line_of(text, "    dh:"), str(e)
    assert "spherical wrist" in e.expected and "joint 4" in e.got, str(e)
    assert e.hint is None  # the angles are exact: no hint about decimals


@pytest.mark.parametrize("old, new, row", [("alpha: -pi/2, d: 0,", "alpha: -1.5707963, d: 0,", 4),
                                           ("alpha: pi/2, d: 0.4318", "alpha: 1.5708, d: 0.4318", 3),
                                           ("alpha: 0, d: 0, com: [0, 0, 0.032]", "alpha: pi/2, d: 0, com: [0, 0, 0.032]", 5)])
def test_a_wrist_angle_that_is_not_exact_is_refused_at_load(tmp_path, old, new, row):
    """α4, α5 = ±π/2 and α6 = 0 or π exactly (a decimal right angle leaves cos α ≠ 0, so axis 5 is not
    perpendicular to axes 4 and 6): refused by the spec reader at the row's alpha, before any derivation."""
    text = dh_spec_text().replace(old, new)
    assert text != dh_spec_text()
    with pytest.raises(SpecError) as err:
        load_spec(write_spec(tmp_path, text, "decimal.yaml"))
    e = err.value
    assert e.key_path == f"regrasp.arm.dh[{row}].alpha" and e.line == line_of(text, new), str(e)
    assert ("pi/2, not as a decimal" in e.hint) if row != 5 else e.hint is None, str(e)


# ---- the PUMA 560 from DH rows takes the preset's values ----------------------------------


@pytest.fixture(scope="module")
def dh_generated(tmp_path_factory):
    """The DH spec generated once in this process (numpy backend): ``{file: text}``."""
    from gen.emit import write_tree_atomic
    from gen.pipeline import generate

    root = tmp_path_factory.mktemp("dh_spec")
    result = generate(write_spec(root, dh_spec_text(), "puma_dh_regrasp.yaml"), ("numpy",))
    write_tree_atomic(root / result.name, result.files)
    return root / result.name, result.files


@pytest.fixture(scope="module")
def dh_kernels(dh_generated):
    return load_kernels(dh_generated[0])


@pytest.mark.slow
def test_the_dh_spec_generates_the_same_bytes_under_another_hash_seed(dh_generated, tmp_path):
    """A second generation in a fresh process with PYTHONHASHSEED=12345 (this process runs with
    the environment's seed, random when unset; 7 if that is 12345), another cwd and spec path
    writes the same files as this process did."""
    import os
    import subprocess
    import sys

    from conftest import subprocess_env

    seed = "12345" if os.environ.get("PYTHONHASHSEED") != "12345" else "7"
    spec = write_spec(tmp_path, dh_spec_text(), "puma_dh_regrasp.yaml")
    run = subprocess.run([sys.executable, str(ROOT / "cli.py"), "generate", spec.name, "-o", "out",
                          "--backend", "numpy", "-q"], cwd=tmp_path, env=subprocess_env(PYTHONHASHSEED=seed),
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    folder, files = dh_generated
    out = tmp_path / "out" / folder.name
    assert sorted(p.name for p in out.iterdir()) == sorted(files)
    different = [name for name, text in files.items() if (out / name).read_text() != text]
    assert not different, f"PYTHONHASHSEED={seed} gave other bytes for {different}"


@pytest.mark.slow
def test_the_dh_puma_takes_the_preset_values(dh_kernels):
    k, ref = dh_kernels, load_kernels(PRESET_FOLDER)
    assert k.PARAMS == ref.PARAMS  # the same names, order and values (from the spec's numbers)
    assert k.SIGMA == ref.SIGMA and k.KERNELS == ref.KERNELS and k.CONSTRAINTS == ref.CONSTRAINTS
    spec = load_spec(EXAMPLE).regrasp
    rng = np.random.default_rng(12)
    lo, hi = np.array(spec.lower), np.array(spec.upper)
    S = lo + (hi - lo) * rng.random((16, len(lo)))
    lam = rng.uniform(0, 1, (16, 1))
    p = np.array(list(ref.PARAMS.values()))
    for name in ref.KERNELS:
        f, g = getattr(k, name), getattr(ref, name)
        args = (lam, S, p) if "lam" in inspect.signature(g).parameters else (S, p)
        a, b = np.asarray(f(*args), float), np.asarray(g(*args), float)
        assert a.shape == b.shape, name
        assert np.isfinite(b).any(), name
        both_nan = np.isnan(a) & np.isnan(b)
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        assert np.allclose(np.where(both_nan, 0, a), np.where(both_nan, 0, b), rtol=1e-12, atol=1e-12), (
            name, np.nanmax(np.abs(a - b)))


@pytest.mark.slow
def test_the_dh_module_names_the_spec_not_the_preset(dh_kernels):
    text = inspect.getsource(dh_kernels)
    assert re.search(r"puma_dh_regrasp", text) and "puma560_regrasp" not in text
