"""What chapter 4's and chapter 5's plans share: finding a study by name and checking a selection.

A plan (:class:`~thesislib.qd.studies.chapter4.Chapter4Plan`,
:class:`~thesislib.qd.studies.chapter5.Chapter5Plan`) is a scale and a tuple of
studies, each with a ``name``; the command line picks studies by name and
multiplies their budgets by a positive integer.
"""

from __future__ import annotations

__all__ = ["study_named", "chosen_names", "check_budget_factor"]


def study_named(studies, name: str, chapter: int):
    """The study of ``studies`` called ``name``; a ValueError lists the names there are."""
    for s in studies:
        if s.name == name:
            return s
    raise ValueError(f"chapter {chapter}'s plan has no study {name!r}; it has {', '.join(s.name for s in studies)}")


def chosen_names(studies, chosen, chapter: int, scale: str) -> list[str]:
    """The names in ``chosen`` (all of ``studies``' if ``None``), each checked to be a study there."""
    names = [s.name for s in studies]
    chosen = names if chosen is None else list(chosen)
    unknown = [n for n in chosen if n not in names]
    if unknown:
        raise ValueError(f"study {unknown[0]!r} is not in chapter {chapter}'s {scale} plan; it has {', '.join(names)}")
    return chosen


def check_budget_factor(budget_factor) -> int:
    """``budget_factor`` if it is a positive integer (a ValueError otherwise)."""
    if isinstance(budget_factor, bool) or not isinstance(budget_factor, int) or budget_factor < 1:
        raise ValueError(f"budget_factor must be a positive integer; got {budget_factor!r}")
    return budget_factor
