"""Structure recovery: on data drawn from known composite kernels the searches find them.

Each test asks for at least ``MOST`` recoveries in three seeds, and stops searching once
the count is settled;
``python -m bench.search --recovery`` reports the rates over more seeds.
"""

import pytest

from bench.synthetic import recovered, sample_case
from wheelgp.kernels import parse_kernel
from wheelgp.search import search

# every test runs a search on three seeds
pytestmark = pytest.mark.slow

SEEDS = (0, 1, 2)
MOST = 2
# the truths are defined in the inputs' own units: no rank-Gauss transform
STANDARD = {"n_jobs": 1, "input_transform": "standard"}


def recovery_count(case, method, n, settings):
    """Recoveries over ``SEEDS``, stopping once ``MOST`` is reached or out of reach."""
    hits = 0
    for done, seed in enumerate(SEEDS):
        if hits >= MOST or hits + len(SEEDS) - done < MOST:
            break
        X, y, X_val, y_val, truth = sample_case(case, n, seed)
        result = search(method, X, y, X_val, y_val, {**STANDARD, **settings}, random_state=seed)
        hits += recovered(result.kernel, truth)
    return hits


def test_compositional_recovers_rbf_on_one_input_plus_linear_on_another():
    # from one-input atoms; with the Linear atom on all inputs, C·Linear + C·SE(d0) has
    # the same number of hyperparameters and fits two of these draws better (below)
    settings = {"max_depth": 2, "all_input_bases": []}
    assert recovery_count("rbf_d0_plus_linear_d1", "compositional", 100, settings) >= MOST


def test_compositional_with_linear_on_all_inputs_finds_the_truth_or_its_linear_superset():
    allowed = [
        parse_kernel("Constant*RBF(d0) + Constant*DotProduct(d1) + White"),
        parse_kernel("Constant*RBF(d0) + Constant*DotProduct + White"),
    ]
    for seed in SEEDS:
        X, y, X_val, y_val, _ = sample_case("rbf_d0_plus_linear_d1", 100, seed)
        result = search("compositional", X, y, X_val, y_val, {**STANDARD, "max_depth": 2}, seed)
        assert any(recovered(result.kernel, k, 2) for k in allowed), str(result.kernel)


def test_compositional_recovers_periodic_times_rbf_in_one_dimension():
    # a product of a Periodic and an SE on 120 points needs the fresh data-driven starts and
    # two random restarts to leave its parent's basin; the default study's cheaper budget
    # (one restart, no fresh starts) recovers it less often
    settings = {"max_depth": 3, "restarts": 2, "data_fresh_start": True}
    assert recovery_count("periodic_times_rbf_1d", "compositional", 120, settings) >= MOST


def test_greedy_bic_recovers_periodic_plus_linear():
    settings = {"base_kernels": ["RBF", "Matern32", "Periodic", "DotProduct", "Constant"]}
    assert recovery_count("periodic_plus_linear_1d", "greedy_bic", 100, settings) >= MOST


def test_recovered_ignores_hyperparameter_values_but_not_structure():
    _, _, _, _, truth = sample_case("rbf_d0_plus_linear_d1", 20, 0)
    assert recovered(parse_kernel("White + Constant*DotProduct(d1) + Constant*RBF(d0)"), truth)
    assert not recovered(parse_kernel("Constant*DotProduct(d0) + Constant*RBF(d1) + White"), truth)
