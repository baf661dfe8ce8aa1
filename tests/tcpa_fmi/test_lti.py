"""The ZOH discretisation of tcpa_fmi.models.lti against SciPy's matrix exponential and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models import lti

CASES = [((94.44,), (1.0, 92.5, 2269.0, 836.9)), ((42.09,), (1.0, 371.1, 1003.0, 44.09)),
         ((1.0, 0.1399), (0.009062, 0.09062)), ((1.0, 12.49, 7.709), (0.000319045, 0.0638090, 3.19045)),
         ((2.0, 3.0, 4.0), (1.0, 5.0, 6.0)), ((0.01,), (2.67, 1.0))]


@pytest.mark.parametrize("seed", range(20))
def test_expm_agrees_with_scipy(seed):
    rng = np.random.default_rng(seed)
    m = rng.normal(size=(4, 4)) * 10 ** rng.uniform(-3, 1.5)
    expected = scipy.linalg.expm(m)
    assert np.max(np.abs(lti.expm(m) - expected)) <= 1e-12 * np.max(np.abs(expected))


@pytest.mark.parametrize("num, den", CASES, ids=["ch3_2", "ch3_4", "dob-q-ginv", "pid2dof-ff", "biproper", "arm"])
@pytest.mark.parametrize("dt", [0.001, 0.01])
def test_zoh_matrices_agree_with_scipy_expm_of_the_augmented_system(num, den, dt):
    a, b, _, _ = lti.realize(num, den)
    n = len(b)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = a * dt, b * dt
    expected = scipy.linalg.expm(aug)
    system = lti.zoh_discretize(num, den, dt)
    assert np.allclose(system.a, expected[:n, :n], rtol=0, atol=1e-11 * np.max(np.abs(expected[:n, :n])))
    assert np.allclose(system.b, expected[:n, n], rtol=0, atol=1e-11 * np.max(np.abs(expected[:n, n])))


def test_first_order_step_is_exact_at_any_step():
    """K/(tau s + 1), unit step held: y(t) = K (1 - exp(-t/tau)) at every sample, whatever dt."""
    K, tau = 0.01, 2.67
    for dt in (0.001, 0.0137, 0.5):
        system = lti.zoh_discretize((K,), (tau, 1.0), dt)
        x = system.zero_state()
        for k in range(1, 41):
            x = system.step(x, 1.0)
            assert system.output(x) == pytest.approx(K * (1.0 - math.exp(-k * dt / tau)), rel=1e-13, abs=1e-18)


def test_an_overflowing_discretisation_is_a_parameter_error():
    with pytest.raises(ParameterError, match="overflows"):
        lti.zoh_discretize((1.0,), (1.0, -1e6), 1.0)
    with pytest.raises(ParameterError, match="not finite"):
        lti.expm(np.array([[math.nan]]))
