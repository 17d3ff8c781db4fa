"""The task kinds the simulator can demonstrate, vary and judge (:class:`TaskKind`).

:data:`TASK_KINDS` maps each name to its kind: the thesis's ``coke_in_cup`` and ``pouring``
(:mod:`.thesis`), and ``stack``, ``box``, ``side_grasp`` and ``sequence`` (:mod:`.tabletop`).
"""

from .kind import TaskJudge, TaskKind
from .tabletop import BOX_TASK, SEQUENCE, SIDE_GRASP, STACK
from .thesis import COKE_IN_CUP, POURING

__all__ = ["TaskKind", "TaskJudge", "TASK_KINDS", "TASKS", "task_kind"]

#: Every task kind by name.
TASK_KINDS = {k.name: k for k in (COKE_IN_CUP, POURING, STACK, BOX_TASK, SIDE_GRASP, SEQUENCE)}
#: Their names, the thesis's first.
TASKS = tuple(TASK_KINDS)


def task_kind(name: str) -> TaskKind:
    """The kind called ``name``; ``ValueError`` naming the known ones otherwise."""
    if name not in TASK_KINDS:
        raise ValueError(f"task must be one of {list(TASK_KINDS)}, got {name!r}")
    return TASK_KINDS[name]
