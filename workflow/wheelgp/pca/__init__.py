"""Stage 5, PCA fitted on the training runs only."""

from wheelgp.pca.fit import PCAModel, components_for_threshold, fit_pca

__all__ = ["PCAModel", "components_for_threshold", "fit_pca"]
