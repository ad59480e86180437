"""discretization.zoh: scipy.linalg.expm's values bit for bit, whichever path computes them."""
import numpy as np
import pytest
from scipy.linalg import expm

from awoisv_ros.control import discretization
from awoisv_ros.control.discretization import augmented, expm_steps, zoh

STEPS = np.array([0.25, 0.02])   # s: T_mpc and the control period


def test_the_compiled_core_is_in_use_with_this_scipy():
    assert discretization.USE_CORE, "scipy's expm core missing or changed: zoh falls back to scipy.linalg.expm"


def test_a_core_with_another_signature_is_not_used(monkeypatch):
    """Older scipy releases take pade_UV_calc(Am, n, m) and return nothing: the import-time check
    must then choose the public function instead of failing or returning wrong matrices."""
    def old_signature(am, n, m):
        return None
    monkeypatch.setattr(discretization, "pade_UV_calc", old_signature)
    assert not discretization.core_matches_public()
    monkeypatch.setattr(discretization, "pade_UV_calc", lambda am, m: 0)   # accepted, computes nothing
    assert not discretization.core_matches_public()


@pytest.mark.parametrize("scale", [1e-3, 1.0, 30.0, 300.0])   # 1/s: no squaring up to several squarings
def test_general_matrices_give_scipy_expm_bit_for_bit(scale):
    rng = np.random.default_rng(int(scale * 1000))
    for _ in range(20):
        m = augmented(scale * rng.standard_normal((5, 5)), rng.standard_normal((5, 2)), rng.standard_normal(5))
        np.testing.assert_array_equal(expm_steps(m, STEPS), expm(STEPS[:, None, None] * m[None]))


def test_the_models_linearisations_give_scipy_expm_bit_for_bit(frenet_model):
    rng = np.random.default_rng(3)
    for speed in (0.2, 1.0, 5.0, 8.0, -2.0):
        for _ in range(10):
            x = np.array([0.0, *rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.4, 0.4), rng.uniform(-0.1, 0.1)])
            u = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.4, 0.4)])
            f0, a, b = frenet_model.linearize_point(x, u, rng.uniform(-0.04, 0.04), speed)
            c = f0 - a @ x - b @ u
            ad, bd, cd = zoh(a, b, c, STEPS)
            phi = expm(STEPS[:, None, None] * augmented(a, b, c)[None])
            np.testing.assert_array_equal(ad, phi[:, :5, :5])
            np.testing.assert_array_equal(bd, phi[:, :5, 5:7])
            np.testing.assert_array_equal(cd, phi[:, :5, -1])


def test_a_triangle_that_underflows_when_scaled_takes_scipys_triangular_branch():
    """scipy classifies dt m, not m: a lone subnormal entry below the diagonal vanishes at dt < 1."""
    rng = np.random.default_rng(6)
    for _ in range(20):
        m = np.triu(rng.standard_normal((8, 8)))
        m[5, 2] = 5e-324
        np.testing.assert_array_equal(expm_steps(m, STEPS), expm(STEPS[:, None, None] * m[None]))


@pytest.mark.parametrize("dtype", [np.float32, np.complex128])
def test_other_dtypes_give_scipys_values(dtype):
    rng = np.random.default_rng(8)
    m = rng.standard_normal((6, 6)) + (1j * rng.standard_normal((6, 6)) if dtype is np.complex128 else 0)
    m = m.astype(dtype)
    np.testing.assert_array_equal(expm_steps(m, STEPS), expm(STEPS[:, None, None] * m[None]))


@pytest.mark.parametrize("kind", ["upper", "lower", "diagonal", "zero"])
def test_triangular_matrices_take_scipys_own_branch(kind):
    rng = np.random.default_rng(4)
    m = 20.0 * rng.standard_normal((8, 8))
    m = {"upper": np.triu(m), "lower": np.tril(m), "diagonal": np.diag(np.diag(m)), "zero": 0.0 * m}[kind]
    np.testing.assert_array_equal(expm_steps(m, STEPS), expm(STEPS[:, None, None] * m[None]))


def test_without_the_compiled_core_the_public_function_is_used(monkeypatch):
    rng = np.random.default_rng(5)
    m = augmented(rng.standard_normal((5, 5)), rng.standard_normal((5, 2)), rng.standard_normal(5))
    monkeypatch.setattr(discretization, "pick_pade_structure", None)
    assert not discretization.core_matches_public()
    monkeypatch.setattr(discretization, "USE_CORE", False)
    np.testing.assert_array_equal(expm_steps(m, STEPS), expm(STEPS[:, None, None] * m[None]))


def test_zoh_shapes_for_one_and_several_steps():
    a, b, c = -np.eye(5), np.ones((5, 2)), np.zeros(5)
    ad, bd, cd = zoh(a, b, c, 0.1)
    assert ad.shape == (1, 5, 5) and bd.shape == (1, 5, 2) and cd.shape == (1, 5)
    np.testing.assert_allclose(ad[0], np.exp(-0.1) * np.eye(5), rtol=1e-14)
    ad, _, _ = zoh(a, b, c, STEPS)
    assert ad.shape == (2, 5, 5)
