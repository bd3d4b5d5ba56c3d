"""walkctl: an experiment runner for humanoid walking research (Faraji et al. 2014, Atlas v3)."""

from pathlib import Path

__version__ = "0.1.0"

#: Repository root when run from a checkout (urdf/ and experiments/ live there).
PACKAGE_ROOT = Path(__file__).resolve().parent
URDF_DIR = PACKAGE_ROOT.parent / "urdf"


class WalkctlError(Exception):
    """Base of every error walkctl reports to a user (printed without a traceback)."""
