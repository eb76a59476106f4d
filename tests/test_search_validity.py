"""Every kernel a search method can emit is a valid (positive semi-definite) covariance."""

import itertools

import numpy as np
import pytest

from wheelgp.kernels import Base, parse_kernel
from wheelgp.search import DEFAULT_SETTINGS
from wheelgp.search.compositional import expansions, is_valid, new_summands
from wheelgp.search.terms import summand, with_white

N_FEATURES = 3


def smallest_eigenvalue_ratio(expr, seed=0, n=60):
    """Smallest eigenvalue of the Gram matrix over its trace, at random inputs and values."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, N_FEATURES))
    kernel = expr.to_sklearn(N_FEATURES)
    kernel.theta = rng.uniform(-1.5, 1.5, size=len(kernel.theta))
    K = kernel(X)
    return float(np.linalg.eigvalsh(K)[0] / np.trace(K))


def assert_psd(exprs):
    bad = [(str(e), r) for e in exprs if (r := smallest_eigenvalue_ratio(e)) < -1e-8]
    assert not bad, bad[:5]


def test_periodic_on_all_inputs_is_the_indefinite_kernel_the_searches_avoid():
    assert smallest_eigenvalue_ratio(Base("Constant") * Base("Periodic")) < -1e-3


def test_periodic_summand_on_several_inputs_is_a_product_of_one_input_factors():
    assert summand("Periodic", None, 3) == parse_kernel(
        "Constant * Periodic(d0) * Periodic(d1) * Periodic(d2)"
    )
    assert summand("Periodic", None, 1) == parse_kernel("Constant * Periodic")


@pytest.mark.parametrize("method", ["halving", "pc_compare", "greedy_bic", "forward_bic"])
def test_every_summand_and_the_full_sum_of_the_thesis_style_methods_is_psd(method):
    names = DEFAULT_SETTINGS[method]["base_kernels"]
    terms = [summand(b, None, N_FEATURES) for b in names if b != "White"]
    assert_psd([with_white([t]) for t in terms] + [with_white(terms)])


def test_every_compositional_kernel_up_to_depth_two_is_psd():
    s = DEFAULT_SETTINGS["compositional"]
    grammar = (
        s["base_kernels"],
        list(range(N_FEATURES)),
        s["ard_bases"],
        N_FEATURES,
        s["all_input_bases"],
    )
    depth1 = [with_white([t]) for t in new_summands(*grammar)]
    depth2 = list(itertools.chain.from_iterable(expansions(e, *grammar) for e in depth1))
    assert len(depth2) > 500
    assert any(b.dim is None and not b.ard for e in depth2 for b in e.bases() if b.name != "White")
    assert all(is_valid(e, N_FEATURES) for e in depth2)
    assert_psd(depth1 + depth2[::7])


def test_compositional_rejects_periodic_on_several_inputs():
    assert not is_valid(parse_kernel("Constant * Periodic + White"), N_FEATURES)
    assert is_valid(parse_kernel("Constant * Periodic(d1) * RBF(d0) + White"), N_FEATURES)
