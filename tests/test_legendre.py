"""The Legendre basis of eqs. 6-10 against independent implementations and identities."""

import math

import numpy as np
import pytest
from scipy.special import eval_legendre

from uvms_dyn import legendre
from uvms_dyn.errors import InputError


@pytest.mark.parametrize("m", [0, 1, 2, 4, 7, 12])
def test_recursion_matches_scipy(m):
    x = np.linspace(-1.2, 1.2, 241)  # outside [-1, 1] too: the recursion holds everywhere
    expected = np.stack([eval_legendre(k, x) for k in range(m + 1)], axis=-1)
    np.testing.assert_allclose(legendre.basis(x, m), expected, rtol=1e-12, atol=1e-13)


def test_eq10_written_out():
    x = np.random.default_rng(0).uniform(-1.0, 1.0, 50)
    eq10 = np.stack(
        [
            np.ones_like(x),
            x,
            0.5 * (3 * x**2 - 1),
            0.5 * (5 * x**3 - 3 * x),
            (35 * x**4 - 30 * x**2 + 3) / 8,
        ],
        axis=-1,
    )
    np.testing.assert_allclose(legendre.basis(x, 4), eq10, rtol=1e-13, atol=1e-14)


def test_scalar_path_equals_array_path_and_fills_out():
    x_values = np.random.default_rng(1).uniform(-1.0, 1.0, 20)
    out = np.empty(7)
    for x in x_values:
        result = legendre.basis(float(x), 6, out=out)
        assert result is out
        np.testing.assert_allclose(out, legendre.basis(np.array([x]), 6)[0], rtol=1e-14, atol=1e-15)
    grid = np.zeros((3, 4, 5))
    assert legendre.basis(np.zeros((3, 4)), 4, out=grid) is grid
    np.testing.assert_array_equal(grid[..., 0], 1.0)


@pytest.mark.parametrize("m", [0, 1, 2, 5, 9])
def test_compiled_scalar_and_array_paths_agree_bit_for_bit(m):
    """basis_into (the controllers' kernels), basis(scalar) and basis(array): one recursion."""
    x_values = np.random.default_rng(2).uniform(-1.1, 1.1, 64)
    array_path = legendre.basis(x_values, m)
    compiled = np.empty(m + 1)
    for x, row in zip(x_values, array_path, strict=True):
        legendre.basis_into(float(x), m, compiled)
        np.testing.assert_array_equal(compiled, row, strict=True)
        np.testing.assert_array_equal(legendre.basis(float(x), m), row, strict=True)
    strided = np.zeros((m + 1, 2))[:, 0]  # not contiguous: basis() still fills it
    assert legendre.basis(float(x_values[0]), m, out=strided) is strided
    np.testing.assert_array_equal(strided, array_path[0])


@pytest.mark.parametrize("m", [0, 3, 8])
def test_orthogonality_with_norms_2_over_2i_plus_1(m):
    nodes, weights = np.polynomial.legendre.leggauss(m + 2)  # exact for degree <= 2m + 3
    phi = legendre.basis(nodes, m)
    gram = phi.T @ (weights[:, None] * phi)
    A = legendre.norms(m)
    np.testing.assert_allclose(A, [2.0 / (2 * i + 1) for i in range(m + 1)], rtol=1e-15)
    np.testing.assert_allclose(gram, np.diag(A), rtol=1e-12, atol=1e-13)


def test_basis_of_sine_input_spans_the_stated_harmonics():
    """Spec §1.2: span{P_k(sin ωt), k <= 4} = span{1, sin ωt, cos 2ωt, sin 3ωt, cos 4ωt}."""
    omega = 0.2
    t = np.linspace(0.0, 2 * np.pi / omega, 400, endpoint=False)
    phi = legendre.basis(legendre.sine_input(t, omega), 4)
    harmonics = np.stack(
        [np.ones_like(t)]
        + [np.sin(k * omega * t) if k % 2 else np.cos(k * omega * t) for k in range(1, 5)],
        axis=-1,
    )
    for a, b in ((phi, harmonics), (harmonics, phi)):
        coefficients, *_ = np.linalg.lstsq(a, b, rcond=None)
        np.testing.assert_allclose(a @ coefficients, b, atol=1e-11)
    assert np.linalg.matrix_rank(phi) == 5


def test_sine_input():
    assert isinstance(legendre.sine_input(2.0, 0.2), float)
    assert legendre.sine_input(2.0, 0.2) == math.sin(0.4)
    t = np.array([0.0, 1.0, 7.5])
    np.testing.assert_allclose(legendre.sine_input(t, 0.2), np.sin(0.2 * t), rtol=1e-15)


@pytest.mark.parametrize("m", [-1, 2.5, "4", True])
def test_bad_order_is_rejected(m):
    with pytest.raises(InputError, match="m: expected an integer polynomial order"):
        legendre.basis(0.3, m)


def test_wrong_out_shape_is_rejected():
    with pytest.raises(InputError, match=r"out: expected shape \(5,\)"):
        legendre.basis(0.3, 4, out=np.empty(4))
    with pytest.raises(InputError, match=r"out: expected shape \(2, 5\)"):
        legendre.basis(np.zeros(2), 4, out=np.empty((2, 4)))
