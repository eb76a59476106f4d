# The wheelgp library of this checkout (workflow/ beside this folder) comes first on sys.path
# and on the PYTHONPATH that every job inherits, whatever else is installed.

import os
import sys

LIBRARY_ROOT = os.path.realpath(os.path.join(workflow.basedir, "workflow"))
if sys.path[:1] != [LIBRARY_ROOT]:
    sys.path.insert(0, LIBRARY_ROOT)

from wheelgp.checkout import library_first
from wheelgp.errors import WheelgpError

try:
    library_first(LIBRARY_ROOT)
except WheelgpError as error:
    raise WorkflowError(str(error)) from None

from wheelgp.study import study_config


def overlay_study(base, overlays, overrides):
    """The study of the --configfile overlays over ``base`` (wheelgp.study), or one line."""
    try:
        return study_config(base, overlays, overrides)
    except WheelgpError as error:
        raise WorkflowError(str(error)) from None
