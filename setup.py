"""Packaging: the project's top-level folders installed as one import namespace, ``nao_workbench``.

The folders stay where the project card puts them (``sim/``, ``mapping/``, ``optim/``, ``export/``,
``workbench/``, ``assets/``); each becomes ``nao_workbench.<folder>`` in a wheel and in an editable
install, with every sub-package found by :func:`setuptools.find_packages` (none can be forgotten)
and the robot models (``assets/<robot>/``) as package data. Metadata lives in ``pyproject.toml``.
"""

from setuptools import find_namespace_packages, find_packages, setup

NAMESPACE = "nao_workbench"
FOLDERS = ("sim", "mapping", "optim", "export", "workbench", "assets")

packages: list[str] = []  # NAMESPACE itself is an implicit namespace package: no folder of its own
package_dir: dict[str, str] = {}
for folder in FOLDERS:
    package_dir[f"{NAMESPACE}.{folder}"] = folder
    packages.append(f"{NAMESPACE}.{folder}")
    # assets/ holds data folders (one per robot model), which are packages of data only
    find = find_namespace_packages if folder == "assets" else find_packages
    packages += [f"{NAMESPACE}.{folder}.{sub}" for sub in find(folder, exclude=["*__pycache__*"])]

# every robot model folder (assets/nao, assets/nao-h25, assets/booster-t1, ...; a folder name need not be an
# identifier) ships its MJCF and README, and the Booster models their meshes (meshes/*.STL) and LICENSE
robot_folders = sorted(p for p in packages if p.startswith(f"{NAMESPACE}.assets."))
setup(
    packages=packages,
    package_dir=package_dir,
    # the robot models' MJCF, README, meshes and licence; py.typed (PEP 561) in each code folder: the package is typed
    package_data={
        **{folder: ["*.xml", "*.md", "*.STL", "LICENSE"] for folder in robot_folders},
        **{f"{NAMESPACE}.{folder}": ["py.typed"] for folder in FOLDERS if folder != "assets"},
    },
)
