"""Packages for setuptools: fspgen's own, plus the top-level ``templates/`` mapped to ``fspgen.templates``.

Everything else about the project is in pyproject.toml. The templates live at the top of the repository, where a
reader finds the shape of every generated file in one place (``c/``, ``python/``, ``mcu/``); ``fspgen.resources``
finds them there in a checkout and inside the package in a wheel. Each template folder is a data package (its
files are package data), as setuptools expects of a folder that ships files.
"""

import os
from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent
TEMPLATE_PACKAGES = [".".join(("fspgen", "templates", *Path(folder).relative_to(HERE / "templates").parts))
                     for folder, _, _ in os.walk(HERE / "templates") if "__pycache__" not in folder]

setup(
    packages=find_packages(include=["fspgen", "fspgen.*"]) + TEMPLATE_PACKAGES,
    package_dir={"fspgen.templates": "templates"},
    package_data={name: ["*"] for name in TEMPLATE_PACKAGES},
)
