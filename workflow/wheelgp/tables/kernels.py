"""Kernels found by every method, with a one-line reading (thesis Tables 3.9/3.10).

The interpretation is generated from the expression tree, not written by
hand, so it stays true when a search finds something else: a sum reads as
"sum of A and B plus noise", a ``Constant`` factor is an amplitude (not
mentioned), a product of non-constant parts is an interaction ("A with B"), and a
base kernel on one input names that input's feature.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

#: What each base kernel contributes to the modelled function.
BASE_READINGS = {
    "RBF": "a smooth RBF trend",
    "Matern12": "a rough Matern-1/2 component",
    "Matern32": "a once-differentiable Matern-3/2 component",
    "Matern52": "a twice-differentiable Matern-5/2 component",
    "RationalQuadratic": "a multi-scale rational-quadratic component",
    "Periodic": "a periodic component",
    "DotProduct": "a linear term",
    "Constant": "a constant offset",
    "White": "noise",
}


def _as_expr(kernel):
    from wheelgp.kernels import KernelExpr

    if isinstance(kernel, KernelExpr):
        return kernel
    if isinstance(kernel, Mapping):
        return KernelExpr.from_json(kernel)
    return KernelExpr.from_sklearn(kernel)


def _feature(dim: int, feature_names: Sequence[str]) -> str:
    return feature_names[dim] if 0 <= dim < len(feature_names) else f"input d{dim}"


def _base_reading(base, feature_names: Sequence[str], n_relevant: int) -> str:
    text = BASE_READINGS[base.name]
    if base.name in ("Constant", "White"):
        return text
    if base.dim is not None:
        return f"{text} on {_feature(base.dim, feature_names)}"
    text = f"{text} on all inputs"
    length_scale = (base.params or {}).get("length_scale")
    if base.ard and length_scale is not None and np.ndim(length_scale) > 0:
        # inputs are standardised, so a short length scale means a relevant input
        order = np.argsort(np.asarray(length_scale, dtype=float), kind="stable")
        names = [_feature(int(i), feature_names) for i in order[:n_relevant]]
        text += f" (most relevant: {', '.join(names)})"
    return text


def _join(parts: list[str]) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _reading(expr, feature_names: Sequence[str], n_relevant: int) -> str:
    from wheelgp.kernels import Base, Product, Sum

    if isinstance(expr, Base):
        return _base_reading(expr, feature_names, n_relevant)
    if isinstance(expr, Product):
        factors = [f for f in expr.children if not (isinstance(f, Base) and f.name == "Constant")]
        if not factors:
            return BASE_READINGS["Constant"]
        parts = [_reading(f, feature_names, n_relevant) for f in factors]
        if len(parts) == 1:  # C x k: the constant is k's amplitude
            return parts[0]
        # "with", not "and": the product must stay one item inside a sum's list
        return "an interaction of " + " with ".join(parts)
    if isinstance(expr, Sum):
        is_noise = [isinstance(t, Base) and t.name == "White" for t in expr.children]
        parts = [
            _reading(t, feature_names, n_relevant)
            for t, noise in zip(expr.children, is_noise, strict=True)
            if not noise
        ]
        if not parts:
            return "noise only"
        text = parts[0] if len(parts) == 1 else f"sum of {_join(parts)}"
        return text + (" plus noise" if any(is_noise) else "")
    raise TypeError(f"not a kernel expression: {expr!r}")


def interpret_kernel(kernel, feature_names: Sequence[str] = (), n_relevant: int = 2) -> str:
    """One-line reading of a kernel expression.

    Parameters
    ----------
    kernel : KernelExpr, its JSON dict, or an sklearn kernel of the base set
    feature_names : sequence of str
        names of the input columns (dimension ``i`` is ``feature_names[i]``).
    n_relevant : int
        how many inputs an ARD kernel's reading names (shortest length scales).

    >>> expr = parse_kernel("RBF(d0) + DotProduct(d1) + White")
    >>> interpret_kernel(expr, ["velocity_x", "gravity_x"])
    'sum of a smooth RBF trend on velocity_x and a linear term on gravity_x plus noise'
    """
    return _reading(_as_expr(kernel), list(feature_names), n_relevant)


def kernel_table(
    kernels: Mapping[str, object],
    feature_names: Sequence[str],
    fallbacks: Mapping[str, str | None] | None = None,
    transforms: Mapping[str, Mapping] | None = None,
) -> pd.DataFrame:
    """The kernels found by each method of one dataset (Tables 3.9/3.10).

    Parameters
    ----------
    kernels : mapping method -> KernelExpr or its JSON dict (``kernel.json``)
    feature_names : the dataset's GP input columns
    fallbacks : mapping method -> why its search fell back (``info.json``'s
        ``fallback`` where ``fell_back``), or None where it chose normally

    Returns
    -------
    DataFrame with columns ``Method, Result, Interpretation, Hyperparameters,
    sklearn`` (the kernel as sklearn prints it, with the values found) and
    ``Fallback`` (empty unless the method chose nothing and the search fell
    back), one row per method in name order.
    """
    fallbacks = fallbacks or {}
    rows = []
    for method in sorted(kernels):
        expr = _as_expr(kernels[method])
        try:
            n_hyper = int(expr.n_hyperparameters)
        except ValueError:  # an unfitted (ard) kernel: count for these inputs
            n_hyper = int(expr.count_hyperparameters(len(feature_names)))
        rows.append(
            {
                "Method": method,
                "Result": str(expr),
                "Interpretation": interpret_kernel(expr, feature_names),
                "Hyperparameters": n_hyper,
                "sklearn": str(expr.to_sklearn(len(feature_names) or None)),
                "Fallback": fallbacks.get(method) or "",
            }
        )
        if transforms is not None:
            rows[-1]["Input transform"] = transform_label(transforms.get(method, {}))
    columns = ["Method", "Result", "Interpretation", "Hyperparameters", "sklearn", "Fallback"]
    if transforms is not None:
        columns.insert(4, "Input transform")
    return pd.DataFrame(rows, columns=columns)


def transform_label(info: Mapping) -> str:
    """A search's input transform in words, from its ``info.json``.

    ``standard``; or ``rank_gauss (auto: validation NLPD standard 2.27, rank_gauss 2.25)``
    where the setting was ``auto`` and its SE-ARD probes chose.
    """
    chosen = info.get("input_transform", "standard")
    probe = info.get("input_transform_probe")
    if not probe:
        return chosen
    scores = ", ".join(f"{t} {p.get('val_nlpd', float('nan')):.3g}" for t, p in probe.items())
    return f"{chosen} (auto: validation NLPD {scores})"
