"""The house rules, read from the source: imports point one way and form no circle.

Layers, bottom to top: ``sim`` < ``mapping`` < ``optim`` < ``export`` < ``workbench``. A module may
import its own layer and the layers below it, never above; nothing imports ``workbench``; the model
generators under ``assets/`` may read ``sim``'s joint tables, nothing else in ``assets`` imports. Every
import counts, also one inside a function (a lazy import is still a dependency). ``sim``,
``mapping`` and ``optim`` import without viser.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NAMESPACE = "nao_workbench"
LAYERS = ("sim", "mapping", "optim", "export", "workbench")
FOLDERS = (*LAYERS, "assets")


def module_name(path: Path) -> str:
    rel = path.relative_to(REPO).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([NAMESPACE, *parts])


def modules() -> dict[str, Path]:
    out = {}
    for folder in FOLDERS:
        for p in sorted((REPO / folder).rglob("*.py")):
            if "__pycache__" not in p.parts:
                out[module_name(p)] = p
    return out


def imports_of(path: Path, name: str, known: set[str]) -> set[str]:
    """The project modules ``path`` imports (``from a import b`` counts ``a.b`` when that is a module)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod for a in node.names]
        else:
            continue
        for t in targets:
            if t.split(".")[0] in LAYERS:
                found.add("<top-level " + t + ">")  # an old-style import outside the namespace
            elif t.startswith(NAMESPACE + "."):
                found.add(t)
    return found


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports_of(path, name, known) for name, path in mods.items()}


def _is_generator(module: str) -> bool:
    """A model generator script (``assets/<robot>/make_*.py``): it may read the joint tables of ``sim``."""
    return module.startswith(f"{NAMESPACE}.assets.") and module.rsplit(".", 1)[-1].startswith("make_")


def layer(module: str) -> int | None:
    part = module.split(".")[1] if module.count(".") else ""
    return LAYERS.index(part) if part in LAYERS else None


def test_every_import_uses_the_namespace():
    bad = {m: sorted(t for t in ts if t.startswith("<top-level")) for m, ts in graph().items()}
    bad = {m: t for m, t in bad.items() if t}
    assert not bad, f"imports outside the {NAMESPACE} namespace: {bad}"


def test_imports_point_down_the_layers():
    wrong = []
    for mod, targets in graph().items():
        lm = layer(mod)
        for t in targets:
            lt = layer(t)
            if lm is not None and lt is not None and lt > lm:
                wrong.append(f"{mod} imports {t} ({LAYERS[lm]} must not depend on {LAYERS[lt]})")
            if lm is None and lt is not None and not (_is_generator(mod) and LAYERS[lt] == "sim"):
                wrong.append(f"{mod} (assets) imports {t}")
    assert not wrong, "\n".join(wrong)


def test_no_import_circle():
    g = {m: {t for t in ts if not t.startswith("<")} for m, ts in graph().items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in g:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in g.get(v, ()):
                circles.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in g:
        if v not in index:
            visit(v)
    assert not circles, f"import circles: {circles}"


def test_the_checker_sees_a_circle_and_an_upward_import(tmp_path):
    """The checks above can fail: an upward import and a two-module circle are caught."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("from nao_workbench.workbench.app import App\nfrom nao_workbench.sim import b\n")
    b.write_text("import nao_workbench.sim.a\n")
    known = {"nao_workbench.sim.a", "nao_workbench.sim.b"}
    ia = imports_of(a, "nao_workbench.sim.a", known)
    ib = imports_of(b, "nao_workbench.sim.b", known)
    assert "nao_workbench.workbench.app" in ia and layer("nao_workbench.workbench.app") > layer("nao_workbench.sim.a")
    assert "nao_workbench.sim.b" in ia and "nao_workbench.sim.a" in ib


def import_with_viser_blocked(names: list[str]) -> subprocess.CompletedProcess:
    """Import ``names`` in a fresh interpreter where importing viser fails; the run fails (naming each
    module that needed viser) unless all import and viser stays out of ``sys.modules``."""
    code = (
        "import importlib, sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'viser' or name.startswith('viser.'):\n"
        "            raise ImportError('viser is blocked')\n"
        "sys.meta_path.insert(0, Block())\n"
        "bad = []\n"
        f"for m in {names!r}:\n"
        "    try:\n"
        "        importlib.import_module(m)\n"
        "    except ImportError as e:\n"
        "        bad.append(f'{m}: {e}')\n"
        "assert not bad, bad\n"
        "assert not any(k == 'viser' or k.startswith('viser.') for k in sys.modules)\n"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("package", ["sim", "mapping", "optim", "export"])
def test_lower_packages_import_without_viser(package):
    r = import_with_viser_blocked([m for m in modules() if m.split(".")[1] == package])
    assert r.returncode == 0, r.stderr[-2000:]


def test_panels_do_not_import_the_command_line():
    """The web app's panels take what they share with the CLI from the layers below (issue 22:
    ``optim.request`` builds both), never from ``workbench.commands``."""
    wrong = [
        f"{m} imports {t}"
        for m, ts in graph().items()
        if m.startswith(f"{NAMESPACE}.workbench.panels")
        for t in ts
        if t.startswith(f"{NAMESPACE}.workbench.commands")
    ]
    assert not wrong, "\n".join(wrong)


PURE_WORKBENCH = ("track", "camera", "run_table", "verdict", "capture_phases", "workspace", "state", "cli")
"""The web app's pure parts (scene conversion, camera maths, results rows, verdict text, the capture's phases on the
timeline, the current motion's tracks, the shared state) and the command line: modules of ``workbench`` that must
import without viser."""


def _pure_workbench_modules() -> list[str]:
    """:data:`PURE_WORKBENCH`, and every command module whose source does not mention viser."""
    mods = modules()
    names = [f"{NAMESPACE}.workbench.{n}" for n in PURE_WORKBENCH]
    names += [
        m for m, p in mods.items() if m.startswith(f"{NAMESPACE}.workbench.commands") and "viser" not in p.read_text()
    ]
    assert set(names) <= set(mods), sorted(set(names) - set(mods))
    return sorted(names)


def test_pure_workbench_modules_import_without_viser():
    """The pure parts of the web app and the command line do not pull viser in (they are unit-tested without
    a server); the viser drawing (scene, player, panels) imports them, never the other way round."""
    names = _pure_workbench_modules()
    assert len(names) >= 15  # the scan finds the command modules too
    r = import_with_viser_blocked(names)
    assert r.returncode == 0, r.stderr[-2000:]
