"""Named method settings: the paper's protocol, and the project's default that keeps whole motions.

A *method* fixes what the paper leaves to the implementer and what this project changed after
measuring (``docs/results/ablation.md``): the mapping of the ankles, whether fallen candidates are
simulated to the end, how a fall is charged in the fitness, and whether the search changes the basis
traces themselves or a correction added to the captured traces.

* ``paper``: ankles at 0 (the paper: "the Nao's head and foot angles must be ignored"), every
  candidate simulated to the end of its episode, fitness = joint + torso error over motion + hold,
  the commanded traces are the basis model's (the paper's exact protocol);
* ``ours``: sole-parallel ankles, fallen candidates stopped at the fall and charged the error of
  their state at the fall plus ``fall_penalty`` per share of the frames left (an earlier fall
  ranks worse), the search optimises a correction to the captured traces (``residual``: the
  start is the capture itself, with the detail an 8-parameter fit smooths away), and a candidate
  that falls within 2 s after the scored hold counts as fallen (``fall_check``: the success test's
  extra hold, replayed but not scored), and the commanded traces run ahead of the capture by the
  robot's tracking lag (``command_lead``: 80 ms on SimSpark's velocity loop, so the robot's joints
  follow the capture instead of trailing it by about 0.1 s; ``bench/command_lead.py``), and a swinging
  leg's hip pitch, hip roll and knee are commanded as captured (``keep_moving_leg``, as the capture's
  contact schedule says, :mod:`optim.swing_legs`: one swinging foot, not searched; both in turn, each
  searched only while it stands), so the search balances the robot with the other leg traces and cannot
  give the kick up (searching them, it gave up 36-37 % of one's range on 2 of 10 whole balances,
  ``docs/results/ablation.md``),
  and every candidate is judged in 8 worlds (``robust_replays``: the nominal one and 7 perturbed by
  the real-robot sizes of :class:`sim.perturb.PerturbationConfig`, in the same batched call), its
  fitness the mean plus a charge per fall rate, so that a result stands with a margin (the success
  test's criterion 4, :mod:`optim.success`) instead of in one exact replay, and what the feet do is
  charged (``foot_charge``, :mod:`sim.foot_fitness`: phase by phase of the capture's contact schedule, a
  planted sole that slides or rises, a lifted one left low, each against the success test's own bound;
  without it the search kept the dancer's retiré up by sliding the stance foot 76-208 mm, 0 of 5 seeds
  passing, ``docs/results/catalogue.md``), a lifted phase left low charged 1.0 rad^2 (``lift_weight``), and
  each moving leg joint's range and the trunk's lean charged too (``range_charge``, :mod:`sim.range_fitness`: the
  success test's criteria 1 and 4d, 1.0 rad^2 per joint): every criterion of the test that the capture sets is in
  the fitness, its weights set on the catalogue's retiré and both knee raises; and CMA-ES keeps its best candidate
  in the population (``elitist``: every candidate is judged in the same worlds, and without it the search drifted
  away from a candidate that stood in all of them); and once a best candidate passes the success test in its
  nominal replay and fails its margin, every candidate is judged in 16 worlds from then on (``grow_worlds``: the 8
  and 8 more drawn anew; :meth:`optim.run.OptimizationRun.run`), since such a best stands in the 8 worlds it was
  searched in and not in others; and when the best candidate so far has fallen in every one of its worlds for 15
  generations in a row, the search starts again from the capture with another seed (``restart_after``; the catalogue's
  knees in turn, seed 2, fell everywhere for 60 generations with 8 worlds drawn from one seed and CMA-ES from the same
  seed, and passed with either changed; set on the catalogue: the best of every other catalogue run stood somewhere by
  its 11th generation but the knees' seed 5, at its 15th).
  Measured on the catalogue (``docs/results/catalogue.md``);
* ``ours-no-restart``: ``ours`` without the restarts (the method until 2026-12-25's restarts);
* ``ours-fixed-worlds``: ``ours-no-restart`` with its 8 worlds to the end (the method until the worlds grew, 2026-12-25);
* ``ours-no-ranges``: ``ours-fixed-worlds`` with a short lift charged 0.1 rad^2, no charge for the ranges or the lean, and CMA-ES
  not elitist (the method until 2026-12-25, kept so its runs and figures stay comparable);
* ``ours-no-feet``: ``ours-no-ranges`` without ``foot_charge`` (the method until 2026-12-20);
* ``ours-nominal``: ``ours-no-ranges`` with one nominal replay per candidate and no ``foot_charge`` (the method until
  2026-12-19);
* ``ours-feedback``: ``ours-no-ranges`` with gyro feedback on the ankles closed in every replay (:mod:`sim.feedback`),
  as real teams play keyframe motions: the result is a closed-loop motion (the angles and the law),
  reported apart from the open-loop ones; its exports carry the law in their metadata.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from nao_workbench.sim.errors import WorkbenchError

__all__ = ["Method", "METHODS", "METHOD_NAMES", "DEFAULT_METHOD", "get_method", "method_of", "apply_method"]


@dataclass(frozen=True)
class Method:
    """One named setting (see the module docstring)."""

    name: str
    sole_parallel: bool
    early_stop: bool
    fall_penalty: float
    residual: bool
    fall_check: float
    command_lead: bool
    keep_moving_leg: bool
    description: str
    robust_replays: int = 0
    feedback: str = "off"
    foot_charge: bool = False
    lift_weight: float = 0.1
    range_charge: bool = False
    elitist: bool = False
    grow_worlds: int = 0
    restart_after: int = 0

    def run_fields(self) -> dict[str, Any]:
        """The :class:`optim.run.RunConfig` fields this method sets (this module does not import it: run.py names its method)."""
        return {
            "early_stop": self.early_stop,
            "fall_penalty": self.fall_penalty,
            "residual": self.residual,
            "fall_check": self.fall_check,
            "command_lead": self.command_lead,
            "keep_moving_leg": self.keep_moving_leg,
            "robust_replays": self.robust_replays,
            "feedback": self.feedback,
            "foot_charge": self.foot_charge,
            "lift_weight": self.lift_weight,
            "range_charge": self.range_charge,
            "elitist": self.elitist,
            "grow_worlds": self.grow_worlds,
            "restart_after": self.restart_after,
        }


_PAPER = Method(
    "paper",
    sole_parallel=False,
    early_stop=False,
    fall_penalty=0.0,
    residual=False,
    fall_check=0.0,
    command_lead=False,
    keep_moving_leg=False,
    description="the paper's protocol: ankles 0, full episodes, joint + torso error, basis traces",
)
_OURS_NO_RANGES = Method(
    "ours-no-ranges",
    sole_parallel=True,
    early_stop=True,
    fall_penalty=1.0,
    residual=True,
    fall_check=2.0,
    command_lead=True,
    keep_moving_leg=True,
    robust_replays=8,
    foot_charge=True,
    description="the method until 2026-12-25: sole-parallel ankles, fallen candidates stopped and penalised,"
    " correction to the captured traces, falls checked 2 s past the hold, commands ahead by the servo lag, the"
    " swinging leg's hip and knee as captured, every candidate judged in 8 worlds (the nominal one and 7"
    " perturbed by real-robot sizes), planted soles that slide or rise and lifted ones left low charged phase by"
    " phase of the capture's contact schedule",
)
_OURS_FIXED_WORLDS = replace(
    _OURS_NO_RANGES,
    name="ours-fixed-worlds",
    lift_weight=1.0,
    range_charge=True,
    elitist=True,
    description="ours judging every candidate in its 8 worlds to the end (the method from 2026-12-25 until the"
    " worlds grew, kept so its runs and figures stay comparable)",
)
_OURS_NO_RESTART = replace(
    _OURS_FIXED_WORLDS,
    name="ours-no-restart",
    grow_worlds=16,
    description="ours without its restarts (the method from the worlds' growth until the restarts, 2026-12-25, kept so"
    " its runs and figures stay comparable)",
)
METHODS: dict[str, Method] = {
    "paper": _PAPER,
    "ours": replace(
        _OURS_NO_RESTART,
        name="ours",
        restart_after=15,
        description="sole-parallel ankles, fallen candidates stopped and penalised, correction to the captured"
        " traces, falls checked 2 s past the hold, commands ahead by the servo lag, the swinging leg's hip and knee"
        " as captured, every candidate judged in 8 worlds (the nominal one and 7 perturbed by real-robot sizes),"
        " 16 once a best stands in its nominal replay and fails the margin, what the feet, the moving leg joints'"
        " ranges and the trunk's lean keep of the capture charged against the success test's bounds, the best"
        " candidate kept in CMA-ES's population, the search started again from the capture with another seed when its"
        " best has fallen in every world for 15 generations in a row",
    ),
    "ours-no-restart": _OURS_NO_RESTART,
    "ours-fixed-worlds": _OURS_FIXED_WORLDS,
    "ours-no-ranges": _OURS_NO_RANGES,
    "ours-no-feet": replace(
        _OURS_NO_RANGES,
        name="ours-no-feet",
        foot_charge=False,
        description="ours without the charges for the feet, ranges or lean (the method until 2026-12-20, kept so its"
        " runs and figures stay comparable)",
    ),
    "ours-nominal": replace(
        _OURS_NO_RANGES,
        name="ours-nominal",
        robust_replays=0,
        foot_charge=False,
        description="ours with one nominal replay per candidate and no charge for the feet, ranges or lean (the"
        " method until 2026-12-19)",
    ),
    "ours-feedback": replace(
        _OURS_NO_RANGES,
        name="ours-feedback",
        feedback="tuned",
        description="ours-no-ranges with a balance loop on the ankles and hips closed in the perturbed replays around"
        " each candidate's nominal one (torso tilt and rate deviations; 8 gains searched beside the traces, from"
        " sim.feedback.STARTING_FEEDBACK); the result plays with it (exports carry the law and its reference)",
    ),
}
METHOD_NAMES = tuple(METHODS)
DEFAULT_METHOD = "ours"


def get_method(name: str) -> Method:
    """The method named ``name``; an unknown name is an error listing the valid ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise WorkbenchError(f"method {name!r} is unknown; valid methods: {', '.join(METHOD_NAMES)}") from None


def method_of(config: Any) -> str:
    """The name of the method whose run settings ``config`` carries, or ``"custom"``."""
    for m in METHODS.values():
        if all(getattr(config, k) == v for k, v in m.run_fields().items()):
            return m.name
    return "custom"


def apply_method(config: Any, name: str) -> Any:
    """``config`` with the run settings of the method ``name``."""
    return replace(config, **get_method(name).run_fields())
