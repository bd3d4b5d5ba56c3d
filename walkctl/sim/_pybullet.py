"""Import and connect PyBullet without its "pybullet build time" banner (printed by the C
library on stderr at connect time), so that a run prints only progress and its summary."""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_libc = ctypes.CDLL(None)


@contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence C-level stdout and stderr (file descriptors 1 and 2) inside the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as devnull:
            for fd in saved:
                os.dup2(devnull.fileno(), fd)
            yield
    finally:
        _libc.fflush(None)  # drop what C stdio buffered while the descriptors were /dev/null
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)


with quiet_stdout():
    import pybullet

__all__ = ["pybullet", "quiet_stdout"]
