"""Logging for rule scripts: everything, warnings included, goes to the rule's log file.

:func:`log_to` also decides how a script dies. An expected failure (a
:class:`~wheelgp.errors.WheelgpError`: bad input, a config key, too few runs)
reaches the terminal as its one-line message, without a Python traceback;
the traceback goes to the log. Any other exception is a bug: it is logged and
printed with its traceback as usual. It also takes the job's lock
(:mod:`wheelgp.joblock`): a job does not start while another live process writes its
outputs.
"""

from __future__ import annotations

import logging
import sys

from wheelgp.errors import WheelgpError
from wheelgp.joblock import job_lock


def one_line(error: BaseException) -> str:
    """The error's message on one line (line breaks folded into spaces)."""
    return " ".join(str(error).split()) or type(error).__name__


def _excepthook(log: logging.Logger):
    def hook(kind, error, traceback):
        if issubclass(kind, WheelgpError):
            log.error("%s", one_line(error), exc_info=(kind, error, traceback))
            sys.stderr.write(f"{one_line(error)}\n")
            sys.stderr.flush()
        else:
            log.error("unexpected error", exc_info=(kind, error, traceback))
            sys.__excepthook__(kind, error, traceback)

    return hook


def log_to(path: str, name: str) -> logging.Logger:
    """Send logging to ``path`` and report expected failures as one line (see module doc)."""
    logging.basicConfig(
        filename=path, level=logging.INFO, format="%(asctime)s %(name)s %(message)s", force=True
    )
    logging.captureWarnings(True)
    log = logging.getLogger(name)
    sys.excepthook = _excepthook(log)
    job_lock(path)  # one live writer of this job's outputs (wheelgp.joblock)
    return log


def notice(log: logging.Logger, message: str) -> None:
    """One line for the terminal as well as the log (e.g. runs quarantined)."""
    log.warning("%s", message)
    sys.stderr.write(f"{message}\n")
    sys.stderr.flush()
