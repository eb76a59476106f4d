"""The deployable surrogate: a folder with ``surrogate.json`` and ``arrays.npz``.

:class:`Surrogate` loads that folder (no pickle: JSON for structure, an NPZ read
with ``allow_pickle=False`` for arrays; docs/surrogate.md describes every field)
and predicts new runs from the raw rows of the ingest contract through the
pipeline's own chain: :func:`wheelgp.features.derived.derive_inputs` (slip, the
chosen shear-memory column, history, terrain), the selected features, the PCA
model where the study used one (:class:`wheelgp.pca.PCAModel`), and the GP's
input transform and posterior (:class:`wheelgp.surrogate.posterior.Posterior`).
:meth:`Surrogate.online` gives the same numbers one time step at a time.
"""

from __future__ import annotations

import copy
import json
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from wheelgp.contract import HEIGHT_MAP_LIST_COLUMN, HEIGHT_MAP_SIZE, RUN_ID, STEP
from wheelgp.errors import WheelgpError
from wheelgp.features.derived import derive_inputs, shear_memory_variants
from wheelgp.pca import PCAModel
from wheelgp.surrogate.posterior import Posterior

__all__ = ["FORMAT", "Surrogate", "SurrogateError"]

#: The surrogate folder's format; :meth:`Surrogate.load` refuses any other.
FORMAT = "wheelgp.surrogate/1"
META_FILE = "surrogate.json"
ARRAYS_FILE = "arrays.npz"


class SurrogateError(WheelgpError):
    """A surrogate that cannot be loaded or rows it cannot predict; one line naming the cause."""


def narrowed_derive_settings(settings: Mapping, features: Sequence[str]) -> tuple[dict, dict]:
    """Derive settings that compute only the shear-memory variant ``features`` use.

    The pipeline derives every alternative and the feature filter keeps one; a
    surrogate needs only that one. Returns ``(settings, renames)``: ``renames``
    maps the column the narrowed settings give that variant (``slip_relaxed``
    when it is the only one) to its name in ``features``. Falls back to the full
    settings when a history column names a variant.
    """
    settings = copy.deepcopy(dict(settings))
    if not settings.get("enabled", False):
        return settings, {}
    variants = shear_memory_variants(settings)
    if any(c in variants for c in settings["history"]["columns"]):
        return settings, {}
    used = [c for c in variants if c in features]
    if not used:
        settings["relaxation_length"] = None
        return settings, {}
    if len(used) > 1 or len(variants) == 1:
        return settings, {}
    variant = variants[used[0]]
    settings["relaxation_length"] = [variant["length"]]
    if variant["model"] == "relaxed":
        settings["shear_unloading"] = [variant["unloading"]]
        settings["mobilised_slip"] = False
        return settings, {"slip_relaxed": used[0]}
    settings["shear_unloading"] = [1]
    settings["mobilised_slip"] = True
    return settings, {}


class Surrogate:
    """A GP surrogate of one dataset's target, loaded from its folder.

    Use::

        surrogate = Surrogate.load("results/scm/surrogate")
        out = surrogate.predict(runs)   # DataFrame: run_id, step, mean, std, in_domain
    """

    def __init__(self, meta: Mapping, arrays: Mapping[str, np.ndarray], path=None):
        self.meta = dict(meta)
        self.path = path
        inputs = meta["inputs"]
        self.target = meta["target"]
        self.raw_columns: list[str] = list(inputs["raw_columns"])
        self.features: list[str] = list(inputs["features"])
        self.model_inputs: list[str] = list(inputs["model_inputs"])
        self.needs_height_map = bool(inputs["needs_height_map"])
        self.derive_settings = dict(inputs["derive"]["settings"])
        self.excluded = list(inputs["derive"]["excluded"])
        self._derive, self._renames = narrowed_derive_settings(self.derive_settings, self.features)
        self.pca = PCAModel.from_json(inputs["pca"]) if inputs.get("pca") else None
        prefix = "posterior/"
        self.posterior = Posterior(
            meta["posterior"],
            {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)},
        )
        domain = meta["domain"]
        self.domain_columns = list(domain["columns"])
        lo, hi = np.asarray(domain["min"], float), np.asarray(domain["max"], float)
        margin = float(domain["margin"]) * (hi - lo)
        self.domain_low, self.domain_high = lo - margin, hi + margin

    # ------------------------------------------------------------------ files
    @classmethod
    def load(cls, path) -> Surrogate:
        """Load a surrogate folder (``surrogate.json`` + ``arrays.npz``); checks the format."""
        path = Path(path)
        meta_path = path / META_FILE if path.is_dir() else path
        folder = meta_path.parent
        try:
            meta = json.loads(meta_path.read_text())
        except FileNotFoundError:
            raise SurrogateError(f"surrogate: {meta_path}: no such file") from None
        except (OSError, ValueError) as exc:
            raise SurrogateError(f"surrogate: {meta_path}: cannot read ({exc})") from None
        found = meta.get("format") if isinstance(meta, dict) else None
        if found != FORMAT:
            raise SurrogateError(
                f"surrogate: {meta_path}: format {found!r}, this library reads {FORMAT!r}"
                " (rebuild the surrogate with this version)"
            )
        arrays_path = folder / meta.get("arrays", ARRAYS_FILE)
        try:
            with np.load(arrays_path, allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
        except FileNotFoundError:
            raise SurrogateError(f"surrogate: {arrays_path}: no such file") from None
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise SurrogateError(f"surrogate: {arrays_path}: cannot read ({exc})") from None
        try:
            return cls(meta, arrays, folder)
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, SurrogateError):
                raise
            raise SurrogateError(f"surrogate: {meta_path}: malformed ({exc!r})") from None

    def save(self, path) -> None:
        """Write the folder (atomically, file by file)."""
        write_surrogate(path, self.meta, self._arrays())

    def _arrays(self) -> dict[str, np.ndarray]:
        return {f"posterior/{k}": v for k, v in self.posterior.arrays.items()}

    # ------------------------------------------------------------------ the chain
    def _check_rows(self, runs: pd.DataFrame) -> None:
        missing = [c for c in self.raw_columns if c not in runs.columns]
        if missing:
            raise SurrogateError(f"predict: column {missing[0]}: missing")
        for column in self.raw_columns:
            values = runs[column]
            if not pd.api.types.is_numeric_dtype(values):
                raise SurrogateError(f"predict: column {column}: not numeric")
            bad = np.flatnonzero(~np.isfinite(values.to_numpy(dtype=float)))
            if bad.size:
                raise SurrogateError(
                    f"predict: row {int(bad[0]) + 1} column {column}: NaN or infinite"
                )

    def derived_frame(self, runs: pd.DataFrame, height_maps=None) -> pd.DataFrame:
        """The rows with the derived inputs, sorted by (run_id, step), as the pipeline's
        derive table (only the columns the surrogate needs)."""
        self._check_rows(runs)
        table = runs[[c for c in runs.columns if c in (RUN_ID, STEP, *self.raw_columns)]].copy()
        if RUN_ID not in table:
            table.insert(0, RUN_ID, "run")
        table[RUN_ID] = table[RUN_ID].astype(str)
        if STEP not in table:
            table.insert(1, STEP, table.groupby(RUN_ID, sort=False).cumcount().astype(np.int32))
        table["_order"] = np.arange(len(table))
        batches = None
        if self.needs_height_map:
            if height_maps is None:
                raise SurrogateError(
                    "predict: the surrogate's inputs need the height map"
                    f" (column {HEIGHT_MAP_LIST_COLUMN} or hm_0000 ... hm_4095)"
                )
            maps = np.asarray(height_maps, dtype=np.float32).reshape(len(table), HEIGHT_MAP_SIZE)
            batches = [(table[RUN_ID].to_numpy(), table[STEP].to_numpy(), maps)]
        derived, _ = derive_inputs(table, batches, self._derive, self.excluded)
        return derived.rename(columns=self._renames)

    def model_matrix(self, derived: pd.DataFrame) -> np.ndarray:
        """The GP's input rows: the selected features, through the PCA where one was used."""
        if self.pca is not None:
            return self.pca.transform(derived).to_numpy(dtype=float)
        return derived[self.features].to_numpy(dtype=float)

    def in_domain(self, derived: pd.DataFrame) -> np.ndarray:
        """Whether every input of each row lies in the training domain (range + margin)."""
        X = derived[self.domain_columns].to_numpy(dtype=float)
        return np.all((X >= self.domain_low) & (X <= self.domain_high), axis=1)

    def predict(
        self, runs: pd.DataFrame, return_std: bool = True, height_maps=None
    ) -> pd.DataFrame:
        """Per-step predictions of raw run rows (the ingest contract's columns).

        ``runs`` holds the columns in ``raw_columns`` (other contract columns are
        ignored), optionally ``run_id`` (several runs) and ``step`` (the row order
        within a run otherwise); ``height_maps`` (rows, 4096) only where
        ``needs_height_map``. Returns a DataFrame in the rows' own order:
        ``run_id, step, mean`` (and ``std``, the predictive standard deviation with
        the observation noise, as the evaluation scores it) and ``in_domain``.
        """
        derived = self.derived_frame(runs, height_maps)
        X = self.model_matrix(derived)
        out = derived[[RUN_ID, STEP, "_order"]].copy()
        prediction = self.posterior.predict(X, return_std=return_std)
        if return_std:
            out["mean"], out["std"] = prediction
        else:
            out["mean"] = prediction
        out["in_domain"] = self.in_domain(derived)
        out = out.sort_values("_order").drop(columns="_order").reset_index(drop=True)
        return out

    def online(self):
        """A stepper for one run: ``stepper.step(state) -> (mean, std)`` per time step
        (:class:`wheelgp.surrogate.online.OnlineStepper`)."""
        from wheelgp.surrogate.online import OnlineStepper

        return OnlineStepper(self)

    def describe(self) -> str:
        """One paragraph: target, model, inputs."""
        model = self.meta["model"]
        return (
            f"{self.target} surrogate of {self.meta['provenance'].get('dataset')}: "
            f"{model['name']} ({self.posterior.kind}, {model['kernel_text']}), "
            f"inputs {', '.join(self.features)}"
        )


def write_surrogate(path, meta: Mapping, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``surrogate.json`` and ``arrays.npz`` into folder ``path`` (atomic per file)."""
    from wheelgp.io import atomic_path, write_json

    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / ARRAYS_FILE) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **{k: np.asarray(v, dtype=float) for k, v in arrays.items()})
    write_json(dict(meta, arrays=ARRAYS_FILE), folder / META_FILE)
