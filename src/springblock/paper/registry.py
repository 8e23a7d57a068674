"""The registry of ``springblock paper`` targets: what a recipe is, what it returns, how it registers.

A recipe is a function ``run(ctx) -> FigureOutput`` registered under a target name (``fig1a``,
..., ``fig9``, ``video1``..``video4``, ``reanalysis``) with :func:`register`; :data:`REGISTRY`
maps each name to its :class:`Experiment`. :mod:`springblock.paper.targets` imports every recipe
module and lists the targets in the paper's order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from springblock.paper.context import Context
from springblock.paper.verdicts import Check


@dataclass
class FigureOutput:
    """What a recipe made: its files and the claims it decided."""

    name: str
    files: list[Path] = field(default_factory=list)
    summary: str = ""
    checks: list[Check] = field(default_factory=list)


@dataclass(frozen=True)
class Experiment:
    """A target of ``springblock paper``: ``run(ctx)`` makes the figure (or video)."""

    name: str
    title: str
    run: Callable[[Context], FigureOutput]
    # "figure", "video", "study" (figures re-run under a variant: not in 'all') or "analysis"
    # (of data already made: runs nothing)
    kind: str = "figure"


REGISTRY: dict[str, Experiment] = {}


def register(name: str, title: str, kind: str = "figure"):
    """Decorator: register ``run(ctx)`` as the recipe of target ``name``."""

    def deco(fn):
        REGISTRY[name] = Experiment(name, title, fn, kind)
        return fn

    return deco
