"""Kernel expressions (trees of base kernels with + and ×), the base-kernel registry,
and kernel functions.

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
from wheelgp.kernels.on_dimension import OnColumns, OnDimension
from wheelgp.kernels.registry import REGISTRY, BaseKernelSpec, get_spec, spec_of

__all__ = [
    "BASE_KERNELS",
    "REGISTRY",
    "BaseKernelSpec",
    "DEFAULT_BOUNDS",
    "Base",
    "KernelExpr",
    "OnColumns",
    "OnDimension",
    "Product",
    "Sum",
    "base_kernel_name",
    "get_spec",
    "parse_kernel",
    "spec_of",
]
