import numpy as np
import pytest

from uvrp.errors import UvrpError
from uvrp.stats import mean_ci, t_quantile


@pytest.mark.parametrize("dof, expected", [(1, 12.7062), (2, 4.3027), (4, 2.7764), (9, 2.2622),
                                           (29, 2.0452), (99, 1.9842)])
def test_t_quantiles_match_tables(dof, expected):
    assert t_quantile(0.975, dof) == pytest.approx(expected, abs=2e-3)


def test_mean_ci():
    mean, half = mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    assert mean == 3.0
    assert half == pytest.approx(2.7764 * (2.5**0.5) / 5**0.5, rel=1e-3)
    assert mean_ci([7.0]) == (7.0, 0.0)


def test_identical_values_have_a_zero_width_interval():
    assert mean_ci([3.25] * 7) == (3.25, 0.0)
    assert mean_ci([0.0, 0.0]) == (0.0, 0.0)


def test_two_values_use_one_degree_of_freedom():
    mean, half = mean_ci([1.0, 3.0])
    assert mean == 2.0 and half == pytest.approx(12.7062 * 2**0.5 / 2**0.5, rel=1e-4)


@pytest.mark.parametrize("call, field", [
    (lambda: mean_ci([]), "values"), (lambda: mean_ci([1.0, 2.0], confidence=1.0), "confidence"),
    (lambda: mean_ci([1.0, 2.0], confidence=0.0), "confidence"), (lambda: t_quantile(0.975, 0), "dof"),
    (lambda: mean_ci([float("nan"), 1.0]), "values"), (lambda: mean_ci([1.0, 2.0], None), "confidence"),
    (lambda: mean_ci(5), "values"), (lambda: t_quantile(1, 2), "p"), (lambda: t_quantile(1.5, 3), "p"),
    (lambda: t_quantile(0.975, 2.5), "dof"), (lambda: t_quantile(0.975, True), "dof")])
def test_meaningless_requests_are_refused(call, field):
    with pytest.raises(UvrpError, match=f"^{field}: "):
        call()


def test_numpy_values_are_numbers():
    assert mean_ci(np.array([1.0, 3.0])) == mean_ci([1, 3])
    assert t_quantile(np.float64(0.975), np.int64(4)) == t_quantile(0.975, 4)
