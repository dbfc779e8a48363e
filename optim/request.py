"""A run request: what a user asks for, in one type for the command line, the web app and grids.

:class:`RunRequest` holds the source, its segment and mapping, the method, the robot, the model,
the optimiser, the budget, the seed and the store. :meth:`RunRequest.config` is the one function
that turns it into a :class:`~nao_workbench.optim.run.RunConfig`, :meth:`RunRequest.source_spec`
names what to load, and :meth:`RunRequest.argv` is the inverse of the command line
(:func:`add_request_arguments` and :func:`request_from_args`): ``parse_command_line(r.argv()) == r``.

The defaults are one set everywhere: the method ``ours`` (``paper`` is the named alternative), and
the mapping the method names (``ours``: sole-parallel ankles, ``paper``: ankles 0) unless the
request sets the ankles. One budget rule everywhere: evaluations or simulated seconds, not both;
neither is the default evaluation budget.
"""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal, get_args

from nao_workbench.mapping.demo import DEMO_PREFIX
from nao_workbench.mapping.retarget import MappingOptions
from nao_workbench.mapping.rigs import read_joint_map
from nao_workbench.mapping.skeleton import UNITS
from nao_workbench.mapping.source import SourceSpec
from nao_workbench.optim.basis import BasisKind
from nao_workbench.optim.methods import DEFAULT_METHOD, METHOD_NAMES, get_method
from nao_workbench.optim.optimizers import OptimizerName
from nao_workbench.optim.run import RunConfig
from nao_workbench.optim.settings import RUN_SETTINGS, RunConfigError, robot_setting
from nao_workbench.sim.joints import ARM_JOINTS, LEG_JOINTS

__all__ = [
    "ANKLES",
    "Ankles",
    "RunRequest",
    "STORE_HELP",
    "add_request_arguments",
    "add_source_arguments",
    "base_robot",
    "parse_command_line",
    "request_from_args",
    "request_of_run",
    "robot_argument",
    "robot_help",
]

Ankles = Literal["sole-parallel", "zero"]
ANKLES: tuple[str, ...] = get_args(Ankles)
"""How the ankles are mapped: soles parallel to the ground, or ankles at 0 (the paper)."""

STORE_HELP = "run store folder (default ~/.local/share/nao-workbench/store, or $NAO_WORKBENCH_STORE)"
"""The help text of every command's ``--store``."""

_SETTING_DEFAULTS = {
    name: s.default for name, s in RUN_SETTINGS.items() if name not in ("budget_evals", "budget_sim_time")
}


@dataclass(frozen=True)
class RunRequest:
    """One optimisation as a user asks for it.

    Attributes:
        source: ``demo:<name>``, a capture file, a project motion file or a video (:class:`mapping.source.SourceSpec`).
        start, end: the segment, s in the source's clock (None: from the start / to the end).
        units: length unit of a capture file (None: detected / the format's).
        joint_map: a TOML file of OpenNI joint = "bone" fixing a BVH rig's match (None: by bone names).
        smooth_hz: low-pass cut-off before mapping, Hz (None: off).
        ankles: ``"sole-parallel"`` or ``"zero"``; None: the method's (:attr:`optim.methods.Method.sole_parallel`).
        shared_hip_yaw_pitch: one HipYawPitch for both legs, as the real Nao.
        method: a named setting of :mod:`optim.methods` (default ``ours``).
        robot: the robot profile (:mod:`sim.robots`).
        basis, num_params, algorithm, popsize, sigma0, seed: the run settings (:data:`optim.settings.RUN_SETTINGS`).
        budget_evals, budget_sim_time: the budget, evaluations or simulated s, at most one (neither: 3000 evaluations).
        arms: optimise the arm traces too (the 12 leg traces always).
        all_servo_variants: replay every candidate on every servo variant of the robot (``RunConfig.all_servo_variants``).
        full_budget: spend the whole budget instead of ending at the first result that passes the success test
            (``RunConfig.stop_at_success``).
        adaptation_sampling: xNES only: adapt the step-size learning rate (None: xNES's default).
        algorithm_options: other fields of the algorithm's options dataclass (a grid's ``[options.ALGO]``;
            the command line has no flags for them, so :meth:`argv` leaves them out).
        store: the run store folder (None: the default store).
    """

    source: str
    start: float | None = None
    end: float | None = None
    units: str | float | None = None
    joint_map: str | None = None
    smooth_hz: float | None = None
    ankles: Ankles | None = None
    shared_hip_yaw_pitch: bool = False
    method: str = DEFAULT_METHOD
    robot: str = RUN_SETTINGS["robot"].default
    basis: BasisKind = RUN_SETTINGS["basis"].default
    num_params: int = RUN_SETTINGS["num_params"].default
    algorithm: OptimizerName = RUN_SETTINGS["algorithm"].default
    popsize: int = RUN_SETTINGS["popsize"].default
    sigma0: float = RUN_SETTINGS["sigma0"].default
    budget_evals: int | None = None
    budget_sim_time: float | None = None
    seed: int = RUN_SETTINGS["seed"].default
    arms: bool = False
    all_servo_variants: bool = False
    full_budget: bool = False
    adaptation_sampling: bool | None = None
    algorithm_options: Mapping[str, Any] = field(default_factory=dict)
    store: str | None = None

    def __post_init__(self) -> None:
        get_method(self.method)  # an unknown method is an error listing the valid ones
        if self.ankles is not None and self.ankles not in ANKLES:
            raise RunConfigError(f"ankles {self.ankles!r} is unknown; valid: {', '.join(ANKLES)}")
        if self.adaptation_sampling is not None and self.algorithm != "xnes":
            raise RunConfigError(f"adaptation sampling applies to the xnes algorithm only, not {self.algorithm}")

    @property
    def sole_parallel(self) -> bool:
        """Whether the ankles are mapped sole-parallel: the request's choice, else the method's."""
        return self.ankles == "sole-parallel" if self.ankles is not None else get_method(self.method).sole_parallel

    def mapping(self) -> MappingOptions:
        """The mapping options of the capture (a project motion file keeps its own)."""
        return MappingOptions(
            sole_parallel=self.sole_parallel,
            shared_hip_yaw_pitch=self.shared_hip_yaw_pitch,
            robot=base_robot(self.robot),
        )

    def source_spec(self) -> SourceSpec:
        """What to load (reads the joint map file, whose errors name it)."""
        return SourceSpec(
            self.source,
            start=self.start,
            end=self.end,
            units=self.units,
            smooth_hz=self.smooth_hz,
            mapping=self.mapping(),
            joint_map=None if self.joint_map is None else read_joint_map(Path(self.joint_map)),
        )

    def config(self) -> RunConfig:
        """The run's settings: the run settings, the method's fitness and trace settings, the joints and options.

        Raises:
            RunConfigError: a setting is out of range or both budgets are given; the message names it.
        """
        values = {name: getattr(self, name) for name in RUN_SETTINGS}
        options = dict(self.algorithm_options)
        if self.adaptation_sampling is not None:
            options["adaptation_sampling"] = self.adaptation_sampling
        return RunConfig(
            **values,
            joints=LEG_JOINTS + (ARM_JOINTS if self.arms else ()),
            options=options,
            all_servo_variants=self.all_servo_variants,
            stop_at_success=not self.full_budget,
            **get_method(self.method).run_fields(),
        )

    def argv(self) -> list[str]:
        """The ``nao-workbench optimize`` arguments that ask for this request (the inverse of :func:`parse_command_line`)."""
        out = [self.source]
        for name, flag in _SOURCE_FLAGS.items():
            v = getattr(self, name)
            if v is not None:
                out += [flag, _text(v)]
        if self.ankles is not None:
            out += ["--ankles", self.ankles]
        if self.shared_hip_yaw_pitch:
            out.append("--shared-hip-yaw-pitch")
        if self.method != DEFAULT_METHOD:
            out += ["--method", self.method]
        for name, s in RUN_SETTINGS.items():
            v = getattr(self, name)
            if v is not None and (v != s.default or name == "budget_evals"):  # a budget given is kept given
                out += [s.flag, _text(v)]
        if self.arms:
            out.append("--arms")
        if self.all_servo_variants:
            out.append("--all-servo-variants")
        if self.full_budget:
            out.append("--full-budget")
        if self.adaptation_sampling is not None:
            out += ["--adaptation-sampling", "on" if self.adaptation_sampling else "off"]
        if self.store is not None:
            out += ["--store", self.store]
        return out

    def command_line(self) -> str:
        """The shell command that asks for this request: ``nao-workbench optimize ...``."""
        return " ".join(shlex.quote(a) for a in ["nao-workbench", "optimize", *self.argv()])


def _text(v: Any) -> str:
    """A value as written on the command line (floats in full: ``repr`` round-trips)."""
    if isinstance(v, float):
        return f"{v:g}" if float(f"{v:g}") == v else repr(v)
    return str(v)


_SOURCE_FLAGS = {
    "start": "--start",
    "end": "--end",
    "units": "--units",
    "joint_map": "--joint-map",
    "smooth_hz": "--smooth",
}


def _units(text: str) -> str | float:
    try:
        return float(text)
    except ValueError:
        return text


def add_capture_arguments(p: argparse.ArgumentParser, *, positional: str = "source", help: str) -> None:
    """The source and how it is read: its segment, units, joint map and smoothing (every robot's mapping)."""
    p.add_argument(positional, metavar=positional.upper(), help=help)
    p.add_argument("--start", type=float, default=None, metavar="S", help="segment start, s in the source's clock")
    p.add_argument("--end", type=float, default=None, metavar="S", help="segment end, s in the source's clock")
    p.add_argument(
        "--units",
        type=_units,
        default=None,
        metavar="U",
        help=f"length unit of a capture file: {', '.join(UNITS)} or metres per unit (default: detected / the format's)",
    )
    p.add_argument(
        "--joint-map",
        default=None,
        metavar="FILE",
        help='TOML file of OpenNI joint = "bone" for a BVH rig whose bones the reader does not match by name'
        " (only the joints to fix or add)",
    )
    p.add_argument(
        "--smooth",
        dest="smooth_hz",
        type=float,
        default=None,
        metavar="HZ",
        help="low-pass cut-off before mapping, Hz (Kinect: 6)",
    )


def add_source_arguments(p: argparse.ArgumentParser, *, positional: str = "source", help: str) -> None:
    """The source, its segment, units, joint map, smoothing, mapping options, method and robot."""
    add_capture_arguments(p, positional=positional, help=help)
    p.add_argument(
        "--ankles",
        choices=ANKLES,
        default=None,
        help="sole-parallel: soles parallel to the ground; zero: ankles at 0 (default: the method's;"
        " ours: sole-parallel, paper: zero)",
    )
    p.add_argument(
        "--sole-parallel", dest="ankles", action="store_const", const="sole-parallel", help=argparse.SUPPRESS
    )  # the flag before --ankles; commands written with it still run
    p.add_argument(
        "--shared-hip-yaw-pitch", action="store_true", help="one HipYawPitch for both legs (the mean), as the real Nao"
    )
    p.add_argument(
        "--method",
        default=DEFAULT_METHOD,
        choices=METHOD_NAMES,
        help="; ".join(f"{m.name}: {m.description}" for m in (get_method(n) for n in METHOD_NAMES))
        + f" (default {DEFAULT_METHOD})",
    )
    s = RUN_SETTINGS["robot"]
    p.add_argument(
        s.flag,
        dest="robot",
        default=s.default,
        type=robot_argument,
        metavar="ROBOT[:VARIANT]",
        help=f"robot the capture is mapped to and stabilised on: {robot_help()} (default {s.default}, the paper's robot)",
    )


def robot_help() -> str:
    """The valid values of a ``--robot`` flag, in words."""
    from nao_workbench.sim.robots import robot_choices, robot_names

    return (
        f"{', '.join(robot_names())}, or ROBOT:VARIANT for a servo variant "
        f"({', '.join(robot_choices()[len(robot_names()) :])}, or ROBOT:variant-file.toml)"
    )


def robot_argument(text: str) -> str:
    """A ``--robot`` value as given (``NAME`` or ``NAME:VARIANT``), checked; argparse's error lists the valid ones."""
    try:
        robot_setting(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def base_robot(name: str) -> str:
    """The robot of ``NAME`` or ``NAME:VARIANT`` (the mapping depends on the robot, not on its servos)."""
    return name.split(":", 1)[0]


def add_request_arguments(p: argparse.ArgumentParser, *, help: str) -> None:
    """Every field of a :class:`RunRequest` as an argument (the ``optimize`` command line)."""
    add_source_arguments(p, help=help)
    for name, s in RUN_SETTINGS.items():
        if name == "robot":
            continue
        kw: dict[str, Any] = {"dest": name, "default": None}
        if s.kind == "choice":
            kw["choices"] = s.choices
        else:
            kw["type"] = int if s.kind == "int" else float
            kw["metavar"] = "N" if s.kind == "int" else "X"
        default = "" if s.default is None else f" (default {s.default})"
        extra = "; give it or --budget, not both" if name == "budget_sim_time" else ""
        p.add_argument(s.flag, help=f"{s.help}: {s.describe_range()}{default}{extra}", **kw)
    p.add_argument("--arms", action="store_true", help="optimise the arm traces too")
    p.add_argument(
        "--all-servo-variants",
        action="store_true",
        help="replay every candidate on every servo variant of the robot (nao-h25: derived and hulks), each in"
        " the method's worlds, in one batched call; the fitness averages them and the success test judges"
        " the result on each (a motion for a real Nao stands on each)",
    )
    p.add_argument(
        "--full-budget",
        action="store_true",
        help="spend the whole budget (default: end at the first result that passes the success test, margin"
        " included, so the budget is a cap)",
    )
    p.add_argument(
        "--adaptation-sampling",
        choices=("on", "off"),
        default=None,
        help="xNES only: adapt the step-size learning rate online (default: xNES's)",
    )
    p.add_argument("--store", default=None, help=STORE_HELP)


def request_from_args(args: argparse.Namespace, positional: str = "source") -> RunRequest:
    """The :class:`RunRequest` of parsed arguments (those of :func:`add_request_arguments`, or only the
    source part of :func:`add_source_arguments`: the run settings then take their defaults)."""
    names = {f.name for f in fields(RunRequest)} - {"source", "algorithm_options"}
    given = {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}
    for n in _SETTING_DEFAULTS:
        if given.get(n) is None:
            given.pop(n, None)
    if "adaptation_sampling" in given:
        given["adaptation_sampling"] = given["adaptation_sampling"] == "on"
    if "store" in given:
        given["store"] = str(given["store"])
    if "joint_map" in given:
        given["joint_map"] = str(given["joint_map"])
    return RunRequest(source=str(getattr(args, positional)), **given)


def parse_command_line(argv: Sequence[str]) -> RunRequest:
    """The request that ``nao-workbench optimize ARGV`` asks for (argparse errors exit, as on the command line)."""
    p = argparse.ArgumentParser(prog="nao-workbench optimize")
    add_request_arguments(p, help="the source")
    return request_from_args(p.parse_args(list(argv)))


def request_of_run(rec: Any, source_meta: dict[str, Any] | None = None) -> RunRequest:
    """The request that repeats stored run ``rec`` (a :class:`optim.store.RunRecord`): its source, segment,
    smoothing, mapping options and every run setting; ``source_meta``: the stored source motion's ``meta``.

    A run whose fitness and trace settings match no named method (a ``custom`` one, made in Python)
    is asked for with the default method; the rest of its settings are its own.
    """
    meta = source_meta or {}
    c: RunConfig = rec.config
    seg = rec.segment or {}
    demo = rec.motion_source.startswith(DEMO_PREFIX)
    start, end = seg.get("start"), seg.get("end")
    if demo:  # the demos record the times their frames cover, not the request
        start = start if start is not None else (seg.get("first_frame_s") or None)
        end = end if end is not None else seg.get("last_frame_s")

    def sub(d: Any, key: str) -> dict[str, Any]:
        v = d.get(key) if isinstance(d, dict) else None
        return v if isinstance(v, dict) else {}

    options = sub(sub(meta, "mapping"), "options")
    smooth = sub(sub(meta, "capture"), "smoothing").get("cutoff_hz")
    method = c.method()
    method = method if method != "custom" else DEFAULT_METHOD
    sole = bool(options.get("sole_parallel", get_method(method).sole_parallel))
    ankles: Ankles | None = None if sole == get_method(method).sole_parallel else ("sole-parallel" if sole else "zero")
    return RunRequest(
        source=rec.motion_source,
        start=None if start is None else float(start),
        end=None if end is None else float(end),
        smooth_hz=float(smooth) if smooth and not demo else None,
        ankles=ankles,
        shared_hip_yaw_pitch=bool(options.get("shared_hip_yaw_pitch")),
        method=method,
        robot=c.robot,
        basis=c.basis,
        num_params=c.num_params,
        algorithm=c.algorithm,
        popsize=c.popsize,
        sigma0=c.sigma0,
        budget_evals=c.budget_evals,
        budget_sim_time=c.budget_sim_time,
        seed=c.seed,
        arms=any(j in ARM_JOINTS for j in c.joints),
        all_servo_variants=c.all_servo_variants,
        full_budget=not c.stop_at_success,
        adaptation_sampling=None if "adaptation_sampling" not in c.options else bool(c.options["adaptation_sampling"]),
    )
