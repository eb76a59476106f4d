"""The study config: defaults from the schema, and errors that name the key."""

import copy

import pytest
import yaml
from conftest import REPO

from wheelgp.config import (
    ConfigError,
    check_data_sources,
    dataset_derived_settings,
    load_config,
    method_settings,
    validate_config,
)

MINIMAL = {"datasets": {"terra": {"simulate": {"fidelity": "terra"}}}}


def config(**overrides):
    data = copy.deepcopy(MINIMAL)
    data.update(overrides)
    return data


@pytest.mark.parametrize("name", ["config.yaml", "smoke.yaml", "thesis.yaml", "repeated.yaml"])
def test_shipped_configs_are_valid(name):
    loaded = load_config(REPO / "config" / name)
    assert set(loaded["datasets"]) == {"terra", "scm"}


def test_defaults_are_filled_in():
    loaded = validate_config(config())
    assert loaded["split"] == {
        "train": 0.7,
        "validation": 0.2,
        "test": 0.1,
        "seed": 42,
        "repeats": 1,
    }
    assert loaded["datasets"]["terra"]["simulate"]["runs"] == 100
    assert loaded["features"]["leak_columns"][-1] == "torque_z"
    assert "compositional" in loaded["search"]["methods"]


def test_unknown_top_level_key_is_named():
    with pytest.raises(ConfigError, match=r"unknown key 'splitt'"):
        validate_config(config(splitt={"seed": 1}))


def test_mistyped_nested_key_is_named_with_its_path():
    data = config()
    data["datasets"]["terra"]["simulate"]["runz"] = 3
    with pytest.raises(
        ConfigError,
        match=r"unknown key 'datasets.terra.simulate.runz' \(allowed here: fidelity, format, runs",
    ):
        validate_config(data)


def test_wrong_type_names_the_key():
    with pytest.raises(ConfigError, match=r"config: split.seed: 'abc' is not of type 'integer'"):
        validate_config(config(split={"seed": "abc"}))


def test_zero_split_repeats_is_an_error():
    with pytest.raises(ConfigError, match=r"config: split.repeats: 0 is less than the minimum"):
        validate_config(config(split={"repeats": 0}))


def test_dataset_needs_exactly_one_source():
    data = config()
    data["datasets"]["terra"]["table"] = {"path": "x.csv", "target": "y"}
    with pytest.raises(
        ConfigError,
        match=r"datasets.terra must have exactly one of simulate, runs, table"
        r" \(found: simulate, table\)",
    ):
        validate_config(data)


def test_split_fractions_must_sum_to_one():
    with pytest.raises(ConfigError, match="must be 1, got 1.1"):
        validate_config(config(split={"train": 0.8}))


def test_unknown_method_and_setting_are_named():
    with pytest.raises(ConfigError, match=r"search.methods.mine: unknown algorithm 'annealing'"):
        validate_config(config(search={"methods": {"mine": {"algorithm": "annealing"}}}))
    with pytest.raises(
        ConfigError, match=r"unknown key 'search.methods.halving.settings.subsampel'"
    ):
        validate_config(config(search={"methods": {"halving": {"settings": {"subsampel": 10}}}}))


def test_method_settings_layer_defaults_shared_and_own(tmp_path):
    data = validate_config(
        config(
            search={
                "defaults": {"subsample": 111},
                "methods": {
                    "fast": {"algorithm": "greedy_bic", "settings": {"subsample": 222}},
                    "greedy_bic": {},
                },
            }
        )
    )
    assert method_settings(data, "fast") == (
        "greedy_bic",
        {**method_settings(data, "greedy_bic")[1], "subsample": 222},
    )
    assert method_settings(data, "greedy_bic")[1]["subsample"] == 111


def test_invalid_yaml_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("datasets: [unclosed")
    with pytest.raises(ConfigError, match=r"bad.yaml: not valid YAML"):
        load_config(path)
    path.write_text(yaml.safe_dump(MINIMAL))
    assert load_config(path)["datasets"]["terra"]["simulate"]["fidelity"] == "terra"


def test_nested_evaluation_setting_typo_is_named():
    with pytest.raises(ConfigError, match=r"unknown key 'evaluate.settings.tuning.restarts'"):
        validate_config(config(evaluate={"settings": {"tuning": {"restarts": [0]}}}))


def test_run_data_target_must_be_a_contract_column():
    with pytest.raises(
        ConfigError, match=r"target: 'forcex' is not a column .* \(did you mean 'force_x'\?\)"
    ):
        validate_config(config(target="forcex"))
    table_only = {"datasets": {"t": {"table": {"path": "t.csv", "target": "strength"}}}}
    assert validate_config({**table_only, "target": "forcex"})["target"] == "forcex"


def test_too_few_simulated_runs_for_the_split_name_the_key():
    data = config()
    data["datasets"]["terra"]["simulate"]["runs"] = 2
    with pytest.raises(ConfigError, match=r"datasets.terra.simulate.runs: 2 run\(s\); a 70%"):
        validate_config(data)


def test_table_group_cannot_be_the_target():
    data = {"datasets": {"t": {"table": {"path": "t.csv", "target": "y", "group": "y"}}}}
    with pytest.raises(ConfigError, match=r"datasets.t.table.group: 'y' is the target"):
        validate_config(data)


def test_data_sources_are_checked_before_any_job(tmp_path):
    folder = tmp_path / "runs"
    folder.mkdir()
    for i in range(2):
        (folder / f"run_{i}.parquet").write_bytes(b"")
    runs = validate_config({"datasets": {"mine": {"runs": {"folder": str(folder)}}}})
    with pytest.raises(ConfigError, match=r"datasets.mine.runs.folder: 2 run\(s\)"):
        check_data_sources(runs)
    (folder / "run_2.parquet").write_bytes(b"")
    check_data_sources(runs)  # three files: enough for the split (contents are ingest's job)
    table = validate_config({"datasets": {"t": {"table": {"path": "nothing.csv", "target": "y"}}}})
    with pytest.raises(ConfigError, match=r"datasets.t.table.path: nothing.csv does not exist"):
        check_data_sources(table)


def test_bounds_have_defaults_and_must_be_positive():
    assert validate_config(config())["ingest"]["bounds"]["force"] == 1e5
    with pytest.raises(ConfigError, match=r"ingest.bounds.force: -1 is less than or equal"):
        validate_config(config(ingest={"bounds": {"force": -1}}))


def test_derived_inputs_layer_defaults_study_and_dataset():
    data = config(features={"derived": {"history": {"windows": [10]}, "sinkage": True}})
    data["datasets"]["terra"]["derived"] = {"sinkage": False, "terrain": True}
    settings = dataset_derived_settings(validate_config(data), "terra")
    assert settings["history"] == {"columns": ["slip"], "lags": [], "windows": [10]}
    assert settings["sinkage"] is False
    assert len(settings["terrain"]) == 6
    assert settings["enabled"] is True


def test_a_derived_history_of_the_target_is_a_config_error():
    data = config(features={"derived": {"history": {"columns": ["torque_y"]}}})
    with pytest.raises(ConfigError, match="names 'torque_y', the target or a leak column"):
        validate_config(data)


def test_unknown_derived_key_of_a_dataset_is_named():
    data = config()
    data["datasets"]["terra"]["derived"] = {"slipp": True}
    with pytest.raises(ConfigError, match="datasets.terra.derived.slipp"):
        validate_config(data)
