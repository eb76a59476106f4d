"""Run files of the embedded simulator: the ingest contract, determinism, pairing."""

import dataclasses

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from wheelgp.contract import HEIGHT_MAP_COLUMNS, HEIGHT_MAP_LIST_COLUMN, KINEMATIC_COLUMNS
from wheelgp.simulate import (
    FIDELITIES,
    SOIL_MODES,
    sample_scenarios,
    simulate_runs,
    write_dataset,
)
from wheelgp.simulate import dataset as dataset_module

ZERO_COLUMNS = [
    "coordinate_y",
    "velocity_y",
    "angular_velocity_x",
    "angular_velocity_z",
    "gravity_y",
]


def read_run(path):
    table = pq.read_table(path)
    kin = table.select(list(KINEMATIC_COLUMNS)).to_pandas()
    maps = table.column(HEIGHT_MAP_LIST_COLUMN).combine_chunks()
    return kin, maps.flatten().to_numpy().reshape(len(kin), -1)


def test_public_names():
    assert FIDELITIES == ("terra", "scm")
    assert SOIL_MODES == ("narrow", "wide")


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_parquet_file_follows_the_contract(tmp_path, fidelity):
    paths = write_dataset(tmp_path, fidelity=fidelity, n_runs=2, seed=3)
    assert [p.name for p in paths] == ["run_0000.parquet", "run_0001.parquet"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [p.name for p in paths]
    schema = pq.read_schema(paths[0])
    assert schema.names == [*KINEMATIC_COLUMNS, HEIGHT_MAP_LIST_COLUMN]
    assert all(schema.field(c).type == pa.float64() for c in KINEMATIC_COLUMNS)
    assert schema.field(HEIGHT_MAP_LIST_COLUMN).type == pa.list_(pa.float32(), 4096)
    kin, maps = read_run(paths[0])
    assert len(kin) == 151 and maps.shape == (151, 4096)
    assert np.isfinite(kin.to_numpy()).all() and np.isfinite(maps).all()
    assert not kin[ZERO_COLUMNS].to_numpy().any()
    # metres: a 15 cm patch of gentle terrain, not millimetres or noise
    assert 1e-4 < np.abs(maps).max() < 0.05


def test_terra_torque_and_zero_columns_in_files(tmp_path):
    (path,) = write_dataset(tmp_path, fidelity="terra", n_runs=1, seed=5, n_steps=41)
    kin, _ = read_run(path)
    np.testing.assert_array_equal(kin["torque_y"], -0.125 * kin["force_x"])
    assert not kin["torque_z"].any()
    assert kin["force_z"].min() >= 0


def test_csv_file_follows_the_contract(tmp_path):
    (path,) = write_dataset(tmp_path, fidelity="terra", n_runs=1, seed=4, fmt="csv", n_steps=21)
    assert path.name == "run_0000.csv"
    df = pd.read_csv(path)
    assert list(df.columns) == [*KINEMATIC_COLUMNS, *HEIGHT_MAP_COLUMNS]
    assert len(df) == 21
    result = simulate_runs(fidelity="terra", n_runs=1, seed=4, n_steps=21)
    np.testing.assert_allclose(df[list(KINEMATIC_COLUMNS)].to_numpy(), result.kinematics[0])
    np.testing.assert_allclose(
        df[list(HEIGHT_MAP_COLUMNS)].to_numpy(), result.height_maps[0], rtol=1e-6
    )


def test_same_seed_same_files_different_seed_different(tmp_path):
    a = write_dataset(tmp_path / "a", fidelity="terra", n_runs=3, seed=11, n_steps=31)
    b = write_dataset(tmp_path / "b", fidelity="terra", n_runs=3, seed=11, n_steps=31)
    c = write_dataset(tmp_path / "c", fidelity="terra", n_runs=3, seed=12, n_steps=31)
    for pa_, pb, pc in zip(a, b, c, strict=True):
        ka, ma = read_run(pa_)
        kb, mb = read_run(pb)
        kc, mc = read_run(pc)
        pd.testing.assert_frame_equal(ka, kb)
        np.testing.assert_array_equal(ma, mb)
        assert not np.allclose(ka["force_x"], kc["force_x"])
        assert not np.allclose(ma, mc)


def test_runs_do_not_depend_on_study_size_or_workers():
    small = simulate_runs(fidelity="terra", n_runs=3, seed=7, n_steps=31)
    large = simulate_runs(fidelity="terra", n_runs=70, seed=7, n_steps=31, workers=2)
    np.testing.assert_array_equal(small.kinematics, large.kinematics[:3])
    np.testing.assert_array_equal(small.height_maps, large.height_maps[:3])


@pytest.mark.slow
def test_scm_runs_do_not_depend_on_batching_or_workers():
    one_batch = simulate_runs(fidelity="scm", n_runs=3, seed=8, n_steps=11)
    split = simulate_runs(fidelity="scm", n_runs=3, seed=8, n_steps=11, batch_size=1, workers=2)
    np.testing.assert_array_equal(one_batch.kinematics, split.kinematics)
    np.testing.assert_array_equal(one_batch.height_maps, split.height_maps)


def test_paired_runs_share_the_scenario():
    terra = simulate_runs(fidelity="terra", n_runs=2, seed=21, n_steps=11, height_maps=False)
    scm = simulate_runs(fidelity="scm", n_runs=2, seed=21, n_steps=11, height_maps=False)
    for field in dataclasses.fields(terra.scenarios):
        a, b = getattr(terra.scenarios, field.name), getattr(scm.scenarios, field.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b
    gravity = [KINEMATIC_COLUMNS.index(c) for c in ("gravity_x", "gravity_z")]
    omega = KINEMATIC_COLUMNS.index("angular_velocity_y")
    np.testing.assert_array_equal(terra.kinematics[..., gravity], scm.kinematics[..., gravity])
    np.testing.assert_array_equal(terra.kinematics[..., omega], scm.kinematics[..., omega])
    # same scenario, different physics
    assert not np.allclose(terra.kinematics[..., 0], scm.kinematics[..., 0])


def test_scenario_depends_on_seed_and_run_id_only():
    a = sample_scenarios(5, [0, 1, 2, 3])
    b = sample_scenarios(5, [3, 1])
    np.testing.assert_array_equal(a.slope[[3, 1]], b.slope)
    np.testing.assert_array_equal(a.terrain[[3, 1]], b.terrain)
    np.testing.assert_array_equal(a.k_phi[[3, 1]], b.k_phi)
    other = sample_scenarios(6, [0, 1, 2, 3])
    assert not np.any(other.slope == a.slope)


def test_soil_mode_changes_only_the_soil():
    narrow = sample_scenarios(9, range(20), "narrow")
    wide = sample_scenarios(9, range(20), "wide")
    np.testing.assert_array_equal(narrow.slope, wide.slope)
    np.testing.assert_array_equal(narrow.terrain, wide.terrain)
    spread = np.std(np.log(narrow.k_phi)), np.std(np.log(wide.k_phi))
    assert spread[0] < 0.05 < 0.3 < spread[1]


def test_scenario_distributions_match_the_spec():
    scen = sample_scenarios(0, range(400))
    slope = np.rad2deg(scen.slope)
    assert 7.0 < slope.std() < 10.0 and np.abs(slope).max() <= 28.0
    omega = np.concatenate([scen.omega_start, scen.omega_end])
    assert 0.05 < np.mean(omega == 0.0) < 0.15 and 0.05 < np.mean(omega == 2.0) < 0.15
    assert 0.2 < scen.unsettled.mean() < 0.4
    assert np.abs(scen.terrain.mean(axis=(1, 2))).max() < 1e-12  # zero-mean strips
    assert scen.terrain.shape[1:] == (320, 96)  # longer and wider than the 64 x 64 window


def test_killed_write_leaves_no_complete_looking_file(tmp_path, monkeypatch):
    def crash(table, where, **kwargs):
        with open(where, "wb") as fh:
            fh.write(b"PAR1 half a file")
        raise KeyboardInterrupt

    monkeypatch.setattr(dataset_module.pq, "write_table", crash)
    with pytest.raises(KeyboardInterrupt):
        write_dataset(tmp_path, fidelity="terra", n_runs=1, seed=0, n_steps=11)
    assert list(tmp_path.iterdir()) == []


def test_stale_run_files_of_a_larger_study_are_removed(tmp_path):
    write_dataset(tmp_path, fidelity="terra", n_runs=3, seed=0, n_steps=11)
    (tmp_path / "notes.txt").write_text("keep me")
    write_dataset(tmp_path, fidelity="terra", n_runs=2, seed=0, n_steps=11)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "notes.txt",
        "run_0000.parquet",
        "run_0001.parquet",
    ]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fidelity": "chrono"}, "fidelity 'chrono'"),
        ({"soil_mode": "mud"}, "soil_mode 'mud'"),
        ({"fmt": "xlsx"}, "format 'xlsx'"),
        ({"n_runs": 0}, "n_runs must be >= 1"),
        ({"n_steps": 1000}, "n_steps must be in"),
    ],
)
def test_bad_settings_are_named_in_the_error(tmp_path, kwargs, message):
    settings = {"fidelity": "terra", "n_runs": 1, "seed": 0, **kwargs}
    with pytest.raises(ValueError, match=message):
        write_dataset(tmp_path, **settings)
