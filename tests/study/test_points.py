"""Tables of points and their stable keys."""
import numpy as np
import pytest
from scipy.stats import norm

from hydromech import study


def test_grid_is_the_full_factorial_with_the_last_name_fastest():
    pts = study.grid({"a": [1, 2], "b": [10.0, 20.0, 30.0], "c": "fixed"})
    assert len(pts) == 6
    assert [p["b"] for p in pts[:3]] == [10.0, 20.0, 30.0] and pts[3]["a"] == 2
    assert all(p["c"] == "fixed" for p in pts)


def test_latin_hypercube_puts_one_point_in_every_stratum_of_every_range():
    n = 16
    pts = study.sample({"x": (0.0, 1.0), "y": (-2.0, 2.0), "k": 3}, n, seed=4)
    for name, (lo, hi) in {"x": (0.0, 1.0), "y": (-2.0, 2.0)}.items():
        strata = np.floor((np.array([p[name] for p in pts]) - lo) / (hi - lo) * n)
        assert sorted(strata) == list(range(n))
    assert all(p["k"] == 3 for p in pts)
    assert pts == study.sample({"x": (0.0, 1.0), "y": (-2.0, 2.0), "k": 3}, n, seed=4)


def test_a_distribution_is_sampled_through_its_inverse_cdf():
    pts = study.monte_carlo({"c": norm(800.0, 20.0)}, 4000, seed=0)
    c = np.array([p["c"] for p in pts])
    assert abs(c.mean() - 800.0) < 3 * 20.0 / np.sqrt(4000)
    assert c.std() == pytest.approx(20.0, rel=0.05)


def test_product_pairs_every_point_of_one_table_with_every_point_of_the_other():
    pts = study.product(study.grid({"f": [1, 2, 5]}), study.sample({"g": (0, 1)}, 4, seed=1))
    assert len(pts) == 12 and set(pts[0]) == {"f", "g"}
    with pytest.raises(ValueError, match="share"):
        study.product(study.grid({"f": [1]}), study.grid({"f": [2]}))


def test_a_point_key_ignores_order_and_number_type_but_not_values():
    k = study.point_key({"a": 1, "b": 0.1})
    assert k == study.point_key({"b": np.float64(0.1), "a": 1.0})
    assert k != study.point_key({"a": 1, "b": 0.1 + 1e-16 * 2})
    assert k != study.point_key({"a": "1", "b": 0.1})
    assert len(k) == 16
