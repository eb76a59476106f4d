"""Study configuration: schema validation with defaults and errors that name the key.

The schema (``workflow/schemas/config.schema.yaml``) fixes every key, its type
and its default with ``additionalProperties: false``, so a typo or a bad value
is an error that names the key rather than a silently ignored setting; that
includes every search method's settings and every evaluation setting. What a
schema cannot say (cross-key rules: split fractions summing to 1, paired
datasets, a method's algorithm defaulting to its name) is checked here, when
the config is read, before any job runs.

Objects marked ``x-merged-defaults`` (search and evaluation settings, derived
inputs) keep their ``default`` values as documentation: the library merges
them in layers (method defaults < ``search.defaults`` < the method's own;
``features.derived`` < a dataset's own), so they are not filled in here.
"""

from __future__ import annotations

import copy
import difflib
import functools
from pathlib import Path

import jsonschema
import yaml

from wheelgp.errors import WheelgpError

SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"
DATASET_SOURCES = ("simulate", "runs", "table")
#: Schema keyword of objects whose defaults the library merges (not filled in).
MERGED_DEFAULTS = "x-merged-defaults"


class ConfigError(WheelgpError):
    """A configuration problem, with the dotted key path in the message."""


def _is_integer(checker, instance) -> bool:
    # JSON Schema counts 2.0 as an integer; Python's range() and numpy do not.
    return isinstance(instance, int) and not isinstance(instance, bool)


def _with_defaults(validator_class):
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict) and not schema.get(MERGED_DEFAULTS):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = copy.deepcopy(subschema["default"])
        yield from validate_properties(validator, properties, instance, schema)

    type_checker = validator_class.TYPE_CHECKER.redefine("integer", _is_integer)
    return jsonschema.validators.extend(
        validator_class, {"properties": set_defaults}, type_checker=type_checker
    )


_Validator = _with_defaults(jsonschema.Draft202012Validator)


@functools.cache
def _schema(schema_path: str | Path = SCHEMA_PATH) -> dict:
    # libyaml's loader where PyYAML has it: the same document, read several times faster
    # (every Snakemake start, and every job of a cluster run, validates the config)
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    return yaml.load(Path(schema_path).read_text(), Loader=loader)


def load_schema() -> dict:
    """The study schema (a fresh copy)."""
    return copy.deepcopy(_schema())


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


def _describe(error: jsonschema.ValidationError, prefix: tuple = (), head: str = "config") -> str:
    path = [*prefix, *error.absolute_path]
    # a list item is named by its key and index: "tuning.noise_floor: item 1"
    items = []
    while path and isinstance(path[-1], int) and error.validator != "additionalProperties":
        items.insert(0, path.pop())
    where = _key(path) if head == "config" else f"'{_key(path)}'"
    if items:
        where += ": item " + ".".join(str(i) for i in items)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        unknown = sorted(set(error.instance) - set(allowed))
        keys = ", ".join(f"'{_key([*path, k])}'" for k in unknown)
        hint = f" (allowed here: {', '.join(allowed)})" if allowed else ""
        return f"{head}: unknown key {keys}{hint}"
    if error.validator == "oneOf" and error.absolute_path and error.absolute_path[0] == "datasets":
        given = [s for s in DATASET_SOURCES if s in error.instance]
        return (
            f"config: {where} must have exactly one of {', '.join(DATASET_SOURCES)}"
            f" (found: {', '.join(given) or 'none'})"
        )
    if error.validator == "propertyNames":
        return f"config: {where}: name {error.instance!r} must match {error.validator_value}"
    if error.validator == "enum" and len(error.validator_value) > 4:
        # jsonschema prints the whole list; name the key, the value and the choices
        choices = ", ".join(str(v) for v in error.validator_value)
        return f"{head}: {where}: {error.instance!r} is not one of: {choices}"
    return f"{head}: {where}: {error.message}"


def _first_error(errors) -> jsonschema.ValidationError:
    errors = sorted(errors, key=lambda e: list(e.absolute_path))
    unknown = [e for e in errors if e.validator == "additionalProperties"]
    if unknown:
        return unknown[0]
    # The deepest error is the most specific one (oneOf reports its branches too).
    return max(errors, key=lambda e: len(e.absolute_path))


def validate_config(config: dict, schema_path: str | Path = SCHEMA_PATH) -> dict:
    """Validate ``config`` in place, fill in defaults, and return it.

    Raises :class:`ConfigError` whose message names the offending key.
    """
    if not isinstance(config, dict):
        raise ConfigError(
            f"config: the study must be a mapping of keys, got {type(config).__name__}"
        )
    _name_algorithms(config)
    errors = list(_Validator(_schema(schema_path)).iter_errors(config))
    if errors:
        raise ConfigError(_describe(_first_error(errors)))
    _resolve_leak_columns(config)
    _check_split(config["split"])
    _check_datasets(config)
    _check_derived(config)
    _check_features(config)
    _check_method_settings(config)
    _check_multifidelity(config)
    _check_surrogate(config)
    return config


def _resolve_leak_columns(config: dict) -> None:
    """``features.leak_columns: null`` is every wheel output but the target of run datasets."""
    from wheelgp.ingest.sources import default_leak_columns

    if config["features"]["leak_columns"] is None:
        config["features"]["leak_columns"] = default_leak_columns(config["target"])


def _check_method_settings(config: dict) -> None:
    """Each method's layered settings (the ones its search job runs) pass its declaration."""
    for name in config["search"]["methods"]:
        algorithm, settings = method_settings(config, name)
        check_settings(
            _method_definitions()[algorithm], settings, f"config: search.methods.{name}.settings"
        )


def check_settings(definition: str, settings: dict, head: str) -> None:
    """Check ``settings`` against ``definitions/<definition>`` of the schema.

    The library's own settings resolvers use this, so a setting given through
    the Python API is checked by the same declaration as one in a study file.
    Raises :class:`ConfigError` ``"<head>: <key>: ..."`` naming the key.
    """
    schema = _schema()
    sub = {"definitions": schema["definitions"], "$ref": f"#/definitions/{definition}"}
    errors = list(_Validator(sub).iter_errors(settings))
    if errors:
        raise ConfigError(_describe(_first_error(errors), head=head))


def _name_algorithms(config: dict) -> None:
    """A method entry's ``algorithm`` defaults to its name (a default no schema can state)."""
    search = config.get("search")
    methods = search.get("methods") if isinstance(search, dict) else None
    if not isinstance(methods, dict):
        return
    for name, entry in methods.items():
        if entry is None:
            entry = methods[name] = {}
        if not isinstance(entry, dict):
            continue
        algorithm = entry.setdefault("algorithm", name)
        if algorithm not in _method_definitions():
            raise ConfigError(
                f"config: search.methods.{name}: unknown algorithm {algorithm!r}"
                f" (known: {', '.join(_method_definitions())})"
            )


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


def _check_surrogate(config: dict) -> None:
    model, methods = config["surrogate"]["model"], sorted(config["search"]["methods"])
    if model not in ("auto", "se_ard", *methods):
        raise ConfigError(
            f"config: surrogate.model: {model!r} is not auto, se_ard"
            f" or a search method ({', '.join(methods)})"
        )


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


def dataset_target(config: dict, name: str) -> str:
    """The target of dataset ``name``: a table's own, else the study's ``target``."""
    entry = config["datasets"][name]
    return entry["table"]["target"] if "table" in entry else config["target"]


def dataset_rows_per_run(config: dict, name: str) -> int | None:
    """The rows every run of dataset ``name`` must have (None: a table, whose runs vary)."""
    entry = config["datasets"][name]
    if "simulate" in entry:
        return entry["simulate"]["steps"]
    if "runs" in entry:
        return entry["runs"]["rows_per_run"]
    return None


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


def derivable_columns(settings: dict) -> list[str]:
    """Every column the derive stage can add to a run dataset with these (resolved) settings."""
    from wheelgp.features.derived import shear_memory_variants

    if not settings["enabled"]:
        return []
    names = ["slip", *shear_memory_variants(settings)] if settings["slip"] else []
    history = settings["history"]
    for column in history["columns"]:
        names += [f"{column}_lag{k}" for k in history["lags"]]
        names += [f"{column}_mean{k}" for k in history["windows"]]
    names += list(settings["terrain"])
    return names + (["sinkage"] if settings["sinkage"] else [])


def _check_features(config: dict) -> None:
    """``features.include``/``exclude`` name columns a run dataset can have.

    A run dataset's columns are the contract's kinematic columns plus the derived
    inputs its settings add, so both are known before ingest; a table's columns
    are its file's header, which ingest reads.
    """
    from wheelgp.contract import KINEMATIC_COLUMNS

    block = config["features"]
    for name, entry in config["datasets"].items():
        if "table" in entry:
            continue
        known = [*KINEMATIC_COLUMNS, *derivable_columns(dataset_derived_settings(config, name))]
        for key in ("include", "exclude"):
            unknown = [c for c in block[key] or [] if c not in known]
            if unknown:
                close = difflib.get_close_matches(unknown[0], known, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(
                    f"config: features.{key}: {unknown[0]!r} is not a column of dataset"
                    f" {name} (the run contract's or a derived input){hint}"
                )


@functools.cache
def _method_definitions() -> dict[str, str]:
    """Each search algorithm (``wheelgp.search.METHODS``) and the schema definition of its
    settings, from the ``search_method`` rules of the schema."""
    out = {}
    for rule in _schema()["definitions"]["search_method"]["allOf"]:
        condition = rule["if"]["properties"]["algorithm"]
        ref = rule["then"]["properties"]["settings"]["$ref"].rsplit("/", 1)[-1]
        out.update(dict.fromkeys(condition.get("enum", [condition.get("const")]), ref))
    return out


def method_defaults(algorithm: str) -> dict:
    """Every setting of search ``algorithm`` with its default, as the schema declares it
    (equal to ``wheelgp.search.DEFAULT_SETTINGS[algorithm]``; a test checks it). Read from
    the schema, the workflow plans its jobs without importing the numerical library."""
    declared = _schema()["definitions"][_method_definitions()[algorithm]]["properties"]
    return {key: copy.deepcopy(entry.get("default")) for key, entry in declared.items()}


def method_settings(config: dict, name: str) -> tuple[str, dict]:
    """The library algorithm and its full settings for search entry ``name``."""
    entry = config["search"]["methods"][name]
    algorithm = entry.get("algorithm", name)
    defaults = method_defaults(algorithm)
    shared = {k: v for k, v in config["search"]["defaults"].items() if k in defaults}
    return algorithm, {**defaults, **shared, **entry["settings"]}


class _StrictLoader(yaml.SafeLoader):
    """A YAML loader that rejects a key given twice in one mapping (YAML keeps the last)."""


def _strict_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if key in seen:
            raise ConfigError(
                f"config: {loader.name}: line {line}: key {key!r} is given twice"
                f" (first on line {seen[key]}; YAML would keep the last silently)"
            )
        seen[key] = line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _strict_mapping)


def read_config_file(path: str | Path) -> dict:
    """Read one study file strictly: valid YAML, a mapping, no key given twice.

    Raises :class:`ConfigError` naming the file (and the line of a repeated key).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config: {path}: cannot read the file ({exc})") from None
    loader = _StrictLoader(text)
    loader.name = str(path)
    try:
        data = loader.get_single_data()
    except yaml.YAMLError as exc:
        reason = " ".join(str(exc).split())
        raise ConfigError(f"config: {path}: not valid YAML ({reason})") from None
    finally:
        loader.dispose()
    if data is None:
        raise ConfigError(f"config: {path}: the file is empty (a study is a mapping of keys)")
    if not isinstance(data, dict):
        raise ConfigError(
            f"config: {path}: the file holds a {type(data).__name__}, not a mapping of keys"
        )
    return data


def check_config_files(paths) -> None:
    """Read every study file Snakemake merged (``workflow.configfiles``) strictly.

    Snakemake's own loader keeps the last of two equal keys; this catches them
    (and names the file of an empty or non-mapping study) before any job.
    """
    for path in paths:
        read_config_file(path)


def load_config(path: str | Path) -> dict:
    """Read a study file as the pipeline does (an overlay over the default study), validated."""
    from wheelgp.study import DEFAULT_CONFIG, check_study, study_config

    config = study_config(SCHEMA_PATH.parents[2] / DEFAULT_CONFIG, [path])
    check_study(config)
    return validate_config(config)
