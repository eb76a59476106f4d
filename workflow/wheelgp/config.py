"""Study configuration: schema validation with defaults and errors that name the key.

The schema (``workflow/schemas/config.schema.yaml``) fixes every key and its
default with ``additionalProperties: false``, so a typo is an error rather
than a silently ignored setting. Method settings are free-form in the schema
and checked here against the library's own defaults, so the list of valid
keys lives next to the code that reads them.
"""

from __future__ import annotations

import copy
import difflib
from pathlib import Path

import jsonschema
import yaml

from wheelgp.errors import WheelgpError

SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"
DATASET_SOURCES = ("simulate", "runs", "table")


class ConfigError(WheelgpError):
    """A configuration problem, with the dotted key path in the message."""


def _with_defaults(validator_class):
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = copy.deepcopy(subschema["default"])
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


_Validator = _with_defaults(jsonschema.Draft202012Validator)


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


def _describe(error: jsonschema.ValidationError) -> str:
    where = _key(error.absolute_path)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        unknown = sorted(set(error.instance) - set(allowed))
        keys = ", ".join(f"'{_key([*error.absolute_path, k])}'" for k in unknown)
        hint = f" (allowed here: {', '.join(allowed)})" if allowed else ""
        return f"config: unknown key {keys}{hint}"
    if error.validator == "oneOf" and error.absolute_path and error.absolute_path[0] == "datasets":
        given = [s for s in DATASET_SOURCES if s in error.instance]
        return (
            f"config: {where} must have exactly one of {', '.join(DATASET_SOURCES)}"
            f" (found: {', '.join(given) or 'none'})"
        )
    if error.validator == "propertyNames":
        return f"config: {where}: name {error.instance!r} must match {error.validator_value}"
    return f"config: {where}: {error.message}"


def validate_config(config: dict, schema_path: str | Path = SCHEMA_PATH) -> dict:
    """Validate ``config`` in place, fill in defaults, and return it.

    Raises :class:`ConfigError` whose message names the offending key.
    """
    schema = yaml.safe_load(Path(schema_path).read_text())
    errors = sorted(_Validator(schema).iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        # The deepest error is the most specific one (oneOf reports its branches too).
        error = max(errors, key=lambda e: len(e.absolute_path))
        if any(e.validator == "additionalProperties" for e in errors):
            error = next(e for e in errors if e.validator == "additionalProperties")
        raise ConfigError(_describe(error))
    _resolve_leak_columns(config)
    _check_split(config["split"])
    _check_datasets(config)
    _check_derived(config)
    _check_method_settings(config)
    _check_multifidelity(config)
    return config


def _resolve_leak_columns(config: dict) -> None:
    """``features.leak_columns: null`` is every wheel output but the target of run datasets."""
    from wheelgp.ingest.sources import default_leak_columns

    if config["features"]["leak_columns"] is None:
        config["features"]["leak_columns"] = default_leak_columns(config["target"])


def _check_multifidelity(config: dict) -> None:
    """Pairs name existing, paired datasets; every paired dataset has a cost per run."""
    from wheelgp.multifidelity.pairing import PairingError, check_pair_config

    block = config["multifidelity"]
    datasets = config["datasets"]
    if block["pairs"] and config["model"]["inputs"] != "features":
        raise ConfigError(
            "config: multifidelity.pairs needs model.inputs: features (each fidelity's "
            "principal components are different inputs, so one GP cannot feed the other)"
        )
    seen = set()
    for i, pair in enumerate(block["pairs"]):
        try:
            check_pair_config(pair["low"], pair["high"], datasets)
        except PairingError as error:
            raise ConfigError(f"config: multifidelity.pairs.{i}: {error}") from None
        if pair["high"] in seen:
            raise ConfigError(
                f"config: multifidelity.pairs.{i}: {pair['high']!r} is the high fidelity of "
                "two pairs (one low fidelity per high-fidelity dataset)"
            )
        seen.add(pair["high"])
        for name in (pair["low"], pair["high"]):
            if "simulate" not in datasets[name] and name not in block["cost_per_run"]:
                raise ConfigError(
                    f"config: multifidelity.cost_per_run.{name} is required: {name} is not "
                    "simulated, so its seconds per run cannot be measured"
                )
    methods = config["search"]["methods"]
    if block["kernel"] != "best" and block["kernel"] not in methods:
        raise ConfigError(
            f"config: multifidelity.kernel: {block['kernel']!r} is not 'best' or a search "
            f"method (search.methods: {', '.join(sorted(methods))})"
        )
    unknown = sorted(set(block["cost_per_run"]) - set(datasets))
    if unknown:
        raise ConfigError(f"config: multifidelity.cost_per_run.{unknown[0]}: no such dataset")


def _check_split(split: dict) -> None:
    total = split["train"] + split["validation"] + split["test"]
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(
            f"config: split.train + split.validation + split.test must be 1, got {total:g}"
        )


def _check_run_count(n_runs: int, config: dict, key: str) -> None:
    from wheelgp.split import SPLITS, SplitError, split_counts

    try:
        split_counts(n_runs, {s: config["split"][s] for s in SPLITS})
    except SplitError as exc:
        raise ConfigError(str(exc).replace("split:", f"config: {key}:", 1)) from None


def _check_datasets(config: dict) -> None:
    """What the config alone decides: the target of run data, run counts, table keys."""
    from wheelgp.contract import KINEMATIC_COLUMNS

    datasets = config["datasets"]
    target = config["target"]
    if any("table" not in entry for entry in datasets.values()) and (
        target not in KINEMATIC_COLUMNS
    ):
        close = difflib.get_close_matches(target, KINEMATIC_COLUMNS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"config: target: {target!r} is not a column of the run contract{hint}")
    for name, entry in datasets.items():
        if "simulate" in entry:
            key = f"datasets.{name}.simulate.runs"
            _check_run_count(entry["simulate"]["runs"], config, key)
        if "table" in entry and entry["table"]["group"] == entry["table"]["target"]:
            raise ConfigError(
                f"config: datasets.{name}.table.group: {entry['table']['group']!r} is the"
                " target; groups must be another column (or null: one group per row)"
            )


def check_data_sources(config: dict) -> None:
    """Checks that need the file system but no job: folders, run counts, table paths.

    Run before any job so that a missing folder or too few run files for the split
    fails at once, naming the key (``validate_config`` must have run).
    """
    from wheelgp.ingest import discover_runs

    for name, entry in config["datasets"].items():
        if "runs" in entry:
            key = f"datasets.{name}.runs.folder"
            runs = discover_runs(entry["runs"]["folder"], entry["runs"]["glob"], key=key)
            _check_run_count(len(runs), config, key)
        if "table" in entry and not Path(entry["table"]["path"]).is_file():
            raise ConfigError(
                f"config: datasets.{name}.table.path: {entry['table']['path']} does not exist"
            )


def dataset_derived_settings(config: dict, name: str) -> dict:
    """The derived-input settings of dataset ``name``: defaults < features.derived < its own."""
    from wheelgp.features.derived import DerivedError, resolve_derived_settings

    own = config["datasets"][name].get("derived")
    try:
        resolve_derived_settings(config["features"]["derived"])
        return resolve_derived_settings(
            config["features"]["derived"], own, where=f"datasets.{name}.derived"
        )
    except DerivedError as exc:
        raise ConfigError(str(exc)) from None


def _check_derived(config: dict) -> None:
    excluded = {config["target"], *config["features"]["leak_columns"]}
    for name, entry in config["datasets"].items():
        settings = dataset_derived_settings(config, name)
        dataset_excluded = excluded | ({entry["table"]["target"]} if "table" in entry else set())
        bad = [c for c in settings["history"]["columns"] if c in dataset_excluded]
        if bad and settings["enabled"]:
            raise ConfigError(
                f"config: features.derived.history.columns of dataset {name} names {bad[0]!r},"
                " the target or a leak column (a derived input may not be made from it)"
            )


def _unknown_settings(given: dict, defaults: dict, where: str) -> None:
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise ConfigError(
            f"config: unknown key '{where}.{unknown[0]}'"
            f" (allowed here: {', '.join(sorted(defaults))})"
        )


def _check_method_settings(config: dict) -> None:
    from wheelgp.evaluate import resolve_settings
    from wheelgp.search import DEFAULT_SETTINGS, METHODS

    for name, entry in config["search"]["methods"].items():
        algorithm = entry.get("algorithm", name)
        if algorithm not in METHODS:
            raise ConfigError(
                f"config: search.methods.{name}: unknown algorithm {algorithm!r}"
                f" (known: {', '.join(METHODS)})"
            )
        _unknown_settings(
            entry["settings"], DEFAULT_SETTINGS[algorithm], f"search.methods.{name}.settings"
        )
    every_setting = {k: v for s in DEFAULT_SETTINGS.values() for k, v in s.items()}
    _unknown_settings(config["search"]["defaults"], every_setting, "search.defaults")
    try:
        resolve_settings(config["evaluate"]["settings"])
    except ValueError as exc:
        # resolve_settings names nested keys relative to the settings block.
        message = (
            str(exc)
            .replace("evaluation settings: ", "")
            .replace("key '", "key 'evaluate.settings.")
        )
        raise ConfigError(f"config: {message}") from None


def method_settings(config: dict, name: str) -> tuple[str, dict]:
    """The library algorithm and its full settings for search entry ``name``."""
    from wheelgp.search import DEFAULT_SETTINGS

    entry = config["search"]["methods"][name]
    algorithm = entry.get("algorithm", name)
    defaults = DEFAULT_SETTINGS[algorithm]
    shared = {k: v for k, v in config["search"]["defaults"].items() if k in defaults}
    return algorithm, {**defaults, **shared, **entry["settings"]}


def load_config(path: str | Path) -> dict:
    """Read a study file as the pipeline does (an overlay over the default study), validated."""
    from wheelgp.study import DEFAULT_CONFIG, check_study, study_config

    config = study_config(SCHEMA_PATH.parents[2] / DEFAULT_CONFIG, [path])
    check_study(config)
    return validate_config(config)
