"""The GP-limits probe: its grid, its slip lags within runs, and the noise floor it fits under."""

import numpy as np
import pandas as pd
import pytest

from bench import gp_limits


def _runs(n_runs, steps=40, seed=0):
    rng = np.random.default_rng(seed)
    frames = []
    for run in range(n_runs):
        t = np.arange(steps)
        slip = np.tanh(np.sin(t / 6.0 + run) + 0.1 * rng.standard_normal(steps))
        x = np.cos(t / 9.0 + 0.5 * run)
        frames.append(
            pd.DataFrame(
                {
                    "run_id": f"run_{run:04d}",
                    "step": t,
                    "x": x,
                    "slip": slip,
                    "force_x": 3 * slip + x + 0.05 * rng.standard_normal(steps),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def test_slip_lags_stay_inside_each_run():
    frame = _runs(2, steps=5)
    lagged, names = gp_limits.with_slip_lags(frame, [2])
    assert names == ["slip_lag2"]
    second = lagged[lagged["run_id"] == "run_0001"]
    slip = second["slip"].to_numpy()
    # the first two steps of run 1 hold run 1's first slip, not run 0's last ones
    np.testing.assert_allclose(second["slip_lag2"].to_numpy(), [slip[0], slip[0], *slip[:3]])
    with pytest.raises(ValueError, match="slip"):
        gp_limits.with_slip_lags(frame.drop(columns="slip"), [1])


def test_grid_has_one_exact_and_one_sparse_row_per_setting_and_honours_the_floor():
    train, validation, test = _runs(8), _runs(3, seed=1), _runs(2, seed=2)
    settings = {"sparse": {"exact_row_limit": 100}, "peers": {"se_ard_restarts": 0}}
    table = gp_limits.limits_grid(
        train,
        validation,
        test,
        ["x", "slip"],
        "force_x",
        subsamples=[60],
        inducing=[8, 16],
        noise_floors=[None, 0.2],
        lags=[(), (3,)],
        settings=settings,
    )
    assert list(table.columns) == list(gp_limits.COLUMNS)
    # 2 lag sets x 2 floors, each an exact fit and two sparse refits
    assert len(table) == 12
    assert set(table["n_inputs"]) == {2, 3}
    assert table.groupby("model").size().to_dict() == {"exact": 4, "sparse": 8}
    assert table["validation_rmse"].notna().all() and table["test_rmse"].notna().all()
    floored = table[table["noise_floor"] == 0.2]
    assert (floored["noise_level"] >= 0.2 - 1e-9).all()
    # the sparse rows keep the exact fit's hyperparameters, noise included
    for _, group in table.groupby(["lags", "noise_floor"], dropna=False):
        assert np.allclose(group["noise_level"], group["noise_level"].iloc[0])
