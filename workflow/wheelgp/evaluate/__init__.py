"""Evaluation on the test set (docs/architecture.md section 4, thesis sections 3.7-3.8).

* :func:`evaluate_method`: basic / found / final GP models of one method;
* :func:`evaluate_peers`: gradient-boosted trees and ridge regression;
* :func:`learning_curve`: test score against training-set size;
* :mod:`.metrics`: RMSE, MAE, R^2, NLPD, 95 % coverage;
* :data:`DEFAULT_EVALUATION_SETTINGS` and :func:`resolve_settings`.

The test split enters only :func:`evaluate_method`, :func:`evaluate_peers`
and :func:`learning_curve`, after every model that is scored is fitted.

The settings import is cheap (config validation at Snakefile parse time
needs it); everything else loads scikit-learn and is imported on first use.
"""

from importlib import import_module

from wheelgp.evaluate.settings import DEFAULT_EVALUATION_SETTINGS, resolve_settings

_LAZY = {
    "GP_MODELS": "wheelgp.evaluate.evaluate",
    "evaluate_method": "wheelgp.evaluate.evaluate",
    "fit_models": "wheelgp.evaluate.evaluate",
    "final_model_spec": "wheelgp.evaluate.learning_curves",
    "learning_curve": "wheelgp.evaluate.learning_curves",
    "regression_metrics": "wheelgp.evaluate.metrics",
    "basic_kernel": "wheelgp.evaluate.models",
    "fit_gp": "wheelgp.gp.fit",
    "tune_final": "wheelgp.evaluate.models",
    "PEER_MODELS": "wheelgp.evaluate.peer_kinds",
    "evaluate_peers": "wheelgp.evaluate.peers",
}

__all__ = ["DEFAULT_EVALUATION_SETTINGS", "resolve_settings", *sorted(_LAZY)]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'wheelgp.evaluate' has no attribute {name!r}")
