"""Packages of the wheel: walkctl and its subpackages, and the repository's top-level ``urdf/``
and ``experiments/`` shipped inside it as ``walkctl/urdf`` and ``walkctl/experiments`` (found
with ``importlib.resources`` by walkctl/resources.py). Everything else is in pyproject.toml."""

from setuptools import find_packages, setup

DATA = {"walkctl.urdf": "urdf", "walkctl.experiments": "experiments"}

setup(
    packages=[*find_packages(include=["walkctl", "walkctl.*"]), *DATA],
    package_dir=DATA,
    package_data={"walkctl": ["py.typed"], "walkctl.urdf": ["*.urdf"], "walkctl.experiments": ["*.yaml"]},
    include_package_data=False,
)
