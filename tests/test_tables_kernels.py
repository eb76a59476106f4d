"""Tables 3.9/3.10: found kernels and their one-line reading from the expression tree."""

import pytest

kernels = pytest.importorskip("wheelgp.kernels")
from wheelgp.tables import interpret_kernel, kernel_table  # noqa: E402

FEATURES = ["velocity_x", "gravity_x", "coordinate_z"]


def reading(text):
    return interpret_kernel(kernels.parse_kernel(text), FEATURES)


def test_a_sum_on_single_dimensions_names_the_features():
    assert reading("RBF(d0) + DotProduct(d1) + White") == (
        "sum of a smooth RBF trend on velocity_x and a linear term on gravity_x plus noise"
    )


def test_a_constant_factor_is_an_amplitude_not_a_term():
    assert reading("Constant * Matern32 + White") == (
        "a once-differentiable Matern-3/2 component on all inputs plus noise"
    )


def test_a_product_of_two_kernels_is_an_interaction():
    assert reading("Constant * Periodic(d2) * DotProduct(d0)") == (
        "an interaction of a periodic component on coordinate_z with a linear term on velocity_x"
    )


def test_ard_reading_names_the_inputs_with_the_shortest_length_scales():
    expr = kernels.Base("RBF", params={"length_scale": [5.0, 0.5, 50.0]}, ard=True)
    assert interpret_kernel(expr, FEATURES) == (
        "a smooth RBF trend on all inputs (most relevant: gravity_x, velocity_x)"
    )


def test_an_unknown_dimension_is_named_by_its_index():
    assert reading("RBF(d7) + White") == "a smooth RBF trend on input d7 plus noise"


def test_kernel_table_has_one_row_per_method_in_name_order():
    found = {
        "halving": kernels.parse_kernel("DotProduct + White").to_json(),
        "greedy_bic": kernels.parse_kernel("Constant * RBF(ard) + DotProduct + White"),
    }
    table = kernel_table(found, FEATURES)
    assert list(table["Method"]) == ["greedy_bic", "halving"]
    assert list(table["Result"]) == [
        "Constant × RBF(ard) + DotProduct + White",
        "DotProduct + White",
    ]
    assert table["Interpretation"].iloc[1] == "a linear term on all inputs plus noise"
    assert list(table["Hyperparameters"]) == [1 + 3 + 1 + 1, 2]


def test_kernel_table_marks_a_method_whose_search_fell_back():
    found = {
        "halving": kernels.parse_kernel("DotProduct + White"),
        "pc_compare": kernels.parse_kernel("Constant * RBF + White"),
    }
    reason = "the combined kernel failed to fit; no candidate fitted; chose the basic kernel"
    table = kernel_table(found, FEATURES, {"halving": None, "pc_compare": reason})
    assert list(table["Fallback"]) == ["", reason]


def test_kernel_table_says_which_input_transform_each_search_used():
    found = {
        "halving": kernels.parse_kernel("DotProduct + White"),
        "pc_compare": kernels.parse_kernel("Constant * RBF + White"),
    }
    infos = {
        "halving": {"input_transform": "standard", "input_transform_probe": None},
        "pc_compare": {
            "input_transform": "rank_gauss",
            "input_transform_probe": {
                "standard": {"val_nlpd": 2.31},
                "rank_gauss": {"val_nlpd": 2.18},
            },
        },
    }
    table = kernel_table(found, FEATURES, transforms=infos)
    assert list(table.columns[:5]) == [
        "Method",
        "Result",
        "Interpretation",
        "Hyperparameters",
        "Input transform",
    ]
    assert table["Input transform"].iloc[0] == "standard"
    assert table["Input transform"].iloc[1] == (
        "rank_gauss (auto: validation NLPD standard 2.31, rank_gauss 2.18)"
    )
    assert "Input transform" not in kernel_table(found, FEATURES).columns
