"""Packaging: the project's top-level folders installed as one import namespace, ``nao_workbench``.

The folders stay where the project card puts them (``sim/``, ``mapping/``, ``optim/``, ``export/``,
``workbench/``, ``assets/``); each becomes ``nao_workbench.<folder>`` in a wheel and in an editable
install, with every sub-package found by :func:`setuptools.find_packages` (none can be forgotten)
and the robot model as package data. Metadata lives in ``pyproject.toml``.
"""

from setuptools import find_packages, setup

NAMESPACE = "nao_workbench"
FOLDERS = ("sim", "mapping", "optim", "export", "workbench", "assets")

packages: list[str] = []  # NAMESPACE itself is an implicit namespace package: no folder of its own
package_dir: dict[str, str] = {}
for folder in FOLDERS:
    package_dir[f"{NAMESPACE}.{folder}"] = folder
    packages.append(f"{NAMESPACE}.{folder}")
    packages += [f"{NAMESPACE}.{folder}.{sub}" for sub in find_packages(folder)]

setup(
    packages=packages,
    package_dir=package_dir,
    package_data={f"{NAMESPACE}.assets": ["nao/*.xml", "nao/*.md", "nao/*.py"]},
)
