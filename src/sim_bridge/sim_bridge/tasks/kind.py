"""What a task kind is: its objects and scene, the teacher's moves, the judge, its trial ranges.

A :class:`TaskKind` is everything the simulator needs to demonstrate a task once
(:func:`sim_bridge.teacher.perform` runs :attr:`TaskKind.script`), to vary it in trials
(:mod:`sim_bridge.trials`: placements, yaws, pushes and turns) and to judge a run from the
objects' true poses (:class:`TaskJudge`). Learning and execution know none of this: they see a
demonstration bag and tracked objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

__all__ = ["TaskKind", "TaskJudge", "fact"]


@dataclass(frozen=True)
class TaskKind:
    """One kind of task (see the module docstring).

    Attributes
    ----------
    name : str
        The task's name (``record_demo --task``, the trials' ``--tasks``).
    summary : str
        One line saying what the teacher does.
    objects : dict
        name -> :class:`~sim_bridge.scene.ObjectSpec` or :class:`~sim_bridge.scene.BoxSpec`.
    placements : dict
        name -> (x [m], y [m], yaw [rad]): the nominal scene, which the teacher's seed jitters.
    script : callable
        ``script(s, home)``: the teacher's moves on a :class:`sim_bridge.teacher.TeacherScript`
        ``s``; ``home`` (3,) [m] is the tool's start position.
    ever : dict
        Judged fact -> ``predicate(poses, objects)``, true if it held at any moment of the run.
    at_end : dict
        Judged fact -> ``predicate(poses, objects)`` of the final poses. A run succeeds when every
        fact of :attr:`ever` and :attr:`at_end` is true.
    start_yaw : dict
        name -> half range [rad] of the object's random yaw at the start of a trial (missing: 0,
        the nominal yaw).
    turn : dict
        name -> half range [rad] of the turn that comes with a push of that object during a trial
        (missing: 0, a push only translates).
    separation : float
        [m] smallest distance between two objects' centres in a trial's start scene.
    """

    name: str
    summary: str
    objects: dict
    placements: dict
    script: Callable
    ever: dict = field(default_factory=dict)
    at_end: dict = field(default_factory=dict)
    start_yaw: dict = field(default_factory=dict)
    turn: dict = field(default_factory=dict)
    separation: float = 0.16

    @property
    def symmetric_objects(self) -> tuple:
        """Objects symmetric about their axis (``ExecutionSettings.symmetric_objects``)."""
        return tuple(n for n, spec in self.objects.items() if spec.symmetric)

    @property
    def half_turn_objects(self) -> tuple:
        """The other objects that look the same turned half a turn about their axis
        (``ExecutionSettings.half_turn_objects``)."""
        return tuple(
            n
            for n, spec in self.objects.items()
            if spec.half_turn_symmetric and not spec.symmetric
        )


def fact(predicate, *names, sizes: bool = True):
    """A judged fact of :attr:`TaskKind.ever` or :attr:`TaskKind.at_end`: ``predicate`` of the
    named objects' poses, then (``sizes``) their specs, e.g. ``fact(judge.can_in_cup, "can",
    "cup")`` calls ``can_in_cup(can pose, cup pose, can spec, cup spec)``."""

    def judged(poses: dict, objects: dict) -> bool:
        specs = [objects[n] for n in names] if sizes else []
        return bool(predicate(*(poses[n] for n in names), *specs))

    return judged


class TaskJudge:
    """The simulator's verdict on one run of a task kind, from the objects' true poses.

    Feed it the poses (name -> (position (3,) [m], quaternion wxyz (4,))) while the run goes
    (:meth:`observe`), then ask with the final poses (:meth:`verdict`).
    """

    def __init__(self, kind: TaskKind):
        self.kind = kind
        self.seen = {fact: False for fact in kind.ever}

    def observe(self, poses: dict) -> None:
        for fact, predicate in self.kind.ever.items():
            if not self.seen[fact]:
                self.seen[fact] = bool(predicate(poses, self.kind.objects))

    def verdict(self, final_poses: dict) -> tuple[bool, dict]:
        """(success, the judged facts by name)."""
        facts = dict(self.seen)
        for fact, predicate in self.kind.at_end.items():
            facts[fact] = bool(predicate(final_poses, self.kind.objects))
        return all(facts.values()), facts
