"""Generated CasADi functions and compiled C against the SymPy expressions."""
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive.planar.arm import planar_arm
from derive.planar.jacobians import explicit_jacobians
from derive.planar.kinematics import joint_points
from derive.planar.lagrange import derive_equations
from sim.core.model import GENERATED_DIR
from tests.conftest import SEEDS, random_state


def _lambdified(n, q1_zero):
    arm = planar_arm(n, q1_zero)
    eom = derive_equations(arm)
    args = [list(arm.q), list(arm.dq), list(arm.tau), list(arm.p)]
    fns = {key: sp.lambdify(args, getattr(eom, key), "numpy") for key in ("M", "C", "V", "G")}
    if n == 2:
        A, B = explicit_jacobians(eom)
        fns["A"] = sp.lambdify(args, A, "numpy")
        fns["B"] = sp.lambdify(args, B, "numpy")
    return fns


@pytest.fixture(scope="module")
def sympy_functions():
    """Lambdified SymPy expressions per (links, q1_zero), built on first use."""
    cache = {}

    def get(model):
        key = (model.n, model.manifest["q1_zero"])
        if key not in cache:
            cache[key] = _lambdified(*key)
        return cache[key]
    return get


@pytest.mark.parametrize("seed", SEEDS)
def test_casadi_matches_sympy(model, sympy_functions, seed):
    rng = np.random.default_rng(seed)
    q, dq, u = random_state(rng, model.n)
    p = model.p * rng.uniform(0.5, 1.5, model.p.size)  # also away from the defaults
    m = model.with_parameters(p)
    ref = sympy_functions(model)
    args = (q, dq, u, p)
    np.testing.assert_allclose(m.M(q), ref["M"](*args), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m.C(q, dq), ref["C"](*args), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m.V(q, dq), np.ravel(ref["V"](*args)), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m.G(q), np.ravel(ref["G"](*args)), rtol=1e-12, atol=1e-12)
    Mnum = ref["M"](*args)
    ddq = np.linalg.solve(Mnum, u - np.ravel(ref["V"](*args)) - np.ravel(ref["G"](*args)))
    x = np.concatenate([q, dq])
    np.testing.assert_allclose(m.f(x, u), np.concatenate([dq, ddq]), rtol=1e-10, atol=1e-10)
    if "A" in ref:
        np.testing.assert_allclose(m.A(x, u), ref["A"](*args), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(m.B(x, u), ref["B"](*args), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("n", [2, 3])
def test_points_match_sympy(n):
    from sim.core.model import load_model

    arm, model = planar_arm(n), load_model(f"arm{n}")
    reference = sp.lambdify([list(arm.q), list(arm.p)], joint_points(arm), "numpy")
    rng = np.random.default_rng(n)
    for _ in range(5):
        q, p = rng.uniform(-np.pi, np.pi, n), model.p * rng.uniform(0.5, 1.5, model.p.size)
        np.testing.assert_allclose(model.with_parameters(p).points(q), reference(q, p),
                                   rtol=1e-14, atol=1e-14)


def test_casadi_file_round_trip(model, tmp_path):
    rng = np.random.default_rng(7)
    q, dq, u = random_state(rng, model.n)
    x = np.concatenate([q, dq])
    for key, fun in model.functions.items():
        path = tmp_path / f"{key}.casadi"
        fun.save(str(path))
        back = ca.Function.load(str(path))
        assert back.name_in() == fun.name_in() and back.name_out() == fun.name_out()
        args = {"q": q, "dq": dq, "x": x, "u": u, "p": model.p,
                "ddq": rng.uniform(-20, 20, model.n)}  # the regressor Y's
        inputs = [args[name] for name in fun.name_in()]
        for a, b in zip(fun(*inputs) if fun.n_out() > 1 else [fun(*inputs)],
                        back(*inputs) if back.n_out() > 1 else [back(*inputs)]):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_compiled_c_matches_casadi(model, tmp_path):
    source = GENERATED_DIR / model.name / f"{model.name}.c"
    lib = tmp_path / f"{model.name}.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", str(source), "-o", str(lib), "-lm"],
                   check=True)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, dq, u = random_state(rng, model.n)
        x = np.concatenate([q, dq])
        args = {"q": q, "dq": dq, "x": x, "u": u, "p": model.p,
                "ddq": rng.uniform(-20, 20, model.n)}  # the regressor Y's
        for key, fun in model.functions.items():
            compiled = ca.external(key, str(lib))
            inputs = [args[name] for name in fun.name_in()]
            ours = fun.call(inputs)
            theirs = compiled.call(inputs)
            for a, b in zip(ours, theirs):
                np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-13, atol=1e-13)
