"""Split right after ingest, before any decision: 70/20/10 by run, seeded, optionally
repeated with derived seeds."""

from wheelgp.split.by_run import SPLITS, SplitError, repeat_seed, split_by_run, split_counts

__all__ = ["SPLITS", "SplitError", "repeat_seed", "split_by_run", "split_counts"]
