"""The recovery benchmark's per-method table: recovered as identifiability allows."""

import pandas as pd

from bench.search import RECOVERY_METHODS, recovered_as_identifiable, recovery_table


def rows(method, case, recovered, gaps):
    return [
        dict(
            case=case,
            seed=seed,
            method=method,
            recovered=r,
            heldout_ll=-gap,
            true_heldout_ll=0.0,
        )
        for seed, (r, gap) in enumerate(zip(recovered, gaps, strict=True))
    ]


def test_a_draw_counts_when_its_structure_is_the_truth_or_it_predicts_as_well():
    frame = pd.DataFrame(
        rows("compositional", "a", [True, False, False, False], [0.5, 0.02, 0.021, -0.3])
    )
    # the truth's form (whatever its held-out score), within 0.02 nats, or better than the truth
    assert list(recovered_as_identifiable(frame)) == [True, True, False, True]
    assert list(recovered_as_identifiable(frame, tolerance=0.0)) == [True, False, False, True]


def test_recovery_table_has_a_row_per_method_and_a_column_per_case():
    frame = pd.DataFrame(
        rows("greedy_bic", "a", [False] * 10, [0.1] * 9 + [0.0])
        + rows("greedy_bic", "b", [False] * 10, [0.0] * 10)
        + rows("compositional", "a", [True] * 9 + [False], [0.0] * 9 + [0.05])
        + rows("compositional", "b", [False] * 10, [0.01] * 10)
    )
    table = recovery_table(frame).set_index("method")
    assert list(table.index) == ["compositional", "greedy_bic"]  # RECOVERY_METHODS order
    assert [m for m, _, _ in RECOVERY_METHODS][:3] == [
        "compositional",
        "compositional_cks3",
        "greedy_bic",
    ]
    assert list(table.columns) == ["a", "b", "all", "structure", "cases_9_of_10"]
    assert table.loc["compositional", "a"] == "9/10" and table.loc["compositional", "b"] == "10/10"
    assert table.loc["compositional", "structure"] == "9/20"
    assert table.loc["compositional", "cases_9_of_10"] == "2/2"
    assert table.loc["greedy_bic", "a"] == "1/10" and table.loc["greedy_bic", "all"] == "11/20"
    assert table.loc["greedy_bic", "cases_9_of_10"] == "1/2"


def test_every_search_method_is_benchmarked():
    from wheelgp.search import METHODS

    assert set(METHODS) <= {method for _, method, _ in RECOVERY_METHODS}
