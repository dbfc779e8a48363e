"""Experiment grids: a TOML spec of motions x bases x N x algorithms x seeds, validated before
anything runs and expanded into one :class:`GridTask` per run.

Spec (every key is checked; see ``examples/grid-small.toml``)::

    name = "small"                  # optional, default: the file's stem
    bases = ["sigmoid", "polynomial"]
    num_params = [5, 8]             # N values
    algorithms = ["cmaes", "xnes", "pso"]
    seeds = [1, 2, 3]
    popsize = 50                    # optional (default 50)
    sigma0 = 0.06                   # optional (default 0.06)

    [budget]                        # exactly one of:
    evals = 3000                    #   evaluations per run
    # sim_time = 18000.0            #   simulated seconds per run (paper: 5 h)

    [options.xnes]                  # optional algorithm options
    adaptation_sampling = true

    [robust]                        # optional: optimise the mean over K perturbed replays
    replays = 8
    seed = 0
    resample = false                # true: K fresh perturbations every generation (noisy)
    [robust.perturbation]           # optional ranges (sim.perturb.PerturbationConfig)
    push_force = 4.0

    methods = ["ours", "paper"]     # optional named settings (optim.methods); default ["ours"], as everywhere
    robots = ["simspark", "nao-h25"]  # optional robot profiles (sim.robots), a grid dimension; default ["simspark"];
                                    # ROBOT:VARIANT for a servo variant ("nao-h25:hulks", "nao-h25:my-robot.toml");
                                    # "booster-t1", "booster-k1": league runs (optim.experiments.league_grid; bases,
                                    # N, algorithms, seeds, popsize, sigma0 and budget.evals apply, methods, robust
                                    # and all_servo_variants are the Nao's)
    all_servo_variants = true       # optional: every candidate on every servo variant (RunConfig.all_servo_variants);
                                    # [false, true] makes it a grid dimension; default false
    models = [["polynomial", 5], ["sigmoid", 8]]   # optional instead of bases x num_params: (basis, N) pairs

    [[motions]]                     # one table per motion
    path = "captures/kick.bvh"      # relative to the spec file
    name = "kick"                   # optional, default: the file's stem
    start = 1.0                     # optional segment, s
    end = 3.0
    evals = 2935                    # optional: this motion's own evaluation budget (the paper's per motion)
    joint_map = "rig.toml"          # optional: joint-map TOML for a BVH rig not matched by name (relative to the spec)

Errors name the file and the field: ``grid.toml: motions[1].path: no such file 'x.bvh'``.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, cast

from nao_workbench.optim.basis import BASIS_KINDS, BasisKind, BasisSpec
from nao_workbench.optim.experiments.robust_problem import RobustSpec
from nao_workbench.optim.methods import DEFAULT_METHOD, METHOD_NAMES, Method, get_method
from nao_workbench.optim.optimizers import OPTIMIZER_NAMES, OptimizerName, options_class
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.settings import RUN_SETTINGS
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.files.limits import MAX_TOML_BYTES, MAX_TOML_DEPTH, read_bounded
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.pd_replay import BOOSTER_NAMES
from nao_workbench.sim.perturb import PerturbationConfig
from nao_workbench.sim.robots import DEFAULT_ROBOT

__all__ = [
    "GridSpecError",
    "MotionEntry",
    "GridSpec",
    "GridTask",
    "load_grid",
    "parse_grid",
    "expand_grid",
    "load_motions",
    "file_digest",
]


class GridSpecError(WorkbenchError):
    """A grid spec is invalid; the message names the file and the field."""


@dataclass(frozen=True)
class MotionEntry:
    """One motion of the grid: a capture or project motion, an optional segment (s), a name."""

    path: Path
    name: str
    start: float | None = None
    end: float | None = None
    evals: int | None = None
    """This motion's evaluation budget (None: the grid's [budget])."""
    joint_map: Path | None = None
    """A joint-map TOML for a BVH rig the reader does not match by name (:func:`mapping.rigs.read_joint_map`)."""


@dataclass(frozen=True)
class GridSpec:
    """A validated grid (see the module docstring for the TOML keys)."""

    name: str
    source: str
    motions: tuple[MotionEntry, ...]
    bases: tuple[str, ...]
    num_params: tuple[int, ...]
    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    popsize: int
    sigma0: float
    budget_evals: int | None
    budget_sim_time: float | None
    options: dict[str, dict[str, Any]]
    robust: RobustSpec | None
    methods: tuple[str, ...] = (DEFAULT_METHOD,)
    pairs: tuple[tuple[str, int], ...] | None = None
    """(basis, N) pairs from ``models`` (None: every basis with every N)."""
    robots: tuple[str, ...] = (DEFAULT_ROBOT,)
    """Robot profiles every run is repeated on (each motion mapped to each robot); ``NAME:VARIANT`` for a servo variant;
    a league robot (``booster-t1``, ``booster-k1``) runs ``league optimize``'s search instead
    (:mod:`optim.experiments.league_grid`)."""
    all_servo_variants: tuple[bool, ...] = (False,)
    """``RunConfig.all_servo_variants`` of the runs (both values: a grid dimension)."""

    @property
    def nao_robots(self) -> tuple[str, ...]:
        """The Nao profiles of :attr:`robots` (their runs go to the run store)."""
        return tuple(r for r in self.robots if r not in BOOSTER_NAMES)

    @property
    def league_robots(self) -> tuple[str, ...]:
        """The league robots of :attr:`robots` (their runs are league run folders in the store's ``league/``)."""
        return tuple(r for r in self.robots if r in BOOSTER_NAMES)

    @property
    def models(self) -> tuple[tuple[str, int], ...]:
        """The (basis, N) cells of the grid."""
        return self.pairs if self.pairs is not None else tuple((b, n) for b in self.bases for n in self.num_params)

    @property
    def size(self) -> int:
        """Number of runs (a league robot's: one per motion, model, algorithm and seed)."""
        per_robot = len(self.motions) * len(self.models) * len(self.algorithms) * len(self.seeds)
        nao = per_robot * len(self.methods) * len(self.nao_robots) * len(self.all_servo_variants)
        return nao + per_robot * len(self.league_robots)


@dataclass(frozen=True, eq=False)
class GridTask:
    """One run of a grid: its key, the loaded motion, the run settings and the robust settings."""

    key: str
    grid: str
    motion_label: str
    motion: Motion
    config: RunConfig
    robust: RobustSpec | None


_TOP = {
    "name",
    "motions",
    "bases",
    "num_params",
    "algorithms",
    "seeds",
    "popsize",
    "sigma0",
    "budget",
    "options",
    "robust",
    "methods",
    "models",
    "robots",
    "all_servo_variants",
}
_MOTION = {"path", "name", "start", "end", "evals", "joint_map"}
_BUDGET = {"evals", "sim_time"}
_ROBUST = {"replays", "seed", "perturbation", "resample"}
_PERTURB = set(PerturbationConfig.__dataclass_fields__)


class _Errors:
    def __init__(self, file: str) -> None:
        self.file = file
        self.items: list[str] = []

    def add(self, field: str, message: str) -> None:
        self.items.append(f"{self.file}: {field}: {message}")

    def raise_any(self) -> None:
        if self.items:
            raise GridSpecError(
                "\n".join(self.items)
                if len(self.items) == 1
                else f"{len(self.items)} errors in the grid spec:\n  " + "\n  ".join(self.items)
            )


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


_LIST_SETTING = {"num_params": "num_params", "seeds": "seed"}
"""The run setting that checks each element of a list of numbers."""


def _setting(err: _Errors, field: str, name: str, value: Any) -> Any:
    """``value`` checked against run setting ``name`` (:data:`RUN_SETTINGS`); a problem is recorded under ``field``."""
    problem = RUN_SETTINGS[name].problem(value)
    if problem is not None:
        err.add(field, problem)
        return None
    return value


def _unknown(err: _Errors, where: str, table: dict, valid: set[str]) -> None:
    for k in sorted(set(table) - valid):
        err.add(f"{where}{k}" if where else k, f"unknown key; valid keys: {', '.join(sorted(valid))}")


def _list(err: _Errors, doc: dict, key: str, kind: str, choices: tuple[str, ...] | None = None) -> list:
    if key not in doc:
        err.add(key, "missing (give a non-empty list)")
        return []
    v = doc[key]
    if not isinstance(v, list):
        err.add(key, f"must be a list, got {type(v).__name__}")
        return []
    if not v:
        err.add(key, "is empty; give at least one value")
        return []
    out = []
    for i, x in enumerate(v):
        f = f"{key}[{i}]"
        if kind == "str":
            if not isinstance(x, str):
                err.add(f, f"must be text, got {x!r}")
            elif choices and x not in choices:
                err.add(f, f"{x!r} is unknown; valid: {', '.join(choices)}")
            else:
                out.append(x)
        elif (problem := RUN_SETTINGS[_LIST_SETTING[key]].problem(x)) is not None:
            err.add(f, problem)
        else:
            out.append(x)
    if len(set(out)) != len(out):
        err.add(key, f"has repeated values {sorted({x for x in out if out.count(x) > 1})}")
    return out


def parse_grid(doc: dict[str, Any], *, file: str = "grid.toml", base_dir: Path | None = None) -> GridSpec:
    """Validate a parsed TOML document; every problem is reported, each naming its field."""
    err = _Errors(file)
    base_dir = base_dir or Path.cwd()
    _unknown(err, "", doc, _TOP)
    name = doc.get("name", Path(file).stem)
    if not isinstance(name, str) or not name:
        err.add("name", f"must be non-empty text, got {name!r}")
    motions: list[MotionEntry] = []
    raw = doc.get("motions")
    if raw is None:
        err.add("motions", "missing (give one [[motions]] table per motion)")
    elif not isinstance(raw, list) or not all(isinstance(m, dict) for m in raw):
        err.add("motions", "must be an array of tables ([[motions]])")
    elif not raw:
        err.add("motions", "is empty; give at least one [[motions]] table")
    else:
        for i, m in enumerate(raw):
            f = f"motions[{i}]"
            _unknown(err, f + ".", m, _MOTION)
            p = m.get("path")
            if not isinstance(p, str) or not p:
                err.add(
                    f + ".path", "missing (the capture or motion file)" if p is None else f"must be text, got {p!r}"
                )
                continue
            path = Path(p) if Path(p).is_absolute() else base_dir / p
            if not path.is_file():
                err.add(f + ".path", f"no such file {p!r}")
                continue
            seg: dict[str, float | None] = {}
            for k in ("start", "end"):
                v = m.get(k)
                if v is not None and (not _is_num(v) or v < 0):
                    err.add(f"{f}.{k}", f"must be a time >= 0 s, got {v!r}")
                else:
                    seg[k] = None if v is None else float(v)
            start, end = seg.get("start"), seg.get("end")
            if start is not None and end is not None and end <= start:
                err.add(f + ".end", f"must be after start ({start} s), got {end}")
            mname = m.get("name", path.stem)
            if not isinstance(mname, str) or not mname:
                err.add(f + ".name", f"must be non-empty text, got {mname!r}")
                continue
            mevals = m.get("evals")
            if mevals is not None:
                mevals = _setting(err, f + ".evals", "budget_evals", mevals)
            jm = m.get("joint_map")
            jm_path = None
            if jm is not None:
                jm_path = Path(jm) if isinstance(jm, str) and Path(jm).is_absolute() else base_dir / str(jm)
                if not isinstance(jm, str) or not jm_path.is_file():
                    err.add(f + ".joint_map", f"no such joint-map file {jm!r}")
                    continue
            motions.append(
                MotionEntry(
                    path.resolve(),
                    mname,
                    seg.get("start"),
                    seg.get("end"),
                    mevals,
                    None if jm_path is None else jm_path.resolve(),
                )
            )
        names = [m.name for m in motions]
        for n in sorted({n for n in names if names.count(n) > 1}):
            err.add("motions", f"name {n!r} is used twice; give each motion its own name")
    pairs = None
    if "models" in doc:
        pairs = []
        raw_models = doc["models"]
        if "bases" in doc or "num_params" in doc:
            err.add("models", "give either models or bases and num_params, not both")
        if not isinstance(raw_models, list) or not raw_models:
            err.add("models", "must be a non-empty list of [basis, N] pairs")
            raw_models = []
        for i, pair in enumerate(raw_models):
            if (
                not isinstance(pair, list)
                or len(pair) != 2
                or pair[0] not in BASIS_KINDS
                or not _is_int(pair[1])
                or pair[1] < 1
            ):
                err.add(
                    f"models[{i}]",
                    f"must be [basis, N] with basis one of {', '.join(BASIS_KINDS)} and N >= 1, got {pair!r}",
                )
                continue
            try:
                BasisSpec(pair[0], pair[1])
            except WorkbenchError as e:
                err.add(f"models[{i}]", str(e))
                continue
            pairs.append((pair[0], int(pair[1])))
        bases = sorted({b for b, _ in pairs})
        nums = sorted({n for _, n in pairs})
    else:
        bases = _list(err, doc, "bases", "str", BASIS_KINDS)
        nums = _list(err, doc, "num_params", "int")
    algos = _list(err, doc, "algorithms", "str", OPTIMIZER_NAMES)
    seeds = _list(err, doc, "seeds", "int")
    methods = _list(err, doc, "methods", "str", METHOD_NAMES) if "methods" in doc else [DEFAULT_METHOD]
    robots = _list(err, doc, "robots", "str") if "robots" in doc else [DEFAULT_ROBOT]
    for i, r in enumerate(robots):
        if r not in BOOSTER_NAMES and (problem := RUN_SETTINGS["robot"].problem(r)) is not None:
            err.add(f"robots[{i}]", f"{problem} (or a league robot: {', '.join(BOOSTER_NAMES)})")
    robots = [r for r in robots if r in BOOSTER_NAMES or RUN_SETTINGS["robot"].problem(r) is None]
    every = doc.get("all_servo_variants", False)
    every = every if isinstance(every, list) else [every]
    if not every or not all(isinstance(x, bool) for x in every) or len(set(every)) != len(every):
        err.add(
            "all_servo_variants",
            f"must be true, false or a list of them without repeats, got {doc['all_servo_variants']!r}",
        )
        every = [False]
    for i, n in enumerate(nums if pairs is None else []):
        for b in bases:
            try:
                BasisSpec(b, n)
            except WorkbenchError as e:
                err.add(f"num_params[{i}]", f"{b}: {e}")
    popsize = _setting(err, "popsize", "popsize", doc.get("popsize", RUN_SETTINGS["popsize"].default))
    sigma0 = _setting(err, "sigma0", "sigma0", doc.get("sigma0", RUN_SETTINGS["sigma0"].default))
    evals = sim_time = None
    budget = doc.get("budget")
    if not isinstance(budget, dict):
        err.add("budget", "missing (a [budget] table with evals or sim_time)" if budget is None else "must be a table")
    else:
        _unknown(err, "budget.", budget, _BUDGET)
        if ("evals" in budget) == ("sim_time" in budget):
            err.add("budget", "give exactly one of evals (evaluations) or sim_time (simulated seconds)")
        elif "evals" in budget:
            evals = _setting(err, "budget.evals", "budget_evals", budget["evals"])
        else:
            sim_time = _setting(err, "budget.sim_time", "budget_sim_time", budget["sim_time"])
            if any(r in BOOSTER_NAMES for r in robots):
                err.add("budget.sim_time", f"league robots ({', '.join(BOOSTER_NAMES)}) take a budget in evals")
    options: dict[str, dict[str, Any]] = {}
    opts = doc.get("options", {})
    if not isinstance(opts, dict):
        err.add("options", "must be a table of [options.ALGORITHM] tables")
    else:
        for algo, o in opts.items():
            f = f"options.{algo}"
            if algo not in OPTIMIZER_NAMES:
                err.add(f, f"unknown algorithm; valid: {', '.join(OPTIMIZER_NAMES)}")
                continue
            if not isinstance(o, dict):
                err.add(f, "must be a table")
                continue
            valid = {fd.name for fd in fields(options_class(algo))}
            _unknown(err, f + ".", o, valid)
            try:
                options_class(algo)(**{k: v for k, v in o.items() if k in valid})
            except (TypeError, ValueError) as e:
                err.add(f, str(e))
            options[algo] = dict(o)
    robust = None
    rob = doc.get("robust")
    if rob is not None:
        if not isinstance(rob, dict):
            err.add("robust", "must be a table")
        else:
            _unknown(err, "robust.", rob, _ROBUST)
            pert = rob.get("perturbation", {})
            if not isinstance(pert, dict):
                err.add("robust.perturbation", "must be a table")
                pert = {}
            _unknown(err, "robust.perturbation.", pert, _PERTURB)
            try:
                robust = RobustSpec(
                    replays=rob.get("replays", 8),
                    seed=rob.get("seed", 0),
                    resample=rob.get("resample", False),
                    perturbation=PerturbationConfig.from_dict({k: v for k, v in pert.items() if k in _PERTURB}),
                )
            except (TypeError, ValueError) as e:
                err.add("robust", str(e))
    err.raise_any()
    return GridSpec(
        name=name,
        source=file,
        motions=tuple(motions),
        bases=tuple(bases),
        num_params=tuple(nums),
        algorithms=tuple(algos),
        seeds=tuple(seeds),
        popsize=popsize,
        sigma0=float(sigma0),
        budget_evals=evals,
        budget_sim_time=None if sim_time is None else float(sim_time),
        options=options,
        robust=robust,
        methods=tuple(methods),
        pairs=None if pairs is None else tuple(pairs),
        robots=tuple(robots),
        all_servo_variants=tuple(every),
    )


def toml_depth(text: str) -> tuple[int, int]:
    """(deepest nesting of arrays and inline tables, its 1-based line) of TOML ``text``, strings and comments skipped."""
    depth = deepest = 0
    line = deepest_line = 1
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            quote = c * 3 if text.startswith(c * 3, i) else c
            i += len(quote)
            while i < n and not text.startswith(quote, i):
                if text[i] == "\n":
                    line += 1
                i += 2 if (c == '"' and text[i] == "\\") else 1
            i += len(quote)
            continue
        elif c in "[{":
            depth += 1
            if depth > deepest:
                deepest, deepest_line = depth, line
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return deepest, deepest_line


def load_grid(path: str | Path) -> GridSpec:
    """Read and validate a TOML grid spec (relative motion paths are relative to the spec's folder).

    The spec may be at most :data:`sim.files.limits.MAX_TOML_BYTES` long and nest arrays or inline
    tables at most :data:`sim.files.limits.MAX_TOML_DEPTH` deep.
    """
    p = Path(path)
    if not p.exists():
        raise GridSpecError(f"{p}: no such grid spec")
    raw = read_bounded(p, limit=MAX_TOML_BYTES, error=GridSpecError)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise GridSpecError(f"{p.name}: the grid spec is not UTF-8 text ({e})") from None
    depth, line = toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise GridSpecError(f"{p.name}:{line}: arrays or tables nested {depth} deep; at most {MAX_TOML_DEPTH} levels")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise GridSpecError(f"{p.name}: not valid TOML: {e}") from None
    except RecursionError:
        raise GridSpecError(f"{p.name}: nested too deeply to read") from None
    return parse_grid(doc, file=p.name, base_dir=p.parent.resolve())


def file_digest(path: Path) -> str:
    """sha256 (hex) of a file's bytes: what a grid key knows of a motion or joint-map file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load_motions(
    spec: GridSpec, *, method: str = DEFAULT_METHOD, robot: str = DEFAULT_ROBOT, sole_parallel: bool | None = None
) -> list[tuple[MotionEntry, Motion, str]]:
    """Load (map to ``robot`` with ``method``'s mapping, :class:`optim.request.RunRequest`) every motion
    of the grid once: ``(entry, motion, file sha256)``; errors name ``motions[i]``. ``sole_parallel``
    overrides the method's ankles."""
    from nao_workbench.mapping.source import load_source
    from nao_workbench.optim.request import Ankles, RunRequest

    ankles: Ankles | None = None if sole_parallel is None else ("sole-parallel" if sole_parallel else "zero")
    err = _Errors(spec.source)
    out = []
    for i, e in enumerate(spec.motions):
        try:
            request = RunRequest(
                str(e.path),
                start=e.start,
                end=e.end,
                method=method,
                robot=robot,
                ankles=ankles,
                joint_map=None if e.joint_map is None else str(e.joint_map),
            )
            m = load_source(request.source_spec())
        except WorkbenchError as x:
            err.add(f"motions[{i}]", str(x))
            continue
        need = max(2, *spec.num_params)
        if m.num_frames < need:
            err.add(
                f"motions[{i}]",
                f"{m.num_frames} frames; N = {max(spec.num_params)} needs at least {need} "
                "(a longer segment or smaller num_params)",
            )
            continue
        out.append((e, m.with_angles(m.angles, name=e.name), file_digest(e.path)))
    err.raise_any()
    return out


def grid_key(entry: MotionEntry, digest: str, config: RunConfig, robust: RobustSpec | None) -> str:
    """Deterministic key of one run: the motion file's content, segment and name, the settings, the robust settings."""
    cfg = config.to_dict()
    for k, v in _PAPER_RUN_FIELDS.items():  # the fields added with the methods: keys of paper runs stay as they were
        if cfg.get(k) == v:
            cfg.pop(k)
    if cfg.get("robot") == DEFAULT_ROBOT:  # added with the robot profiles: keys of SimSpark runs stay as they were
        cfg.pop("robot")
    if not cfg.get("all_servo_variants"):  # added with the servo variants: keys of runs without it stay as they were
        cfg.pop("all_servo_variants", None)
    if not cfg.get("stop_at_success"):  # added with the stop at the first success: a grid's runs spend their budget
        cfg.pop("stop_at_success", None)
    motion: dict = {"sha256": digest, "name": entry.name, "start": entry.start, "end": entry.end}
    if entry.joint_map is not None:  # added with joint maps: keys of runs without one stay as they were
        motion["joint_map_sha256"] = file_digest(entry.joint_map)
    doc = {"motion": motion, "config": cfg, "robust": None if robust is None else robust.to_dict()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:24]


_PAPER_RUN_FIELDS = get_method("paper").run_fields()


def expand_grid(spec: GridSpec, motions: list[tuple[MotionEntry, Motion, str]] | None = None) -> list[GridTask]:
    """Every Nao run of the grid (method-, robot-, then motion-major order), as validated :class:`RunConfig` settings
    (the league robots' runs: :func:`optim.experiments.league_grid.expand_league_grid`).

    ``motions`` (already loaded) applies to a grid of one method and one robot; otherwise each
    method's motions are mapped with its own mapping settings (:attr:`optim.methods.Method.sole_parallel`)
    to each robot.
    """
    tasks: list[GridTask] = []
    for name in spec.methods:
        method = get_method(name)
        for robot in spec.nao_robots:
            one = motions is not None and len(spec.methods) == 1 and len(spec.nao_robots) == 1
            loaded = motions if one and motions is not None else load_motions(spec, method=name, robot=robot)
            tasks += _expand(spec, loaded, method, robot)
    return tasks


def _expand(
    spec: GridSpec, loaded: list[tuple[MotionEntry, Motion, str]], method: "Method", robot: str
) -> list[GridTask]:
    from nao_workbench.optim.request import RunRequest

    err = _Errors(spec.source)
    tasks: list[GridTask] = []
    for entry, motion, digest in loaded:
        for basis, n in spec.models:
            for algo in spec.algorithms:
                for seed, every in ((s, e) for s in spec.seeds for e in spec.all_servo_variants):
                    try:
                        own = entry.evals is not None
                        # bases and algorithms were checked against BASIS_KINDS and OPTIMIZER_NAMES when the spec was read
                        request = RunRequest(
                            str(entry.path),
                            start=entry.start,
                            end=entry.end,
                            method=method.name,
                            robot=robot,
                            basis=cast(BasisKind, basis),
                            num_params=n,
                            algorithm=cast(OptimizerName, algo),
                            popsize=spec.popsize,
                            sigma0=spec.sigma0,
                            budget_evals=entry.evals if own else spec.budget_evals,
                            budget_sim_time=None if own else spec.budget_sim_time,
                            seed=seed,
                            all_servo_variants=every,
                            full_budget=True,  # a grid compares what each budget reaches (the paper's tables)
                            algorithm_options=dict(spec.options.get(algo, {})),
                        )
                        cfg = request.config()
                    except WorkbenchError as x:
                        err.add(f"{basis} N={n} {algo}", str(x))
                        err.raise_any()
                    tasks.append(
                        GridTask(
                            grid_key(entry, digest, cfg, spec.robust), spec.name, entry.name, motion, cfg, spec.robust
                        )
                    )
    err.raise_any()
    return tasks
