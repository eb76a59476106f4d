"""Assemble a surrogate folder from a study's outputs (the surrogate rule's library half).

The evaluation jobs already hold every fitted model; each writes its deployable
posterior (:func:`~wheelgp.surrogate.posterior.write_posterior`: every method's
final GP, and the SE-ARD peer). :func:`choose_posterior` picks one on the
validation runs (never the test runs), :func:`build_surrogate` adds what turns
raw rows into model inputs (derive settings, features, PCA), the training
domain and provenance, and :func:`surrogate_card` writes the card the report
shows. Nothing is refitted.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import platform
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

import wheelgp
from wheelgp.contract import KINEMATIC_COLUMNS, RUN_ID, STEP
from wheelgp.evaluate.intervals import RunBootstrap, coverage_name
from wheelgp.evaluate.metrics import nlpd, rmse
from wheelgp.surrogate.model import FORMAT, Surrogate, SurrogateError
from wheelgp.surrogate.posterior import Posterior

__all__ = [
    "DOMAIN_MARGIN",
    "DOMAIN_QUANTILES",
    "build_surrogate",
    "choose_posterior",
    "reproduction",
    "surrogate_card",
    "training_domain",
]

#: Quantiles of every input kept in the training domain.
DOMAIN_QUANTILES = (0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99)
#: A row is in the domain when every input lies within the training range widened by
#: this fraction of it on each side.
DOMAIN_MARGIN = 0.05
#: The criteria the choice can use (``evaluate.settings.criterion``).
CRITERIA = {"validation_rmse": "rmse", "validation_nlpd": "nlpd"}


def choose_posterior(
    candidates: Mapping[str, tuple[dict, dict]],
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    criterion: str = "validation_rmse",
    model: str = "auto",
) -> tuple[str, pd.DataFrame]:
    """The candidate with the lowest validation ``criterion``, or the one ``model`` names.

    ``candidates`` maps a name (a method, or ``se_ard``) to its posterior's
    ``(meta, arrays)``; a failed fit (``status`` not ok) is listed, never chosen.
    Returns ``(name, table)``: one row per candidate with ``status``, ``kind``,
    ``kernel``, ``validation_rmse``, ``validation_nlpd`` and ``chosen``.
    """
    rows = []
    for name, (meta, arrays) in candidates.items():
        row = {"candidate": name, "status": meta.get("status", "ok")}
        if row["status"] == "ok":
            mean, std = Posterior(meta, arrays).predict(X_validation)
            row.update(
                kind=meta["kind"],
                kernel=meta["kernel_text"],
                validation_rmse=rmse(y_validation, mean),
                validation_nlpd=nlpd(y_validation, mean, std),
            )
        rows.append(row)
    table = pd.DataFrame(rows)
    for column in ("kind", "kernel", "validation_rmse", "validation_nlpd"):
        if column not in table:
            table[column] = np.nan
    ok = table["status"] == "ok"
    if model != "auto":
        if model not in set(table["candidate"]):
            known = ", ".join(["auto", *table["candidate"]])
            raise SurrogateError(f"config: surrogate.model: {model!r} is not one of {known}")
        if not ok[table["candidate"] == model].any():
            raise SurrogateError(f"surrogate: the {model} model's fit failed; nothing to deploy")
        chosen = model
    else:
        if not ok.any():
            raise SurrogateError("surrogate: every candidate's fit failed; nothing to deploy")
        scores = table.loc[ok, criterion]
        chosen = table.loc[scores.idxmin(), "candidate"]
    table["chosen"] = table["candidate"] == chosen
    return str(chosen), table


def training_domain(train: pd.DataFrame, columns: Sequence[str]) -> dict:
    """Per-input range and :data:`DOMAIN_QUANTILES` of the training rows."""
    X = train[list(columns)].to_numpy(dtype=float)
    return {
        "columns": list(columns),
        "min": X.min(axis=0).tolist(),
        "max": X.max(axis=0).tolist(),
        "quantile_levels": list(DOMAIN_QUANTILES),
        "quantiles": np.quantile(X, DOMAIN_QUANTILES, axis=0).tolist(),
        "margin": DOMAIN_MARGIN,
        "n_rows": int(len(X)),
    }


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def content_hash(obj) -> str:
    """sha256 of a JSON value (keys sorted) or of a DataFrame's contents."""
    digest = hashlib.sha256()
    if isinstance(obj, pd.DataFrame):
        digest.update(",".join(map(str, obj.columns)).encode())
        digest.update(pd.util.hash_pandas_object(obj, index=False).to_numpy().tobytes())
    else:
        digest.update(json.dumps(obj, sort_keys=True, default=str).encode())
    return digest.hexdigest()


def build_surrogate(
    *,
    name: str,
    posterior: tuple[dict, dict],
    train: pd.DataFrame,
    features: Sequence[str],
    target: str,
    derive_settings: Mapping,
    excluded: Sequence[str],
    pca: Mapping | None,
    model_inputs: Sequence[str],
    selection: pd.DataFrame,
    provenance: Mapping,
    raw_columns: Sequence[str] | None = None,
) -> Surrogate:
    """A :class:`Surrogate` from the chosen posterior and the study's input chain.

    ``train`` is the training split's table (ingest and derived columns), the
    source of the training domain and of the data hash; ``pca`` the PCA model's
    JSON where the GP inputs are principal components (``model_inputs`` then
    ``PC1 ...``); ``provenance`` adds the dataset, repeat, config hash and the
    simulator's cost to the library version, git commit and creation time.
    ``raw_columns``: the input columns a new row must hold (default: the
    contract's kinematic columns less the target and the leak columns).
    """
    meta, arrays = posterior
    settings = dict(derive_settings)
    needs_map = bool(settings.get("enabled")) and bool(
        settings.get("terrain") or settings.get("sinkage")
    )
    raw = (
        list(raw_columns)
        if raw_columns is not None
        else [c for c in KINEMATIC_COLUMNS if c not in set(excluded) and c != target]
    )
    record = {
        "format": FORMAT,
        "target": target,
        "inputs": {
            "raw_columns": raw,
            "needs_height_map": needs_map,
            "derive": {"settings": settings, "excluded": list(excluded)},
            "shear_memory": next(
                (c for c in features if c.startswith(("slip_relaxed", "slip_mobilised"))), None
            ),
            "features": list(features),
            "pca": dict(pca) if pca else None,
            "model_inputs": list(model_inputs),
        },
        "model": {
            "name": name,
            "kind": meta["kind"],
            "kernel": meta["kernel"],
            "kernel_text": meta["kernel_text"],
            "n_train": meta["n_train"],
            "inducing": meta.get("inducing"),
        },
        "posterior": {k: v for k, v in meta.items() if k != "status"},
        "domain": training_domain(train, features),
        "selection": json.loads(selection.to_json(orient="records")),
        "provenance": {
            "library_version": wheelgp.__version__,
            "git_commit": _git_commit(),
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "data_hash": content_hash(train),
            **provenance,
        },
    }
    return Surrogate(record, {f"posterior/{k}": v for k, v in arrays.items()})


def reproduction(surrogate: Surrogate, test: pd.DataFrame, predictions: pd.DataFrame) -> dict:
    """Largest relative deviation of the surrogate's predictions of the raw test rows
    from the pipeline's own (``predictions``: run_id, step, mean, std of the chosen model)."""
    ours = surrogate.predict(test)
    merged = ours.merge(
        predictions.assign(run_id=predictions[RUN_ID].astype(str)),
        on=[RUN_ID, STEP],
        suffixes=("", "_pipeline"),
        validate="one_to_one",
    )
    scale = float(np.sqrt(np.mean(merged["mean_pipeline"] ** 2))) or 1.0
    dm = np.abs(merged["mean"] - merged["mean_pipeline"]) / np.maximum(
        np.abs(merged["mean_pipeline"]), scale
    )
    ds = np.abs(merged["std"] - merged["std_pipeline"]) / merged["std_pipeline"]
    return {
        "rows": int(len(merged)),
        "max_relative_mean": float(dm.max()),
        "max_relative_std": float(ds.max()),
        "in_domain_fraction": float(ours["in_domain"].mean()),
    }


def test_summary(predictions: pd.DataFrame, n_resamples=2000, seed=0, level=0.95) -> dict:
    """Test metrics with by-run bootstrap intervals and the calibration of the chosen model."""
    boot = RunBootstrap(
        predictions["y"], predictions[RUN_ID].astype(str), n_resamples, seed, level
    ).add("model", predictions["mean"], predictions["std"])
    table = boot.intervals("model")
    calibration = [
        {"nominal": lvl, **table.set_index("metric").loc[coverage_name(lvl)].to_dict()}
        for lvl in boot.coverage_levels
    ]
    return {
        "n_runs": int(boot.n_runs),
        "n_rows": int(len(predictions)),
        "level": level,
        "metrics": json.loads(table.to_json(orient="records")),
        "calibration": json.loads(pd.DataFrame(calibration).to_json(orient="records")),
    }


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")


def surrogate_card(surrogate: Surrogate, folder: str) -> str:
    """The surrogate card (Markdown): inputs, domain, kernel, test accuracy, calibration, use."""
    meta = surrogate.meta
    model, test = meta["model"], meta.get("test", {})
    # what the split holds out and the intervals resample: runs, or a table's groups or rows
    unit = meta["provenance"].get("unit", "run")
    lines = [
        f"# Surrogate card: {meta['target']} of {meta['provenance'].get('dataset')}",
        "",
        f"**Model**: {model['name']} ({model['kind']} GP on {model['n_train']} training rows"
        + (f", {model['inducing']} inducing inputs" if model.get("inducing") else "")
        + f"), chosen on the validation {unit}s by {meta['provenance'].get('criterion')}.",
        "",
        f"**Kernel**: `{model['kernel_text']}`",
        "",
        f"**Raw inputs**: {', '.join(surrogate.raw_columns)}"
        + (" and the height map" if surrogate.needs_height_map else ""),
        "",
        f"**Model inputs**: {', '.join(surrogate.features)}"
        + (f" -> {', '.join(surrogate.model_inputs)} (PCA)" if surrogate.pca else ""),
        "",
        "## Use",
        "",
        "```python",
        "from wheelgp.surrogate import Surrogate",
        f'out = Surrogate.load("{folder}").predict(runs)  # run_id, step, mean, std, in_domain',
        "```",
        "",
        f"or `python -m wheelgp predict {folder} new_runs/ -o predictions.parquet`.",
        "",
        f"## Selection (validation {unit}s)",
        "",
    ]
    sel = pd.DataFrame(meta["selection"])
    lines.append(_markdown(sel))
    if test:
        lines += [
            "",
            f"## Test accuracy ({_count(test['n_runs'], f'test {unit}')}, {test['n_rows']} rows;"
            f" {100 * test['level']:.0f} % by-{unit} bootstrap intervals)",
            "",
            _markdown(pd.DataFrame(test["metrics"])[["metric", "value", "low", "high"]]),
            "",
            "## Calibration (coverage of central predictive intervals)",
            "",
            _markdown(pd.DataFrame(test["calibration"])[["nominal", "value", "low", "high"]]),
        ]
    rep = meta.get("reproduction")
    if rep:
        lines += [
            "",
            f"Reloaded from this folder, the surrogate reproduces the pipeline's test predictions"
            f" from the raw test rows: largest relative deviation {rep['max_relative_mean']:.1e}"
            f" (mean), {rep['max_relative_std']:.1e} (std); {100 * rep['in_domain_fraction']:.0f}"
            " % of the test rows lie in the training domain.",
        ]
    domain = meta["domain"]
    frame = pd.DataFrame(
        {
            "input": domain["columns"],
            "min": domain["min"],
            "q05": domain["quantiles"][1],
            "median": domain["quantiles"][3],
            "q95": domain["quantiles"][5],
            "max": domain["max"],
        }
    )
    lines += [
        "",
        f"## Training domain ({domain['n_rows']} rows; a row is in the domain when every input"
        f" lies within the range widened by {100 * domain['margin']:.0f} % of it)",
        "",
        _markdown(frame),
    ]
    cost = meta["provenance"].get("simulator_seconds_per_run")
    if cost:
        lines += ["", f"The simulator took {cost:.3g} CPU seconds per run (cost records)."]
    prov = meta["provenance"]
    lines += [
        "",
        f"Provenance: wheelgp {prov['library_version']}, commit {prov.get('git_commit')},"
        f" config {str(prov.get('config_hash'))[:12]}, data {prov['data_hash'][:12]},"
        f" created {prov['created']}.",
        "",
    ]
    return "\n".join(lines)


def _markdown(frame: pd.DataFrame) -> str:
    from wheelgp.io import markdown_table

    return markdown_table(frame)


def folder_path(path) -> str:
    return str(Path(path))
