r"""Comparing kernel evaluations of principal components with the target (thesis §3.5.2, Alg. 2).

1. PCA of the standardised training inputs (the search's subsample); keep the
   leading components whose cumulative explained variance first reaches
   ``variance_threshold`` (thesis: 80 %); standardise each component's scores.
2. Map every kept component :math:`z_j` through each kernel function
   :math:`f_B(z) = k_B(z, 0)` of :mod:`wheelgp.kernels.functions` (the
   project's own functions, so DotProduct/Constant/White are not degenerate)
   and score :math:`\mathrm{RMSE}(f_B(z_j), \tilde y)` against the
   standardised target :math:`\tilde y`.
3. The best kernel per component; the chosen kernel is the sum over the
   distinct winners, each ``Constant × B`` on all inputs, plus White, fitted
   on the training rows.

``comparison``: the thesis compares :math:`f_B(z_j)` with the target as is
(``"raw"``). Then the RMSE mostly measures the offset and scale of
:math:`f_B` (an RBF profile has mean ≈ 0.7, the standardised target 0) and
the sign of the component, none of which a GP with an amplitude and
``normalize_y`` sees. With ``"affine"`` (our default) the RMSE is that of
the least-squares fit :math:`\tilde y \approx a + b f_B(z_j)`, i.e.
:math:`\sqrt{1 - \rho^2}` for the correlation ρ of :math:`f_B(z_j)` and
the target. A constant function (Constant, White) scores RMSE 1 under
``"affine"``: the "no structure" baseline every informative function beats.
"""

from __future__ import annotations

import numpy as np

from wheelgp.evaluate.metrics import rmse
from wheelgp.kernels.functions import kernel_function
from wheelgp.search.settings import COMMON_SETTINGS, THESIS_METHOD_BASES
from wheelgp.search.terms import summand, with_white

DEFAULTS = {
    **COMMON_SETTINGS,
    # the thesis methods' bases without Constant (THESIS_METHOD_BASES says why no Periodic)
    "base_kernels": [b for b in THESIS_METHOD_BASES if b != "Constant"],
    "variance_threshold": 0.8,
    "comparison": "affine",
}


def standardised_components(X, variance_threshold):
    """Standardised scores of the leading principal components of standardised X.

    Returns ``(Z, explained_ratio)`` with Z of shape (n, k), k the smallest number
    of components whose cumulative explained variance ratio is ≥ the threshold.
    """
    Xc = X - X.mean(axis=0)
    _, s, vt = np.linalg.svd(Xc, full_matrices=False)
    var = s**2
    ratio = var / var.sum() if var.sum() > 0 else np.ones_like(var) / len(var)
    k = int(np.searchsorted(np.cumsum(ratio), variance_threshold - 1e-12) + 1)
    k = min(k, len(ratio))
    # sign convention: largest loading positive, so components are reproducible
    signs = np.sign(vt[np.arange(len(vt)), np.argmax(np.abs(vt), axis=1)])
    vt = vt * signs[:, None]
    scores = Xc @ vt[:k].T
    sd = scores.std(axis=0)
    sd[sd == 0] = 1.0
    return scores / sd, ratio[:k]


def score_kernel_function(values, y_std, comparison="affine"):
    """RMSE between the transformed component and the standardised target.

    ``"affine"``: RMSE of the least-squares fit ``y_std ≈ a + b * values``;
    ``"raw"``: RMSE of ``values - y_std`` (the thesis's literal comparison).
    """
    v = np.asarray(values, dtype=float)
    if comparison == "affine":
        vc = v - v.mean()
        denom = float(vc @ vc)
        fit = y_std.mean() + (
            vc * (float(vc @ (y_std - y_std.mean())) / denom) if denom > 1e-24 else 0.0
        )
        return rmse(y_std, np.broadcast_to(fit, np.shape(y_std)))
    if comparison == "raw":
        return rmse(y_std, v)
    raise ValueError(
        f"search method 'pc_compare': setting 'comparison' must be 'affine' or 'raw', "
        f"got {comparison!r}"
    )


def run(data, settings, runner, random_state):
    Z, ratio = standardised_components(data.X, float(settings["variance_threshold"]))
    y_std = (data.y - data.y.mean()) / (data.y.std() or 1.0)
    winners = []
    for j in range(Z.shape[1]):
        scores = []
        for name in settings["base_kernels"]:
            rmse = score_kernel_function(
                kernel_function(name)(Z[:, j]), y_std, settings["comparison"]
            )
            scores.append(rmse)
            runner.record(
                {
                    "step": 0,
                    "expression": f"{name}(PC{j + 1})",
                    "status": "scored",
                    "pc": j + 1,
                    "pc_explained_variance": float(ratio[j]),
                    "kernel_function": name,
                    "pc_rmse": rmse,
                },
                log=False,
            )
        best = settings["base_kernels"][int(np.argmin(scores))]
        runner.log(f"[pc_compare] PC{j + 1} ({100 * ratio[j]:.1f} % var): best {best}")
        winners.append(best)
    distinct = list(dict.fromkeys(winners))
    expr = with_white([summand(b, None, data.n_features) for b in distinct if b != "White"])
    expr = expr.canonical()
    (res,) = runner.fit([expr], step=1)
    info = {
        "criterion": f"kernel-function RMSE per PC ({settings['comparison']})",
        "n_components": int(Z.shape[1]),
        "winners_per_component": winners,
    }
    if res.row["status"] == "ok":
        return res.row["candidate"], res.expr, info
    # A sum with a Periodic term over several inputs can be indefinite (ExpSineSquared uses the
    # Euclidean distance over all inputs); then each winner alone, in the order of the PCs won.
    for name in distinct:
        if name == "White":
            continue
        (res,) = runner.fit([with_white([summand(name)]).canonical()], step=2)
        if res.row["status"] == "ok":
            note = (
                f"the combined kernel failed to fit; {name} alone (won PC{winners.index(name) + 1})"
            )
            return res.row["candidate"], res.expr, {**info, "fallback": note}
    return None, None, {**info, "fallback": "the combined kernel and every winner alone failed"}
