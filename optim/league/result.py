"""A league run's folder: ``result.json`` (settings, progress, verdicts) and ``result.npz`` (the traces), both atomic.

Written when the run starts, after every generation (the best so far) and at its end, each file through
:func:`sim.files.atomic.atomic_write_bytes`, so a killed run leaves its last generation's best, never a
half-written file. :func:`read_result` reads a folder back and rebuilds what the other commands need.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.mapping.booster import BoosterMotion
from nao_workbench.optim.league.episode import LeagueEpisodeCfg
from nao_workbench.optim.league.problem import LeagueProblemCfg
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.files.atomic import atomic_write_bytes
from nao_workbench.sim.files.bounded_npz import load_npz
from nao_workbench.sim.pd_replay import BOOSTER_NAMES, booster_layout, load_booster_model
from nao_workbench.sim.perturb import PerturbationConfig
from nao_workbench.sim.range_fitness import RangeCharge

__all__ = [
    "RESULT_FORMAT",
    "RESULT_VERSION",
    "RESULT_JSON",
    "RESULT_NPZ",
    "VERIFY_JSON",
    "write_result",
    "write_json",
    "read_meta",
    "read_result",
    "problem_cfg_from_dict",
    "problem_cfg_dict",
    "result_motion",
]

RESULT_FORMAT = "nao-workbench-league-result"
"""``format`` of ``result.json``."""
RESULT_VERSION = 1
"""Version of the folder's layout."""
RESULT_JSON = "result.json"
RESULT_NPZ = "result.npz"
VERIFY_JSON = "verify.json"
"""The proof on the real server (``league verify``), beside the result."""


def _json_bytes(data: dict[str, Any]) -> bytes:
    return (json.dumps(data, indent=1, allow_nan=False) + "\n").encode("utf-8")


def write_json(path: str | os.PathLike[str], data: dict[str, Any]) -> None:
    """Write ``data`` as JSON atomically (NaN is refused: write None)."""
    atomic_write_bytes(path, _json_bytes(data))


def write_result(folder: str | os.PathLike[str], meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Write a run's ``result.npz`` and then its ``result.json`` atomically (the JSON names what the npz holds)."""
    out = Path(folder)
    buf = io.BytesIO()
    np.savez(buf, **{k: np.asarray(v, dtype=float) for k, v in arrays.items()})  # type: ignore[arg-type]
    atomic_write_bytes(out / RESULT_NPZ, buf.getvalue())
    write_json(out / RESULT_JSON, {"format": RESULT_FORMAT, "version": RESULT_VERSION, **meta})


def read_meta(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """A run folder's ``result.json`` (the arrays not read); a missing, unreadable or foreign one is a
    :class:`WorkbenchError` saying which."""
    path = Path(folder)
    if not path.is_dir():
        raise WorkbenchError(f"{path}: no such result folder (a folder written by 'nao-workbench league optimize')")
    try:
        meta = json.loads((path / RESULT_JSON).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise WorkbenchError(f"{path}: no {RESULT_JSON}; not a league result folder") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise WorkbenchError(f"{path / RESULT_JSON}: cannot read it: {e}") from None
    if not isinstance(meta, dict) or meta.get("format") != RESULT_FORMAT:
        raise WorkbenchError(f"{path / RESULT_JSON}: not a league result (format must be {RESULT_FORMAT!r})")
    return meta


def read_result(folder: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A run folder's metadata and arrays; a missing or foreign folder is a :class:`WorkbenchError` saying which."""
    path = Path(folder)
    meta = read_meta(path)
    if meta.get("version") != RESULT_VERSION:
        raise WorkbenchError(
            f"{path / RESULT_JSON}: version {meta.get('version')!r}; this reader reads {RESULT_VERSION}"
        )
    if meta.get("robot") not in BOOSTER_NAMES:
        raise WorkbenchError(f"{path / RESULT_JSON}: robot {meta.get('robot')!r}; valid: {', '.join(BOOSTER_NAMES)}")
    try:
        data = (path / RESULT_NPZ).read_bytes()
    except OSError as e:
        raise WorkbenchError(f"{path / RESULT_NPZ}: cannot read it: {e}") from None
    arrays = load_npz(data, origin=str(path / RESULT_NPZ), error=WorkbenchError)
    n = len(booster_layout(load_booster_model(meta["robot"])).actuators)
    for key in ("commands", "captured", "torso", "episode"):
        if key not in arrays:
            raise WorkbenchError(f"{path / RESULT_NPZ}: no {key!r} array")
    T = arrays["captured"].shape[0]
    shapes = {"commands": (T, n), "captured": (T, n), "torso": (T, 2)}
    for key, shape in shapes.items():
        if arrays[key].shape != shape or not np.all(np.isfinite(arrays[key])):
            raise WorkbenchError(f"{path / RESULT_NPZ}: {key} has shape {arrays[key].shape}, expected finite {shape}")
    return meta, arrays


def problem_cfg_from_dict(d: dict[str, Any]) -> LeagueProblemCfg:
    """The :class:`optim.league.problem.LeagueProblemCfg` that ``asdict`` wrote."""
    d = dict(d)
    d["episode"] = LeagueEpisodeCfg(**d["episode"])
    d["perturbation"] = PerturbationConfig.from_dict(d["perturbation"])
    charge = d.get("range_charge")  # a result written before the charge ran without it
    d["range_charge"] = None if charge is None else RangeCharge(**charge)
    return LeagueProblemCfg(**d)


def problem_cfg_dict(cfg: LeagueProblemCfg) -> dict[str, Any]:
    """``cfg`` as JSON-serialisable dict (the inverse of :func:`problem_cfg_from_dict`)."""
    d = asdict(cfg)
    d["perturbation"] = cfg.perturbation.to_dict()
    return d


def result_motion(meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> BoosterMotion:
    """The captured motion the result was stabilised against (its angles and torso target)."""
    layout = booster_layout(load_booster_model(meta["robot"]))
    return BoosterMotion(
        robot=meta["robot"],
        angles=np.array(arrays["captured"]),
        actuators=layout.actuators,
        joints=layout.joints,
        fps=50.0,
        torso=np.array(arrays["torso"]),
        clip={},
        leg_misfit={},
        source=str(meta.get("source", "<result>")),
    )
