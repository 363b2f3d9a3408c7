"""Properties of the generated files themselves: no sympy, and the CasADi C path works."""

import re
from pathlib import Path

import numpy as np

from gen.runtime import load_kernels

ROOT = Path(__file__).resolve().parents[1]


def test_generated_modules_import_only_numpy_or_casadi():
    for path in sorted((ROOT / "generated").glob("*/*_kernels.py")):
        imports = set(re.findall(r"^\s*(?:import|from)\s+([A-Za-z_][\w.]*)", path.read_text(), re.M))
        allowed = ({"numpy"} if path.name.startswith("numpy")
                   else {"casadi", "numpy", "collections", "math", "os", "tempfile", "threading"})
        assert imports <= allowed, f"{path}: imports {sorted(imports)}"


def test_casadi_kernels_compile_to_c_and_agree(tmp_path):
    """compile_c: CasADi's code generator + the system C compiler, loaded as externals."""
    c = load_kernels(ROOT / "generated" / "sphere_on_sphere", "casadi")
    k = load_kernels(ROOT / "generated" / "sphere_on_sphere")
    compiled = c.compile_c(tmp_path / "c", names=("vector_fields", "rhs"))
    assert (tmp_path / "c" / "sphere_on_sphere_kernels.c").is_file()
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.8, 0.8, (10, 5))
    u = rng.uniform(-1, 1, (10, 2))
    p = c.default_params()
    batch = compiled["vector_fields"].map(10)
    G = np.array(batch(x.T, p)).reshape(5, 10, 2)  # map stacks the (5, 2) results side by side
    assert np.allclose(np.moveaxis(G, 1, 0), k.vector_fields(x), rtol=1e-13, atol=1e-14)
    assert np.allclose(np.array(compiled["rhs"](x[0], u[0], p)).ravel(), k.rhs(x[0], u[0]), atol=1e-14)
