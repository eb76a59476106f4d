"""Derived inputs: slip, history within a run, terrain under the wheel, no leakage."""

import numpy as np
import pandas as pd
import pytest

from wheelgp.contract import HEIGHT_MAP_EXTENT_M, HEIGHT_MAP_SIDE, KINEMATIC_COLUMNS
from wheelgp.features.derived import (
    TERRAIN_COLUMNS,
    DerivedError,
    alternative_columns,
    derive_inputs,
    lagged,
    mobilised_slip,
    read_height_maps,
    relaxed_slip,
    resolve_derived_settings,
    rim_clearance_height,
    shear_memory_variants,
    slip_ratio,
    terrain_features,
    trailing_mean,
)

LEAKS = ["force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z"]
SPACING = HEIGHT_MAP_EXTENT_M / HEIGHT_MAP_SIDE


def plane_maps(height=0.0, slope_x=0.0, slope_y=0.0, rows=1):
    """Height maps of the plane h = height + slope_x * x + slope_y * y around the wheel."""
    x = (np.arange(HEIGHT_MAP_SIDE) - HEIGHT_MAP_SIDE // 2) * SPACING
    y = (np.arange(HEIGHT_MAP_SIDE) - (HEIGHT_MAP_SIDE - 1) / 2) * SPACING
    grid = height + slope_x * x[:, None] + slope_y * y[None, :]
    return np.repeat(grid.reshape(1, -1), rows, axis=0)


def runs_table(n_runs=3, rows=20, seed=0):
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(rng.normal(size=(n_runs * rows, 18)), columns=list(KINEMATIC_COLUMNS))
    frame.insert(0, "step", np.tile(np.arange(rows, dtype=np.int32), n_runs))
    frame.insert(0, "run_id", np.repeat([f"run_{i}" for i in range(n_runs)], rows))
    maps = rng.normal(scale=2e-3, size=(len(frame), HEIGHT_MAP_SIDE**2)).astype(np.float32)
    return frame, maps


def batches(frame, maps):
    return [(frame["run_id"].to_numpy(), frame["step"].to_numpy(), maps)]


def test_slip_is_the_driving_and_the_braking_ratio():
    r = 0.125
    omega = np.array([2.0, 2.0, 1.0, 1.0])
    v = np.array([0.25, 0.20, 0.25, 0.0])
    np.testing.assert_allclose(
        slip_ratio(omega, v, r),
        [0.0, (0.25 - 0.20) / 0.25, (0.125 - 0.25) / 0.25, 1.0],
    )


def test_slip_tends_to_zero_at_standstill_and_stays_bounded():
    omega = np.array([0.0, 1e-6, 0.0, 2.0])
    v = np.array([0.0, 0.0, -1e-5, -0.3])
    s = slip_ratio(omega, v, 0.125, speed_floor=0.01)
    assert s[0] == 0.0
    assert abs(s[1]) < 1e-4 and abs(s[2]) < 2e-3
    assert s[3] == 1.0  # driving forward while sliding back: clipped at full slip


def test_lag_never_crosses_a_run_boundary_and_holds_the_first_value():
    values = np.array([1.0, 2, 3, 4, 10, 20, 30])
    starts = np.array([0, 4])
    np.testing.assert_array_equal(lagged(values, starts, 2), [1, 1, 1, 2, 10, 10, 10])


def test_trailing_mean_expands_over_the_first_steps_of_each_run():
    values = np.array([1.0, 3, 5, 7, 10, 20])
    starts = np.array([0, 4])
    np.testing.assert_allclose(trailing_mean(values, starts, 2), [1, 2, 4, 6, 10, 15])


def test_terrain_of_a_plane_is_its_height_and_slopes_with_no_roughness():
    maps = plane_maps(height=0.004, slope_x=0.1, slope_y=-0.05)
    terrain = terrain_features(maps, resolve_derived_settings())
    assert terrain["terrain_height"].iat[0] == pytest.approx(0.004, abs=1e-12)
    assert terrain["terrain_slope_x"].iat[0] == pytest.approx(0.1)
    assert terrain["terrain_slope_y"].iat[0] == pytest.approx(-0.05)
    assert terrain["terrain_roughness"].iat[0] == pytest.approx(0.0, abs=1e-12)
    settings = resolve_derived_settings()
    # the patch ahead is centred contact_half_length + ahead_length / 2 in front of the wheel
    mid_ahead = np.mean(
        [
            x
            for x in (np.arange(HEIGHT_MAP_SIDE) - HEIGHT_MAP_SIDE // 2) * SPACING
            if settings["contact_half_length"] + 1e-12
            < x
            <= settings["contact_half_length"] + settings["ahead_length"] + 1e-12
        ]
    )
    assert terrain["terrain_rise_ahead"].iat[0] == pytest.approx(0.1 * mid_ahead)


def test_bumps_under_the_wheel_are_roughness_and_bumps_ahead_are_not():
    settings = resolve_derived_settings()
    maps = plane_maps(rows=2)
    grid = maps.reshape(2, HEIGHT_MAP_SIDE, HEIGHT_MAP_SIDE)
    grid[0, HEIGHT_MAP_SIDE // 2, ::2] = 0.003  # a ridge under the wheel
    grid[1, HEIGHT_MAP_SIDE // 2 + 15, ::2] = 0.003  # the same ridge ahead of the patch
    terrain = terrain_features(grid.reshape(2, -1), settings)
    assert terrain["terrain_roughness"].iat[0] > 1e-4
    assert terrain["terrain_roughness"].iat[1] == pytest.approx(0.0, abs=1e-12)
    assert terrain["terrain_roughness_ahead"].iat[1] > 1e-4


def test_sinkage_is_the_depth_of_the_rim_below_a_flat_surface():
    settings = resolve_derived_settings({"sinkage": True})
    frame, _ = runs_table(n_runs=1, rows=2)
    frame["coordinate_z"] = [0.125, 0.125 - 0.01]
    maps = plane_maps(height=0.0, rows=2)
    assert rim_clearance_height(maps, settings) == pytest.approx([0.0, 0.0])
    out, _ = derive_inputs(frame, batches(frame, maps), settings, LEAKS)
    np.testing.assert_allclose(out["sinkage"], [0.0, 0.01], atol=1e-12)


def test_no_derived_column_changes_when_the_target_and_leak_columns_do():
    frame, maps = runs_table()
    settings = resolve_derived_settings(
        {
            "terrain": True,
            "sinkage": True,
            "history": {"columns": ["slip", "velocity_z"], "lags": [1, 3], "windows": [4]},
        }
    )
    first, made = derive_inputs(frame, batches(frame, maps), settings, LEAKS)
    perturbed = frame.copy()
    rng = np.random.default_rng(1)
    perturbed[LEAKS] = rng.normal(scale=100.0, size=(len(frame), len(LEAKS)))
    second, _ = derive_inputs(perturbed, batches(perturbed, maps), settings, LEAKS)
    derived = [m["column"] for m in made if m["column"]]
    # slip, four relaxed and two mobilised slips, terrain, sinkage, history
    assert len(derived) == 1 + 6 + len(TERRAIN_COLUMNS) + 1 + 2 * 3
    pd.testing.assert_frame_equal(first[derived], second[derived])
    pd.testing.assert_frame_equal(second[LEAKS], perturbed[LEAKS])


def test_a_history_of_the_target_is_refused():
    frame, maps = runs_table()
    settings = resolve_derived_settings({"history": {"columns": ["force_x"]}})
    with pytest.raises(DerivedError, match="history.columns names 'force_x'"):
        derive_inputs(frame, batches(frame, maps), settings, LEAKS)


def test_history_of_a_run_does_not_depend_on_the_other_runs():
    frame, maps = runs_table()
    settings = resolve_derived_settings({"terrain": True, "history": {"lags": [2]}})
    whole, _ = derive_inputs(frame, batches(frame, maps), settings, LEAKS)
    alone = frame["run_id"] == "run_1"
    part, _ = derive_inputs(frame[alone], batches(frame[alone], maps[alone]), settings, LEAKS)
    pd.testing.assert_frame_equal(whole[alone].reset_index(drop=True), part.reset_index(drop=True))


def test_disabled_gives_back_the_ingest_table():
    frame, maps = runs_table()
    out, made = derive_inputs(
        frame.iloc[::-1], batches(frame, maps), resolve_derived_settings({"enabled": False}), LEAKS
    )
    pd.testing.assert_frame_equal(out, frame)
    assert made == []


def test_a_table_without_height_maps_gets_slip_and_history_and_says_what_it_skipped():
    frame, _ = runs_table()
    settings = resolve_derived_settings({"terrain": True, "sinkage": True})
    out, made = derive_inputs(frame, None, settings, LEAKS)
    assert {"slip", "slip_relaxed_50mm_u1", "slip_mean30"} <= set(out.columns)
    assert not set(TERRAIN_COLUMNS) & set(out.columns)
    assert {m["kind"] for m in made if m["skipped"]} == {"terrain", "sinkage"}


def test_relaxed_slip_follows_a_step_of_slip_over_the_relaxation_length():
    omega = np.r_[np.full(5, 1.0), np.full(400, 2.0)]  # rim speed 0.125 -> 0.25 m/s
    v = np.full(len(omega), 0.125)  # slip 0 -> 0.5
    sigma, dt = 0.025, 1 / 300
    s = relaxed_slip(omega, v, np.array([0]), 0.125, sigma, dt)
    assert s[4] == 0.0 and s[-1] == pytest.approx(0.5, abs=1e-4)
    # first order in travelled slip distance: 1 - 1/e of the step after about
    # sigma / max(|omega r|, |v|) seconds
    steps = np.argmax(s >= 0.5 * (1 - np.exp(-1))) - 4
    assert steps * dt == pytest.approx(sigma / 0.25, rel=0.15)


def test_a_reversal_releases_the_stored_shear_faster_with_stiff_unloading():
    omega = np.r_[np.full(200, 2.0), np.full(800, 0.5)]  # slip +0.5, then braking at -0.5
    v = np.full(len(omega), 0.125)
    sigma, dt = 0.025, 1 / 300
    symmetric = relaxed_slip(omega, v, np.array([0]), 0.125, sigma, dt)
    stiff = relaxed_slip(omega, v, np.array([0]), 0.125, sigma, dt, unloading=10.0)
    np.testing.assert_allclose(stiff[:200], symmetric[:200])  # loading: the same model
    crossing = [int(np.argmax(s[200:] < 0)) for s in (symmetric, stiff)]
    assert crossing[1] < crossing[0] / 3  # the stored shear is gone several times sooner
    assert stiff[-1] == pytest.approx(-0.5, abs=1e-3)  # the same steady state
    assert symmetric[-1] == pytest.approx(-0.5, abs=1e-3)


def test_one_shear_memory_keeps_its_plain_name_and_several_are_alternatives():
    one = resolve_derived_settings(
        {"relaxation_length": 0.05, "shear_unloading": 1, "mobilised_slip": False}
    )
    assert shear_memory_variants(one) == {
        "slip_relaxed": {"model": "relaxed", "length": 0.05, "unloading": 1.0}
    }
    assert alternative_columns(one) == {}
    several = resolve_derived_settings()
    assert list(shear_memory_variants(several)) == [
        "slip_relaxed_50mm_u1",
        "slip_relaxed_50mm_u10",
        "slip_relaxed_20mm_u1",
        "slip_relaxed_20mm_u10",
        "slip_mobilised_50mm",
        "slip_mobilised_20mm",
    ]
    assert alternative_columns(several)["shear_memory"][0] == "slip_relaxed_50mm_u1"
    assert shear_memory_variants(resolve_derived_settings({"relaxation_length": None})) == {}
    assert alternative_columns(resolve_derived_settings({"enabled": False})) == {}


@pytest.mark.parametrize("n_runs", [3, 40])
def test_shear_memory_of_many_runs_at_once_equals_each_run_alone(n_runs):
    """Few runs step on floats, many step together (one step of every run at a time):
    both are each run's own recursion, to the bit, whatever the run lengths."""
    rng = np.random.default_rng(5)
    lengths = rng.integers(1, 60, n_runs)
    starts = np.r_[0, np.cumsum(lengths)[:-1]]
    omega = rng.normal(2.0, 1.5, lengths.sum())
    v = rng.normal(0.2, 0.1, lengths.sum())
    for slip in (
        lambda o, x, st: relaxed_slip(o, x, st, 0.125, 0.02, 1 / 300, unloading=10.0),
        lambda o, x, st: mobilised_slip(o, x, st, 0.125, 0.05, 1 / 300),
    ):
        together = slip(omega, v, starts)
        alone = np.concatenate(
            [
                slip(omega[a : a + n], v[a : a + n], np.array([0]))
                for a, n in zip(starts, lengths, strict=True)
            ]
        )
        np.testing.assert_array_equal(together, alone)


def test_mobilised_slip_turns_at_once_and_remembers_only_the_magnitude():
    omega = np.r_[np.full(300, 2.0), np.full(300, 0.5)]  # slip +0.5, then braking at -0.5
    v = np.full(len(omega), 0.125)
    sigma, dt = 0.025, 1 / 300
    s = mobilised_slip(omega, v, np.array([0]), 0.125, sigma, dt)
    relaxed = relaxed_slip(omega, v, np.array([0]), 0.125, sigma, dt)
    assert s[299] == pytest.approx(np.tanh(10) * 0.5, abs=1e-3)  # steady: the slip itself
    assert s[300] < -0.4  # the direction turns with the slip at once ...
    assert relaxed[300] > 0.4  # ... where the signed memory still pushes forwards
    assert s[-1] == pytest.approx(-0.5, abs=1e-3)


@pytest.mark.parametrize(
    "layer",
    [{"relaxation_length": []}, {"relaxation_length": [0.05, -1]}, {"shear_unloading": 0.5}],
)
def test_bad_relaxation_settings_name_the_key(layer):
    key = next(iter(layer))
    with pytest.raises(DerivedError, match=f"features.derived.{key} must be"):
        resolve_derived_settings(layer)


def test_unknown_setting_names_the_key():
    with pytest.raises(DerivedError, match=r"unknown key 'datasets.scm.derived.slipp'"):
        resolve_derived_settings({"slipp": True}, where="datasets.scm.derived")


def test_the_key_only_height_map_file_of_a_table_dataset_gives_no_batches(tmp_path):
    path = tmp_path / "height_maps.parquet"
    pd.DataFrame(
        {"run_id": pd.Series([], dtype=str), "step": pd.Series([], dtype="int32")}
    ).to_parquet(path)
    assert list(read_height_maps(path)) == []
