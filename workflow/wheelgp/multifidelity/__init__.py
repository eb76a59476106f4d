"""Multi-fidelity surrogates: low-fidelity (TerRA-like) runs inform the high-fidelity model.

* :mod:`.models`: the low-fidelity GP, AR1 (Kennedy & O'Hagan 2000, fitted
  recursively as in Le Gratiet 2013, analytic predictive variance) and NARGP
  (Perdikaris et al. 2017, seeded Monte Carlo over the low-fidelity posterior);
* :mod:`.pairing`: checks that two datasets are paired, the low-fidelity
  training runs, nested subsets of high-fidelity runs;
* :mod:`.study`: the curve of one pair (every model at every subset size and
  seed, scored per test run; the tree peers are the evaluation's tuned HGB);
* :mod:`.intervals`: the curve table with by-run bootstrap intervals;
* :mod:`.cost`: simulator seconds per run and the cost of each point.

The pairing checks import cheaply (config validation at Snakefile parse time
uses them); the rest loads scikit-learn and is imported on first use.
"""

from importlib import import_module

from wheelgp.multifidelity.pairing import PairingError, check_pair_config, check_paired_runs

_LAZY = {
    "AR1": "wheelgp.multifidelity.models",
    "NARGP": "wheelgp.multifidelity.models",
    "LowFidelityGP": "wheelgp.multifidelity.models",
    "Fidelity": "wheelgp.multifidelity.study",
    "MODELS": "wheelgp.multifidelity.study",
    "multifidelity_curve": "wheelgp.multifidelity.study",
    "choose_kernel_method": "wheelgp.multifidelity.study",
    "curve_table": "wheelgp.multifidelity.intervals",
    "point_costs": "wheelgp.multifidelity.cost",
    "seconds_per_run": "wheelgp.multifidelity.cost",
}

__all__ = ["PairingError", "check_pair_config", "check_paired_runs", *sorted(_LAZY)]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'wheelgp.multifidelity' has no attribute {name!r}")
