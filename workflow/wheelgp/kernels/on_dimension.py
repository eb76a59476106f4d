"""An sklearn kernel restricted to one input dimension.

scikit-learn's kernels always act on every column of ``X``; the
compositional search (Duvenaud et al. 2013) needs base kernels on a single
input dimension, e.g. ``RBF(d2)``. :class:`OnDimension` wraps any sklearn
kernel and evaluates it on column ``dim`` only, forwarding hyperparameters
(``kernel__length_scale`` ...) like sklearn's own ``Exponentiation`` wrapper,
so fitting, cloning, ``theta`` and bounds all work unchanged.
"""

from __future__ import annotations

import numpy as np
from sklearn.gaussian_process.kernels import Hyperparameter, Kernel


class OnDimension(Kernel):
    r"""The kernel ``kernel`` evaluated on input column ``dim`` only.

    .. math::
        k(x, x') = k_\text{inner}(x_d, x'_d)

    Parameters
    ----------
    kernel : Kernel
        The wrapped kernel; it sees inputs of shape (n_samples, 1).
    dim : int
        Zero-based column index of ``X``.
    """

    def __init__(self, kernel, dim):
        self.kernel = kernel
        self.dim = dim

    def get_params(self, deep=True):
        params = dict(kernel=self.kernel, dim=self.dim)
        if deep:
            deep_items = self.kernel.get_params().items()
            params.update(("kernel__" + k, val) for k, val in deep_items)
        return params

    @property
    def hyperparameters(self):
        return [
            Hyperparameter("kernel__" + h.name, h.value_type, h.bounds, h.n_elements, h.fixed)
            for h in self.kernel.hyperparameters
        ]

    @property
    def theta(self):
        return self.kernel.theta

    @theta.setter
    def theta(self, theta):
        self.kernel.theta = theta

    @property
    def bounds(self):
        return self.kernel.bounds

    def _column(self, X):
        X = np.asarray(X)
        if X.ndim != 2 or self.dim >= X.shape[1]:
            raise ValueError(
                f"OnDimension(dim={self.dim}) needs X with more than {self.dim} columns, "
                f"got shape {X.shape}"
            )
        return X[:, [self.dim]]

    def __call__(self, X, Y=None, eval_gradient=False):
        Xd = self._column(X)
        Yd = None if Y is None else self._column(Y)
        return self.kernel(Xd, Yd, eval_gradient=eval_gradient)

    def diag(self, X):
        return self.kernel.diag(self._column(X))

    def is_stationary(self):
        return self.kernel.is_stationary()

    @property
    def requires_vector_input(self):
        return True

    def __eq__(self, other):
        return type(self) is type(other) and self.dim == other.dim and self.kernel == other.kernel

    def __hash__(self):
        return hash((type(self).__name__, self.dim, repr(self.kernel)))

    def __repr__(self):
        return f"OnDimension({self.kernel!r}, dim={self.dim})"


class OnColumns(OnDimension):
    r"""The kernel ``kernel`` evaluated on the input columns ``columns`` only.

    .. math::
        k(x, x') = k_\text{inner}(x_C, x'_C), \qquad C = \text{columns}

    A multi-fidelity GP works on inputs augmented with the low-fidelity
    prediction, ``z = (x, f_low(x))``; a kernel found on ``x`` (isotropic or
    ARD over all of ``x``) is put back on the ``x`` columns of ``z`` with this
    wrapper. The fast likelihood of :mod:`wheelgp.gp` handles it like
    :class:`OnDimension` (``dim`` is the tuple of columns).

    Parameters
    ----------
    kernel : Kernel
        The wrapped kernel; it sees inputs of shape (n_samples, len(columns)).
    columns : sequence of int
        Zero-based column indices of ``X``, in the order the kernel sees them.
    """

    def __init__(self, kernel, columns):
        # stored as given: sklearn's clone checks that __init__ keeps its arguments
        self.kernel = kernel
        self.columns = columns
        if len(columns) == 0:
            raise ValueError("OnColumns needs at least one column")

    @property
    def dim(self):
        return tuple(int(c) for c in self.columns)

    def get_params(self, deep=True):
        params = dict(kernel=self.kernel, columns=self.columns)
        if deep:
            params.update(("kernel__" + k, v) for k, v in self.kernel.get_params().items())
        return params

    def _column(self, X):
        X = np.asarray(X)
        if X.ndim != 2 or max(self.dim) >= X.shape[1]:
            raise ValueError(
                f"OnColumns(columns={self.dim}) needs X with more than {max(self.dim)}"
                f" columns, got shape {X.shape}"
            )
        return X[:, list(self.dim)]

    def __repr__(self):
        return f"OnColumns({self.kernel!r}, columns={self.dim})"
