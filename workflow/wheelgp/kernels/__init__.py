"""Kernel expressions (trees of base kernels with + and ×) and kernel functions.

>>> from wheelgp.kernels import parse_kernel
>>> expr = parse_kernel("Constant * RBF(d0) + DotProduct(d1) + White")
>>> expr.to_sklearn()  # an sklearn kernel
"""

from wheelgp.kernels.expr import (
    BASE_KERNELS,
    DEFAULT_BOUNDS,
    Base,
    KernelExpr,
    Product,
    Sum,
    base_kernel_name,
    parse_kernel,
)
from wheelgp.kernels.on_dimension import OnDimension

__all__ = [
    "BASE_KERNELS",
    "DEFAULT_BOUNDS",
    "Base",
    "KernelExpr",
    "OnDimension",
    "Product",
    "Sum",
    "base_kernel_name",
    "parse_kernel",
]
