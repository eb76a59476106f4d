"""Principal components of the standardised features, fitted on the training set.

Fitting on the training runs only keeps the validation and test runs unseen:
their rows are transformed with the training mean, scale and axes. The
number of components kept is the smallest k whose cumulative explained
variance reaches the threshold (thesis section 3.5.2: 80 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


def components_for_threshold(explained_ratio: np.ndarray, threshold: float) -> int:
    """Smallest k with sum(explained_ratio[:k]) >= threshold."""
    cumulative = np.cumsum(explained_ratio)
    # A tolerance so that a threshold of exactly 1.0 is reachable despite rounding.
    return int(min(np.searchsorted(cumulative, threshold - 1e-12) + 1, len(explained_ratio)))


@dataclass
class PCAModel:
    """A fitted PCA: ``scores = ((X - mean) / scale - centre) @ components.T``.

    Plain arrays, so transforming a split needs neither sklearn nor a pickle.
    """

    features: list[str]
    mean: np.ndarray  # (d,) training mean of each feature
    scale: np.ndarray  # (d,) training standard deviation (1 where constant)
    centre: np.ndarray  # (d,) mean of the standardised training rows (~0)
    components: np.ndarray  # (d, d) principal axes, one per row
    explained_variance_: np.ndarray  # (d,)
    n_components: int

    @property
    def component_names(self) -> list[str]:
        return [f"PC{i + 1}" for i in range(len(self.components))]

    @property
    def explained_variance_ratio(self) -> np.ndarray:
        return self.explained_variance_ / self.explained_variance_.sum()

    def transform(self, frame: pd.DataFrame, keep: int | None = None) -> pd.DataFrame:
        """Principal-component scores of ``frame`` (the first ``keep``, default the threshold's)."""
        keep = self.n_components if keep is None else keep
        scores = self.transform_array(frame[self.features].to_numpy(dtype=np.float64), keep)
        return pd.DataFrame(scores, columns=self.component_names[:keep], index=frame.index)

    def transform_array(self, X: np.ndarray, keep: int | None = None) -> np.ndarray:
        """:meth:`transform` of rows ``X`` (n, d) in ``features`` order, as an array."""
        keep = self.n_components if keep is None else keep
        return ((X - self.mean) / self.scale - self.centre) @ self.components[:keep].T

    def explained_variance(self) -> pd.DataFrame:
        ratio = self.explained_variance_ratio
        return pd.DataFrame(
            {
                "component": self.component_names,
                "explained_variance": self.explained_variance_,
                "explained_variance_ratio": ratio,
                "cumulative_ratio": np.cumsum(ratio),
                "kept": np.arange(len(ratio)) < self.n_components,
            }
        )

    def loadings(self) -> pd.DataFrame:
        frame = pd.DataFrame(self.components, columns=self.features)
        frame.insert(0, "component", self.component_names)
        return frame

    def to_json(self) -> dict:
        """Everything needed to transform new rows: feature order, scaling, axes."""
        return {
            "features": list(self.features),
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
            "centre": self.centre.tolist(),
            "components": self.components.tolist(),
            "explained_variance": self.explained_variance_.tolist(),
            "n_components": self.n_components,
        }

    @classmethod
    def from_json(cls, data: dict) -> PCAModel:
        arrays = {k: np.asarray(data[k], dtype=np.float64) for k in ("mean", "scale", "centre")}
        return cls(
            features=list(data["features"]),
            components=np.asarray(data["components"], dtype=np.float64),
            explained_variance_=np.asarray(data["explained_variance"], dtype=np.float64),
            n_components=int(data["n_components"]),
            **arrays,
        )


def fit_pca(train: pd.DataFrame, features: list[str], threshold: float) -> PCAModel:
    """Standardise and fit a full PCA on the training rows.

    The arithmetic of scikit-learn's ``StandardScaler`` and ``PCA(svd_solver="full")``
    (LAPACK's SVD of the centred rows, the sign of each axis set by its largest
    entry as ``svd_flip`` sets it), in numpy and scipy alone: the job then does
    not pay scikit-learn's import, most of its cost.
    """
    from scipy import linalg

    X = train[features].to_numpy(dtype=np.float64)
    n = len(X)
    mean = X.sum(axis=0) / n
    deviation = X - mean
    variance = ((deviation**2).sum(axis=0) - deviation.sum(axis=0) ** 2 / n) / n
    eps = np.finfo(np.float64).eps
    constant = variance <= n * eps * variance + (n * mean * eps) ** 2
    scale = np.sqrt(variance)
    scale[constant] = 1.0
    Z = deviation / scale
    centre = Z.mean(axis=0)
    _, S, Vt = linalg.svd(Z - centre, full_matrices=False)
    signs = np.sign(Vt[np.arange(len(Vt)), np.argmax(np.abs(Vt), axis=1)])
    components = Vt * signs[:, None]
    explained_variance = S**2 / (n - 1)
    ratio = explained_variance / explained_variance.sum()
    return PCAModel(
        features=list(features),
        mean=mean,
        scale=scale,
        centre=centre,
        components=components,
        explained_variance_=explained_variance,
        n_components=components_for_threshold(ratio, threshold),
    )
