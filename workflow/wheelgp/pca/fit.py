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
from sklearn.decomposition import PCA
from sklearn.preprocessing import StandardScaler


def components_for_threshold(explained_ratio: np.ndarray, threshold: float) -> int:
    """Smallest k with sum(explained_ratio[:k]) >= threshold."""
    cumulative = np.cumsum(explained_ratio)
    # A tolerance so that a threshold of exactly 1.0 is reachable despite rounding.
    return int(min(np.searchsorted(cumulative, threshold - 1e-12) + 1, len(explained_ratio)))


@dataclass
class PCAModel:
    features: list[str]
    scaler: StandardScaler
    pca: PCA
    n_components: int

    @property
    def component_names(self) -> list[str]:
        return [f"PC{i + 1}" for i in range(self.pca.n_components_)]

    def transform(self, frame: pd.DataFrame, keep: int | None = None) -> pd.DataFrame:
        """Principal-component scores of ``frame`` (the first ``keep``, default the threshold's)."""
        keep = self.n_components if keep is None else keep
        scores = self.pca.transform(self.scaler.transform(frame[self.features].to_numpy()))
        return pd.DataFrame(
            scores[:, :keep], columns=self.component_names[:keep], index=frame.index
        )

    def explained_variance(self) -> pd.DataFrame:
        ratio = self.pca.explained_variance_ratio_
        return pd.DataFrame(
            {
                "component": self.component_names,
                "explained_variance": self.pca.explained_variance_,
                "explained_variance_ratio": ratio,
                "cumulative_ratio": np.cumsum(ratio),
                "kept": np.arange(len(ratio)) < self.n_components,
            }
        )

    def to_json(self) -> dict:
        """Everything needed to transform new rows: feature order, scaling, axes."""
        return {
            "features": list(self.features),
            "mean": self.scaler.mean_.tolist(),
            "scale": self.scaler.scale_.tolist(),
            "components": self.pca.components_.tolist(),
            "centre": self.pca.mean_.tolist(),
            "explained_variance": self.pca.explained_variance_.tolist(),
            "explained_variance_ratio": self.pca.explained_variance_ratio_.tolist(),
            "n_components": self.n_components,
        }

    @classmethod
    def from_json(cls, data: dict) -> PCAModel:
        scaler = StandardScaler()
        scaler.mean_ = np.asarray(data["mean"])
        scaler.scale_ = np.asarray(data["scale"])
        scaler.var_ = scaler.scale_**2
        scaler.n_features_in_ = len(data["features"])
        pca = PCA()
        pca.components_ = np.asarray(data["components"])
        pca.n_components_ = len(pca.components_)
        pca.mean_ = np.asarray(data["centre"])
        pca.explained_variance_ = np.asarray(data["explained_variance"])
        pca.explained_variance_ratio_ = np.asarray(data["explained_variance_ratio"])
        pca.whiten = False
        pca.n_features_in_ = len(data["features"])
        return cls(list(data["features"]), scaler, pca, int(data["n_components"]))

    def loadings(self) -> pd.DataFrame:
        frame = pd.DataFrame(self.pca.components_, columns=self.features)
        frame.insert(0, "component", self.component_names)
        return frame


def fit_pca(train: pd.DataFrame, features: list[str], threshold: float) -> PCAModel:
    """Standardise and fit a full PCA on the training rows."""
    X = train[features].to_numpy(dtype=np.float64)
    scaler = StandardScaler().fit(X)
    # svd_solver="full" is deterministic; the sign convention is sklearn's svd_flip.
    pca = PCA(svd_solver="full").fit(scaler.transform(X))
    return PCAModel(
        features, scaler, pca, components_for_threshold(pca.explained_variance_ratio_, threshold)
    )
