"""Studies: overlays merged over the default study, and each study's own folders.

``config/config.yaml`` is the default study. Every other study file is an
*overlay*: it holds only what differs, and :func:`merge_overlay` applies it over
the default (or over the study built so far, for several files) by these rules:

* a mapping is merged key by key, recursively (``search.defaults: {n_jobs: 2}``
  changes one setting and keeps the others);
* a key set to ``null`` is removed (``search.methods: {subset_bic: null}`` drops
  one method; JSON Merge Patch, RFC 7386);
* a list or a scalar replaces the value below it (``base_kernels: [RBF]``);
* ``datasets`` is replaced as a whole: an overlay that names datasets studies
  those and no others. The default study's ``multifidelity.pairs`` name its own
  datasets, so they go with them unless the overlay gives its own.

``study`` names the study's folders; an overlay that does not set it is named by
its file's stem (``config/mine.yaml`` -> ``mine``). Each study writes under

* ``results/<study>/``: ``<dataset>/``, ``tables/``, ``multifidelity/``, the
  report (``report.html``), ``logs/<rule>/...`` and ``benchmarks/<rule>/...``;
* ``data/simulated/<study>/<dataset>/``: its simulated runs,

so studies sit side by side and none replans another's outputs.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from wheelgp.config import ConfigError, check_config_files, check_data_sources, validate_config
from wheelgp.ingest.sources import check_sources

#: The default study's file and name.
DEFAULT_CONFIG = "config/config.yaml"
DEFAULT_STUDY = "default"
#: Keys that an overlay replaces as a whole instead of merging into them.
REPLACED = ("datasets",)
#: Folder names inside ``results/<study>/`` that a dataset may not take.
RESERVED_NAMES = ("tables", "multifidelity", "logs", "benchmarks")
STUDY_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


class StudyError(ConfigError):
    """A study file that cannot be read or merged, naming the file or key."""


def merge_patch(base: object, patch: object) -> object:
    """``patch`` over ``base`` (RFC 7386): mappings merge, ``None`` deletes, the rest replaces."""
    if not isinstance(patch, Mapping):
        return copy.deepcopy(patch)
    merged = copy.deepcopy(dict(base)) if isinstance(base, Mapping) else {}
    for key, value in patch.items():
        if value is None:
            merged.pop(key, None)
        else:
            merged[key] = merge_patch(merged.get(key), value)
    return merged


def merge_overlay(base: Mapping, overlay: Mapping) -> dict:
    """One study file ``overlay`` over ``base`` by the rules of this module's docstring."""
    patch = {k: v for k, v in overlay.items() if k not in REPLACED}
    merged = merge_patch(base, patch)
    for key in REPLACED:
        if key in overlay:
            merged[key] = copy.deepcopy(overlay[key])
            if overlay[key] is None:
                merged.pop(key)
    pairs_given = isinstance(overlay.get("multifidelity"), Mapping) and (
        "pairs" in overlay["multifidelity"]
    )
    if "datasets" in overlay and not pairs_given and isinstance(merged.get("multifidelity"), dict):
        merged["multifidelity"].pop("pairs", None)
    return merged


def read_study_file(path: str | Path) -> dict:
    """A study file's mapping, read strictly (:func:`wheelgp.config.read_config_file`)."""
    from wheelgp.config import read_config_file

    return read_config_file(path)


def study_config(
    base_path: str | Path,
    overlay_paths: Iterable[str | Path],
    overrides: Mapping | None = None,
) -> dict:
    """The study of ``overlay_paths`` (in order) over ``base_path``, then ``overrides``.

    ``overrides`` (Snakemake's ``--config key=value``) are merged last, key by key.
    The study is named by ``study`` if the overlays set it, else by the last file's stem.
    """
    base_path = Path(base_path)
    config = read_study_file(base_path)
    name = config.get("study", DEFAULT_STUDY)
    for path in overlay_paths:
        path = Path(path)
        overlay = read_study_file(path)
        if path.resolve() == base_path.resolve():
            continue
        config = merge_overlay(config, overlay)
        name = overlay.get("study", path.stem)
    config["study"] = name
    if overrides:
        config = merge_patch(config, dict(overrides))
    return config


def check_study(config: Mapping) -> None:
    """The study name is a folder name; no dataset takes a folder name of the study's own."""
    name = config.get("study", DEFAULT_STUDY)
    if not isinstance(name, str) or not STUDY_NAME.match(name):
        raise StudyError(
            f"config: study: {name!r} must be a folder name (letters, digits, '_', '-')"
        )
    for dataset in config.get("datasets") or {}:
        if dataset in RESERVED_NAMES:
            raise StudyError(
                f"config: datasets.{dataset}: the name is taken by results/{name}/{dataset}/"
                f" (reserved: {', '.join(RESERVED_NAMES)})"
            )


def check_before_jobs(config: dict, config_files: Iterable) -> tuple[list[str], dict]:
    """Everything the study (and a look at its raw folders) decides, before any job.

    The workflow's front (``workflow/rules/common.smk``) calls this on the merged study
    and the study files Snakemake read (``workflow.configfiles``). It validates ``config``
    in place and fills in defaults; the first problem raises a :class:`WheelgpError`
    whose message is one line naming the file, key, row or column. Returns the warning
    lines of legal but suspect inputs and, per run dataset, the entries the ingest job
    skips (:func:`wheelgp.ingest.sources.check_sources`).
    """
    check_config_files(config_files)
    check_study(config)
    validate_config(config)
    warnings, skipped = check_sources(config)
    check_data_sources(config)
    return warnings, skipped
