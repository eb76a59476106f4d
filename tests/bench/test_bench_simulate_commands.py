"""The simulator's report commands: thesis reference tables, stats, learnability."""

import numpy as np

from bench.learnability import evaluate
from bench.stats import (
    THESIS_TABLE_3_1,
    THESIS_TABLE_3_2,
    column_statistics,
    comparison_table,
    main,
)
from wheelgp.contract import KINEMATIC_COLUMNS
from wheelgp.simulate import simulate_runs


def test_thesis_tables_cover_every_column_consistently():
    for table in (THESIS_TABLE_3_1, THESIS_TABLE_3_2):
        assert list(table) == list(KINEMATIC_COLUMNS)
        for mean, std, low, high in table.values():
            assert low <= mean <= high and std >= 0


def test_comparison_table_puts_thesis_beside_simulation():
    result = simulate_runs(fidelity="terra", n_runs=2, seed=0, n_steps=11, height_maps=False)
    stats = column_statistics(result.kinematics)
    np.testing.assert_allclose(stats.loc["force_x", "mean"], result.kinematics[..., 0].mean())
    table = comparison_table(stats, "terra")
    assert len(table) == 18
    row = table.set_index("column").loc["force_z"]
    assert row["thesis mean"] == 38.64 and row["thesis max"] == 99.43
    assert row["sim min"] <= row["sim mean"] <= row["sim max"]


def test_stats_command_prints_both_columns(capsys):
    assert main(["--runs", "2", "--fidelity", "scm", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "Table 3.2" in out and "| force_x |" in out and "120" in out


def test_learnability_scores_every_model_on_held_out_runs():
    result = simulate_runs(fidelity="terra", n_runs=12, seed=2, n_steps=31, height_maps=False)
    scores = evaluate(result.kinematics, gp=False)
    assert set(scores) == {"baseline -M g gravity_x", "linear", "hist gradient boosting"}
    r2, rmse = scores["hist gradient boosting"]
    assert np.isfinite(r2) and rmse > 0
