import pytest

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


@pytest.mark.parametrize("call", [lambda: mean_ci([]), lambda: mean_ci([1.0, 2.0], confidence=1.0),
                                  lambda: mean_ci([1.0, 2.0], confidence=0.0), lambda: t_quantile(0.975, 0)])
def test_meaningless_requests_are_refused(call):
    with pytest.raises(ValueError):
        call()
