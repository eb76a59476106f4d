"""The structure-recovery key: the same kernel family compares equal, nothing else does."""

import numpy as np
import pytest

from bench.equivalence import family_key, same_family
from bench.synthetic import BENCHMARK_CASES, recovered
from wheelgp.kernels import Base, parse_kernel


def _ard(name, ls):
    return Base(name, None, {"length_scale": ls}, ard=True)


def _gram(expr, X):
    return expr.to_sklearn(X.shape[1])(X)


@pytest.mark.parametrize(
    ("a", "b", "d"),
    [
        ("Constant*RBF(d0)*RBF(d0) + White", "Constant*RBF(d0) + White", 2),
        ("Constant*RBF(d0)*RBF(d1) + White", "Constant*RBF(d1)*RBF(d0) + White", 2),
        ("Constant*RBF(ard) + White", "Constant*RBF(d0)*RBF(d1)*RBF(d2) + White", 3),
        ("Constant*Constant*Periodic(d0) + White", "Constant*Periodic(d0) + White", 2),
        ("Constant*Periodic(d0) + White", "Constant*Periodic + White", 1),
        ("Constant*RBF(ard) + White", "Constant*RBF + White", 1),
        ("Constant + Constant + White + White", "Constant + White", 2),
        ("Constant*RBF(d0)*DotProduct(d1)*RBF(d0)", "Constant*DotProduct(d1)*RBF(d0)", 2),
    ],
)
def test_same_family(a, b, d):
    assert same_family(parse_kernel(a), parse_kernel(b), d)


@pytest.mark.parametrize(
    ("a", "b", "d"),
    [
        ("Constant*RBF(d0) + White", "Constant*RBF(d1) + White", 2),
        ("Constant*RBF + White", "Constant*RBF(ard) + White", 2),  # shared length scale
        ("Constant*Matern52(d0)*Matern52(d1)", "Constant*Matern52(ard)", 2),
        ("Constant*DotProduct(d0)*DotProduct(d0)", "Constant*DotProduct(d0)", 1),
        ("Constant*RBF(d0) + Constant*RBF(d0) + White", "Constant*RBF(d0) + White", 1),
        ("Constant*(RBF(d0) + DotProduct(d0))", "Constant*RBF(d0) + Constant*DotProduct(d0)", 1),
        ("Constant*RationalQuadratic + White", "Constant*RBF + White", 1),
        ("Constant*RBF(d0) + Constant*DotProduct(d0)", "Constant*RBF(d0)*DotProduct(d0)", 1),
    ],
)
def test_different_family(a, b, d):
    assert not same_family(parse_kernel(a), parse_kernel(b), d)


def test_the_identities_hold_numerically():
    """SE(d0) × SE(d1) with fitted values is the SE-ARD with those length scales, and
    SE(d0) × SE(d0) is one SE: the Gram matrices agree."""
    X = np.random.default_rng(0).normal(size=(30, 2))
    prod = Base("RBF", 0, {"length_scale": 0.7}) * Base("RBF", 1, {"length_scale": 1.9})
    assert np.allclose(_gram(prod, X), _gram(_ard("RBF", [0.7, 1.9]), X))
    twice = Base("RBF", 0, {"length_scale": 0.6}) * Base("RBF", 0, {"length_scale": 0.8})
    one = Base("RBF", 0, {"length_scale": (0.6**-2 + 0.8**-2) ** -0.5})
    assert np.allclose(_gram(twice, X), _gram(one, X))


def test_inputs_with_too_long_a_length_scale_leave_an_ard_kernel():
    c = Base("Constant", params={"constant_value": 1.0})
    se_ard = c * _ard("RBF", [0.8, 1.5, 1e3, 1e3])
    assert same_family(se_ard, parse_kernel("Constant*RBF(d0)*RBF(d1)"), 4)
    assert not same_family(se_ard, parse_kernel("Constant*RBF(d0)"), 4)
    # past IRRELEVANT_LENGTH_SCALE (the factor moves < 1 % over standardised data) but not at
    # the bound, where an optimiser on a flat likelihood may stop: irrelevant too
    assert same_family(c * _ard("RBF", [0.8, 1.5, 51.0, 1e3]), se_ard, 4)
    # long but shaping the kernel (a 5 % change over the data): the input still counts
    assert not same_family(c * _ard("RBF", [0.8, 1.5, 10.0, 1e3]), se_ard, 4)
    # a Matern-ARD on the relevant inputs is not an SE, nor a product of Materns
    m = c * _ard("Matern52", [0.8, 1e3, 1.2, 1e3])
    assert not same_family(m, parse_kernel("Constant*RBF(d0)*RBF(d2)"), 4)
    assert not same_family(m, parse_kernel("Constant*Matern52(d0)*Matern52(d2)"), 4)
    one = c * _ard("Matern52", [1e3, 0.3, 1e3, 1e3])
    assert same_family(one, parse_kernel("C*Matern52(d1)"), 4)
    # no relevant input: the constant 1
    assert family_key(c * _ard("RBF", [1e3, 1e3]), 2) == family_key(c, 2)


def test_rq_with_alpha_at_its_bound_is_an_se():
    rq = Base("RationalQuadratic", 0, {"length_scale": 1.0, "alpha": 1e3})
    assert same_family(rq, Base("RBF", 0), 1)
    rq_small = Base("RationalQuadratic", 0, {"length_scale": 1.0, "alpha": 0.3})
    assert not same_family(rq_small, Base("RBF", 0), 1)


def test_a_periodic_with_its_period_at_the_bound_is_an_se():
    """SE-ARD draw 7 of the recovery benchmark: ``Periodic(d1)`` with p = 100 (the bound)
    and ℓ = 0.0861 is, over standardised data, an SE with length scale p·ℓ / 2π = 1.37."""
    ell, p = 0.0861, 100.0
    per = Base("Periodic", 1, {"length_scale": ell, "periodicity": p})
    se = Base("RBF", 1, {"length_scale": p * ell / (2 * np.pi)})
    X = np.random.default_rng(0).uniform(-1.75, 1.75, size=(40, 2))
    assert np.abs(_gram(per, X) - _gram(se, X)).max() < 0.005
    found = parse_kernel("Constant*RBF(d0)") * per + Base("White")
    truth, d = BENCHMARK_CASES["se_ard_two_irrelevant_4d"]
    assert recovered(found, truth, d)
    # a period inside its range is a cycle, not an SE
    cycle = Base("Periodic", 1, {"length_scale": 1.0, "periodicity": 0.65})
    assert not same_family(cycle, Base("RBF", 1), 2)
    # at the bound and long enough to be flat over the data: no input at all
    flat = Base("Periodic", 1, {"length_scale": 2.0, "periodicity": p})
    assert family_key(parse_kernel("Constant*RBF(d0)") * flat, 2) == family_key(
        parse_kernel("Constant*RBF(d0)"), 2
    )


def test_benchmark_truth_with_two_irrelevant_inputs_is_an_se_on_the_other_two():
    truth, d = BENCHMARK_CASES["se_ard_two_irrelevant_4d"]
    assert recovered(parse_kernel("Constant*RBF(d1)*RBF(d0) + White"), truth, d)
    assert not recovered(parse_kernel("Constant*RBF(d0) + White"), truth, d)
    assert not recovered(parse_kernel("Constant*RBF(ard) + White"), truth, d)  # all four
    assert not recovered(parse_kernel("Constant*Matern52(ard) + White"), truth, d)
    # the other cases: as written
    for name in ("se_plus_linear_1d", "trend_plus_per_x_se_1d", "per_d2_of_4d"):
        truth, d = BENCHMARK_CASES[name]
        assert recovered(truth.unfitted(), truth, d)
        assert not recovered(parse_kernel("Constant*RBF(d0) + White"), truth, d)


def test_a_product_distributes_over_a_sum_whose_terms_keep_their_own_amplitudes():
    truth = parse_kernel("C*RBF(d0) + C*Periodic(d0)*RBF(d0) + White")
    for text in [
        "(C*Periodic(d0) + C*RBF(d0)) * RBF(d0) + White",
        # the outer amplitude serves the one term without its own
        "C * (C*RBF(d0) + Periodic(d0)) * RBF(d0) + White",
    ]:
        assert same_family(parse_kernel(text), truth, 1), text
    for text in [
        "C * (RBF(d0) + Periodic(d0)) * RBF(d0) + White",  # two terms, one amplitude
        "(RBF(d0) + C*Periodic(d0)) * RBF(d0) + White",  # a term with amplitude 1
    ]:
        assert not same_family(parse_kernel(text), truth, 1), text
    # nested: the expansion goes all the way down, on several inputs too
    nested = parse_kernel("((C*RBF(d0) + C*Periodic(d1)) * DotProduct(d2) + C*RBF(d3)) * RBF(d0)")
    flat = parse_kernel(
        "C*RBF(d0)*DotProduct(d2) + C*Periodic(d1)*DotProduct(d2)*RBF(d0) + C*RBF(d3)*RBF(d0)"
    )
    assert same_family(nested, flat, 4)
