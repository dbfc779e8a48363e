"""The run settings, each defined once: default, valid range or choices, unit and help text.

:class:`nao_workbench.optim.run.RunConfig` validates against these definitions, and the command
line (``optimize``), the web app's optimisation panel and grid specs derive their arguments,
widgets and checks from them, so a default or a range cannot differ between them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from nao_workbench.optim.basis import BASIS_KINDS, MAX_BASIS_PARAMS
from nao_workbench.optim.optimizers import OPTIMIZER_NAMES
from nao_workbench.sim.errors import WorkbenchError
from nao_workbench.sim.files.limits import MAX_SEED
from nao_workbench.sim.pd_replay import BOOSTER_NAMES
from nao_workbench.sim.robots import DEFAULT_ROBOT, robot, robot_choices, robot_names

__all__ = ["MAX_BUDGET", "MAX_SEED", "RUN_SETTINGS", "RunConfigError", "Setting", "robot_setting", "setting"]

MAX_BUDGET = 10_000_000
"""Upper bound on a run's evaluation budget (a sanity limit, ~months of CPU)."""


class RunConfigError(WorkbenchError):
    """A run setting is out of range; the message names the field and the valid values."""


@dataclass(frozen=True)
class Setting:
    """One run setting.

    Attributes:
        name: the :class:`RunConfig` field.
        label: the web app's label.
        kind: ``"int"``, ``"float"`` or ``"choice"``.
        default: the default value.
        help: one line for the command line and the web app (units included).
        low, high: inclusive bounds of a number (None: unbounded).
        low_open: the lower bound itself is not allowed (``low < value``).
        choices: valid values of a ``"choice"`` setting.
        plural: what the choices are called in messages (``valid algorithms: ...``).
        step: the web app's increment.
        flag: the command-line flag (``nao-workbench optimize``; the web app's and the report's command lines).
        parse: for a ``"choice"`` setting that also takes values outside ``choices`` (the robot's
            ``NAME:VARIANT``): the value's canonical form, or ``ValueError`` saying what is wrong.
    """

    name: str
    label: str
    kind: Literal["int", "float", "choice"]
    default: Any
    help: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[str, ...] = ()
    plural: str = "values"
    step: float = 1
    flag: str = ""
    parse: Callable[[Any], Any] | None = None

    def describe_range(self) -> str:
        """The valid values as text, e.g. ``an integer within 2..1000``."""
        if self.kind == "choice":
            return f"one of: {', '.join(self.choices)}"
        noun = "an integer" if self.kind == "int" else "a number"
        lo, hi = _number(self.low), _number(self.high)
        if self.low == 0 and self.low_open and self.high is None:
            return f"a positive {noun[2:].lstrip()}"
        if self.low is not None and self.high is not None:
            return f"{noun} within ({lo}, {hi}]" if self.low_open else f"{noun} within {lo}..{hi}"
        if self.low is not None:
            return f"{noun} {'>' if self.low_open else '>='} {lo}"
        return noun

    def problem(self, value: Any) -> str | None:
        """What is wrong with ``value`` (e.g. ``must be an integer within 2..1000, got 0``), or None if it is valid."""
        if self.kind == "choice":
            if value in self.choices:
                return None
            if self.parse is not None:
                try:
                    self.parse(value)
                    return None
                except ValueError as e:
                    return str(e)
            return f"{value!r} is unknown; valid {self.plural}: {', '.join(self.choices)}"
        ok = not isinstance(value, bool) and isinstance(value, int if self.kind == "int" else (int, float))
        ok = ok and math.isfinite(value)
        ok = ok and (self.low is None or (value > self.low if self.low_open else value >= self.low))
        ok = ok and (self.high is None or value <= self.high)
        return None if ok else f"must be {self.describe_range()}, got {value!r}"

    def check(self, value: Any, where: str | None = None) -> Any:
        """``value`` if valid (as int or float), else :class:`RunConfigError` naming ``where`` (default: the setting)."""
        problem = self.problem(value)
        if problem is not None:
            raise RunConfigError(f"{where or self.name} {problem}")
        if self.kind == "choice":
            return value if self.parse is None or value in self.choices else self.parse(value)
        return int(value) if self.kind == "int" else float(value)


def _number(x: float | None) -> str:
    """``x`` as written in messages: integers in full (``10000000``), other numbers with ``%g``."""
    if x is None:
        return ""
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def robot_setting(value: Any) -> str:
    """The canonical name of a robot setting: a robot (``nao-h25``) or ``NAME:VARIANT`` (``nao-h25:hulks``,
    ``nao-h25:my-robot.toml``; the robot's default variant is the robot itself: ``nao-h25:derived`` is
    ``nao-h25``). ``ValueError`` lists the valid robots and variants."""
    unknown = ValueError(
        f"{value!r} is unknown; valid robots: {', '.join(robot_names())}; servo variants: "
        f"{', '.join(robot_choices()[len(robot_names()) :])} (or ROBOT:path/to/variant.toml)"
    )
    if not isinstance(value, str) or not value:
        raise unknown
    if value.split(":", 1)[0] in BOOSTER_NAMES:  # the league's robots have their own pipeline (22 Nao joints here)
        raise ValueError(
            f"{value!r} is one of the league's Booster robots: stabilise on it with 'nao-workbench league optimize"
            f" CAPTURE --robot {value}' (runs here take: {', '.join(robot_names())})"
        )
    try:
        return robot(value).name
    except ValueError as e:
        if ":" in value and value.split(":", 1)[0] in robot_names():
            raise ValueError(f"{value!r}: {e}") from None
        raise unknown from None


RUN_SETTINGS: dict[str, Setting] = {
    s.name: s
    for s in (
        Setting(
            "basis",
            "Basis",
            "choice",
            "sigmoid",
            "basis functions of the joint-trace models",
            choices=BASIS_KINDS,
            plural="bases",
            flag="--basis",
        ),
        Setting(
            "num_params",
            "Parameters per trace N",
            "int",
            8,
            "basis parameters per joint trace, N",
            low=1,
            high=MAX_BASIS_PARAMS,
            flag="--params",
        ),
        Setting(
            "algorithm",
            "Algorithm",
            "choice",
            "cmaes",
            "optimiser",
            choices=OPTIMIZER_NAMES,
            plural="algorithms",
            flag="--algo",
        ),
        Setting(
            "popsize",
            "Population",
            "int",
            50,
            "candidates per generation (the paper: 50)",
            low=2,
            high=1000,
            flag="--popsize",
        ),
        Setting(
            "sigma0",
            "sigma0",
            "float",
            0.06,
            "initial standard deviation of the parameters (the paper: 0.06)",
            low=0.0,
            high=2.0,
            low_open=True,
            step=0.01,
            flag="--sigma0",
        ),
        Setting(
            "budget_evals",
            "Budget (evaluations)",
            "int",
            3000,
            "evaluation budget of a run",
            low=1,
            high=MAX_BUDGET,
            flag="--budget",
        ),
        Setting(
            "budget_sim_time",
            "Budget (simulated s)",
            "float",
            None,
            "budget in simulated seconds instead of evaluations (the paper: 5 h = 18000 s)",
            low=0.0,
            low_open=True,
            step=60,
            flag="--sim-time",
        ),
        Setting(
            "seed", "Seed", "int", 1, "seed of the optimiser's random generator", low=0, high=MAX_SEED, flag="--seed"
        ),
        Setting(
            "robot",
            "Robot",
            "choice",
            DEFAULT_ROBOT,
            "robot profile the motion is mapped and stabilised on (sim.robots; simspark: the paper's)",
            choices=robot_names(),
            plural="robots",
            flag="--robot",
            parse=robot_setting,
        ),
    )
}
"""Every run setting by :class:`RunConfig` field name."""


def setting(name: str) -> Setting:
    """The definition of run setting ``name``."""
    try:
        return RUN_SETTINGS[name]
    except KeyError:
        raise RunConfigError(f"unknown run setting {name!r}; valid: {', '.join(RUN_SETTINGS)}") from None
