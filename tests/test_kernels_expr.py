"""Kernel expressions: parsing, strings, sklearn and JSON round trips, canonical forms."""

import json

import numpy as np
import pytest
from sklearn.gaussian_process import kernels as sk

from wheelgp.kernels import Base, KernelExpr, OnDimension, parse_kernel


def test_readable_string_uses_dimension_labels_and_times_sign():
    expr = parse_kernel("RBF(d2) * Periodic(d0) + White")
    assert str(expr) == "RBF(d2) × Periodic(d0) + White"


def test_parse_accepts_aliases_and_parentheses():
    expr = parse_kernel("ConstantKernel() × (SE(d0) + Linear(d1)) + WhiteKernel")
    assert str(expr) == "Constant × (RBF(d0) + DotProduct(d1)) + White"


def test_parse_rejects_unknown_kernel_with_its_name():
    with pytest.raises(ValueError, match="Gaussian"):
        parse_kernel("RBF + Gaussian")


def test_parse_rejects_bad_dimension_argument():
    with pytest.raises(ValueError, match="d<column>"):
        parse_kernel("RBF(x3)")


def test_to_sklearn_builds_the_same_kernel_as_by_hand():
    expr = parse_kernel("Constant * RBF + DotProduct + White")
    kernel = expr.to_sklearn()
    X = np.random.default_rng(0).normal(size=(7, 3))
    by_hand = sk.ConstantKernel() * sk.RBF() + sk.DotProduct() + sk.WhiteKernel()
    np.testing.assert_allclose(kernel(X), by_hand(X), rtol=1e-14)


def test_single_dimension_kernel_sees_only_its_column():
    kernel = parse_kernel("RBF(d1)").to_sklearn()
    X = np.random.default_rng(1).normal(size=(6, 3))
    np.testing.assert_allclose(kernel(X), sk.RBF()(X[:, [1]]), rtol=1e-14)
    assert isinstance(kernel, OnDimension)


def test_n_hyperparameters_counts_free_sklearn_dimensions():
    expr = parse_kernel("Constant * RBF(d0) * Periodic(d1) + RationalQuadratic + White")
    assert expr.n_hyperparameters == 1 + 1 + 2 + 2 + 1
    assert expr.n_hyperparameters == expr.to_sklearn().n_dims


def test_ard_kernel_counts_one_length_scale_per_input():
    expr = parse_kernel("Constant * RBF(ard) + White")
    assert expr.count_hyperparameters(n_features=4) == 6


def test_fixed_bounds_are_not_counted():
    expr = Base("Constant", params={"constant_value": 2.0}, bounds={"constant_value": "fixed"})
    assert (expr * Base("RBF")).n_hyperparameters == 1


def test_sklearn_round_trip_keeps_fitted_values():
    kernel = sk.ConstantKernel(2.5) * OnDimension(sk.Matern(0.7, nu=2.5), 3) + sk.WhiteKernel(0.01)
    expr = KernelExpr.from_sklearn(kernel)
    assert str(expr) == "Constant × Matern52(d3) + White"
    back = expr.to_sklearn()
    X = np.random.default_rng(2).normal(size=(5, 4))
    np.testing.assert_allclose(back(X), kernel(X), rtol=1e-14)


def test_from_sklearn_rejects_kernels_outside_the_base_set():
    with pytest.raises(ValueError, match="nu=0.7"):
        KernelExpr.from_sklearn(sk.Matern(nu=0.7))


def test_json_round_trip_keeps_structure_values_and_bounds():
    kernel = sk.ConstantKernel(3.0) * sk.RBF([0.5, 2.0], length_scale_bounds=(1e-2, 10.0))
    expr = KernelExpr.from_sklearn(kernel + sk.WhiteKernel(0.1))
    text = json.dumps(expr.to_json())
    back = KernelExpr.from_json(json.loads(text))
    assert str(back) == "Constant × RBF(ard) + White"
    assert back.params_equal(expr)
    assert back.to_sklearn().k1.k2.length_scale_bounds == (1e-2, 10.0)


def test_canonical_form_makes_sum_order_irrelevant():
    a = parse_kernel("RBF(d0) + DotProduct(d1) + White")
    b = parse_kernel("White + DotProduct(d1) + RBF(d0)")
    assert a == b and hash(a) == hash(b)
    assert a.key == b.key == "DotProduct(d1) + RBF(d0) + White"


def test_canonical_form_makes_product_order_and_nesting_irrelevant():
    a = parse_kernel("(RBF(d0) * Periodic(d1)) * Constant")
    b = parse_kernel("Constant * Periodic(d1) * RBF(d0)")
    assert len({a, b}) == 1


def test_different_dimensions_are_different_candidates():
    assert parse_kernel("RBF(d0)") != parse_kernel("RBF(d1)")


def test_repeated_amplitudes_merge_into_one():
    expr = parse_kernel("Constant * Constant * RBF + Constant + Constant + White")
    canon = expr.canonical()
    assert str(canon) == "Constant + Constant × RBF + White"
    assert canon.n_hyperparameters == 4


def test_merged_amplitude_keeps_the_product_of_values():
    kernel = sk.ConstantKernel(2.0) * sk.ConstantKernel(3.0) * sk.RBF()
    canon = KernelExpr.from_sklearn(kernel).canonical()
    np.testing.assert_allclose(canon.to_sklearn()(np.zeros((1, 1))), [[6.0]])
