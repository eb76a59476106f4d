"""Logging for rule scripts: everything, warnings included, goes to the rule's log file."""

from __future__ import annotations

import logging


def log_to(path: str, name: str) -> logging.Logger:
    logging.basicConfig(
        filename=path, level=logging.INFO, format="%(asctime)s %(name)s %(message)s", force=True
    )
    logging.captureWarnings(True)
    return logging.getLogger(name)
