"""Tables a person reads, each written as Parquet + CSV + Markdown.

* :mod:`.evaluation`: per method the basic/found/final RMSE and MAE, and their
  training times in a table of their own (thesis Tables 3.3-3.8), the overall
  comparison with the peers (one per split repeat) and its mean and spread over
  the repeats;
* :mod:`.kernels`: the kernels found by every method with a one-line
  reading (Tables 3.9/3.10);
* :mod:`.benchmarks`: per-rule wall time and memory from Snakemake's
  ``benchmark:`` files;
* :func:`write_table_files`: the three-format writer.

Each name is imported on first use: a job that writes one table does not pay
for the others' imports.
"""

from importlib import import_module

_LAZY = {
    "benchmark_table": "wheelgp.tables.benchmarks",
    "read_benchmarks": "wheelgp.tables.benchmarks",
    "method_table": "wheelgp.tables.evaluation",
    "method_timings": "wheelgp.tables.evaluation",
    "overall_table": "wheelgp.tables.evaluation",
    "repeats_summary": "wheelgp.tables.evaluation",
    "interpret_kernel": "wheelgp.tables.kernels",
    "kernel_table": "wheelgp.tables.kernels",
    "write_table_files": "wheelgp.tables.writer",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'wheelgp.tables' has no attribute {name!r}")
