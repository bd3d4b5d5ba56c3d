"""Import PyBullet without its "pybullet build time" line on stdout (it would corrupt the
summary JSON that ``walkctl run`` prints)."""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager


@contextmanager
def quiet_stdout():
    """Silence C-level stdout (file descriptor 1) inside the block."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


with quiet_stdout():
    import pybullet
