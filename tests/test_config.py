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


# --- one schema: every key declared, library defaults equal to the schema's and the study's ---


def _schema_properties(node, path, out, schema):
    """Every (dotted path, declaration, required) under ``node``, following $ref."""
    while "$ref" in node:
        target = schema
        for part in node["$ref"].removeprefix("#/").split("/"):
            target = target[part]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
    required = set(node.get("required", []))
    for name, sub in node.get("properties", {}).items():
        out.append((".".join([*path, name]), sub, name in required))
        _schema_properties(sub, [*path, name], out, schema)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict):
        _schema_properties(extra, [*path, "<name>"], out, schema)
    return out


def test_every_schema_key_has_a_description_and_a_default():
    from wheelgp.config import load_schema

    schema = load_schema()
    keys = _schema_properties(schema, [], [], schema)
    for name, node in schema["definitions"].items():
        if name.startswith("settings_"):
            keys += _schema_properties(node, [name], [], schema)
    # keys whose absence means something a default cannot say
    no_default = {"datasets.<name>.label", "search.methods.<name>.algorithm"}
    sources = {f"datasets.<name>.{s}" for s in ("simulate", "runs", "table", "derived")}
    missing_description, missing_default = [], []
    for key, node, required in keys:
        resolved = node
        while "$ref" in resolved and "description" not in resolved:
            target = schema
            for part in resolved["$ref"].removeprefix("#/").split("/"):
                target = target[part]
            resolved = {**target, **{k: v for k, v in resolved.items() if k != "$ref"}}
        if "description" not in resolved:
            missing_description.append(key)
        if not required and "default" not in node and "properties" not in node:
            layered = key.startswith("search.defaults.") or ".hgb_grid." in key
            if key not in no_default | sources and not layered:
                missing_default.append(key)
    assert missing_description == []
    assert missing_default == []
    assert len(keys) > 150  # every search and evaluation setting is declared


def test_every_method_has_its_settings_declared_with_the_library_defaults():
    """The schema's method names and defaults, which the workflow plans with
    (``config.method_defaults``), are the library's."""
    from wheelgp.config import _method_definitions, load_schema, method_defaults
    from wheelgp.search import DEFAULT_SETTINGS, METHODS

    schema = load_schema()
    assert set(_method_definitions()) == set(METHODS)
    for method in METHODS:
        assert method_defaults(method) == DEFAULT_SETTINGS[method], method
    every = {k for s in DEFAULT_SETTINGS.values() for k in s}
    assert set(schema["definitions"]["search_defaults"]["properties"]) == every
    assert set(schema["definitions"]["setting"]) == every


def _declared_defaults(node, schema):
    while "$ref" in node:
        target = schema
        for part in node["$ref"].removeprefix("#/").split("/"):
            target = target[part]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
    if "properties" in node and "default" not in node:
        return {k: _declared_defaults(v, schema) for k, v in node["properties"].items()}
    return node.get("default")


def test_evaluation_derived_and_multifidelity_defaults_are_the_schemas():
    from wheelgp.config import load_schema
    from wheelgp.evaluate import DEFAULT_EVALUATION_SETTINGS
    from wheelgp.features.derived import DEFAULT_DERIVED_SETTINGS
    from wheelgp.multifidelity.study import DEFAULT_CURVE_SETTINGS

    schema = load_schema()
    definitions = schema["definitions"]
    evaluation = _declared_defaults(definitions["evaluation_settings"], schema)
    assert evaluation == DEFAULT_EVALUATION_SETTINGS
    assert _declared_defaults(definitions["derived"], schema) == DEFAULT_DERIVED_SETTINGS
    curve = schema["properties"]["multifidelity"]["properties"]
    assert {k: curve[k]["default"] for k in DEFAULT_CURVE_SETTINGS} == DEFAULT_CURVE_SETTINGS


def test_the_default_study_runs_every_method_with_the_library_defaults():
    from wheelgp.search import DEFAULT_SETTINGS
    from wheelgp.search.compositional import DEFAULTS

    study = load_config(REPO / "config" / "config.yaml")
    assert len(study["search"]["methods"]) == 7
    for name in study["search"]["methods"]:
        algorithm, settings = method_settings(study, name)
        assert settings == DEFAULT_SETTINGS[algorithm]
    # the five settings on which the library and the study once disagreed
    assert DEFAULT_SETTINGS["greedy_bic"]["input_transform"] == "auto"
    assert DEFAULT_SETTINGS["halving"]["n_jobs"] == 1
    assert (DEFAULTS["max_candidates"], DEFAULTS["restarts"]) == (150, 1)
    assert DEFAULTS["data_fresh_start"] is False
    assert study["evaluate"]["settings"] == {}


def test_the_readme_key_reference_is_generated_from_the_schema():
    from wheelgp.config_reference import README, current_block, key_rows, reference

    text = README.read_text()
    assert current_block(text) == reference(), "run: python -m wheelgp.config_reference"
    keys = [row[0] for row in key_rows()]
    assert "evaluate.settings.tuning.prefer_simpler" in keys
    assert "datasets.<name>.simulate.runs" in keys


# --- bad values the schema rejects when the config is read, each naming the key ---------------


BAD_BASES = ["RBF", "Matern53"]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            {"search": {"methods": {"greedy_bic": {"settings": {"base_kernels": BAD_BASES}}}}},
            r"search.methods.greedy_bic.settings.base_kernels: item 1: 'Matern53' is not one of",
        ),
        (
            {"search": {"methods": {"compositional": {"settings": {"base_kernels": ["Periodc"]}}}}},
            r"search.methods.compositional.settings.base_kernels: item 0: 'Periodc'",
        ),
        ({"search": {"defaults": {"subsample": -5}}}, r"search.defaults.subsample: -5 is less"),
        (
            {"search": {"methods": {"halving": {"settings": {"subsample": -5}}}}},
            r"search.methods.halving.settings.subsample: -5 is less",
        ),
        (
            {"search": {"methods": {"halving": {"settings": {"beam": 2}}}}},
            r"unknown key 'search.methods.halving.settings.beam'",
        ),
        ({"split": {"repeats": 2.0}}, r"split.repeats: 2.0 is not of type 'integer'"),
        (
            {"evaluate": {"settings": {"tuning": {"input_scaling": ["robust"]}}}},
            r"evaluate.settings.tuning.input_scaling: item 0: 'robust' is not one of",
        ),
        (
            {"evaluate": {"settings": {"sparse": {"init": "kmeans"}}}},
            r"unknown key 'evaluate.settings.sparse.init'",
        ),
        (
            {"features": {"derived": {"history": {"lags": [1.5]}}}},
            r"features.derived.history.lags: item 0: 1.5 is not of type 'integer'",
        ),
    ],
)
def test_a_bad_setting_is_an_error_naming_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message):
        validate_config(config(**overrides))


def test_simulated_runs_are_bounded():
    data = config()
    data["datasets"]["terra"]["simulate"]["runs"] = 100000
    with pytest.raises(ConfigError, match=r"simulate.runs: 100000 is greater than the maximum"):
        validate_config(data)
    data["datasets"]["terra"]["simulate"]["runs"] = 5000
    assert validate_config(data)["datasets"]["terra"]["simulate"]["runs"] == 5000


def test_features_include_names_a_contract_or_derived_column():
    with pytest.raises(
        ConfigError, match=r"features.include: 'velocty_x' .* \(did you mean 'velocity_x'\?\)"
    ):
        validate_config(config(features={"include": ["velocty_x"]}))
    with pytest.raises(ConfigError, match=r"features.exclude: 'slip_mean99'"):
        validate_config(config(features={"exclude": ["slip_mean99"]}))
    ok = validate_config(config(features={"include": ["velocity_x", "slip", "slip_mean30"]}))
    assert ok["features"]["include"] == ["velocity_x", "slip", "slip_mean30"]


def test_a_key_given_twice_names_the_file_and_line(tmp_path):
    path = tmp_path / "twice.yaml"
    path.write_text(
        "datasets:\n  a: {simulate: {fidelity: terra}}\n  a: {simulate: {fidelity: scm}}\n"
    )
    with pytest.raises(ConfigError, match=r"twice.yaml: line 3: key 'a' is given twice"):
        load_config(path)


@pytest.mark.parametrize(
    ("text", "message"), [("", "the file is empty"), ("- a\n- b\n", "the file holds a list")]
)
def test_an_empty_or_list_study_names_the_file(tmp_path, text, message):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"study.yaml: {message}"):
        load_config(path)


def test_derivable_columns_are_the_columns_the_derive_stage_adds():
    from wheelgp.config import derivable_columns
    from wheelgp.features.derived import resolve_derived_settings

    # the derived columns of the default study's feature selection (selection.csv)
    assert set(derivable_columns(resolve_derived_settings())) == {
        "slip",
        "slip_relaxed_50mm_u1",
        "slip_relaxed_50mm_u10",
        "slip_relaxed_20mm_u1",
        "slip_relaxed_20mm_u10",
        "slip_mobilised_50mm",
        "slip_mobilised_20mm",
        "slip_mean30",
    }
    more = resolve_derived_settings({"terrain": True, "sinkage": True, "history": {"lags": [2]}})
    assert {"terrain_rise_ahead", "sinkage", "slip_lag2"} <= set(derivable_columns(more))
    assert derivable_columns(resolve_derived_settings({"enabled": False})) == []


def test_the_default_leak_list_follows_the_target():
    from wheelgp.ingest.sources import check_sources

    default = validate_config(config())["features"]["leak_columns"]
    assert default == ["force_y", "force_z", "torque_x", "torque_y", "torque_z"]
    chosen = validate_config(config(target="force_y"))
    assert chosen["features"]["leak_columns"] == [
        "force_x",
        "force_z",
        "torque_x",
        "torque_y",
        "torque_z",
    ]
    assert check_sources(chosen)[0] == []  # no sibling wheel output stays an input: no warning
    own = validate_config(config(target="force_y", features={"leak_columns": ["torque_y"]}))
    assert own["features"]["leak_columns"] == ["torque_y"]
    assert "force_x, force_z, torque_x, torque_z (wheel outputs" in check_sources(own)[0][0]
