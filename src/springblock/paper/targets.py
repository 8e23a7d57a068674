"""Every target of ``springblock paper``: the recipe modules, loaded on demand, in the paper's order.

The recipe modules register themselves (:func:`springblock.paper.registry.register`) when
imported; :func:`load_all` imports them (on demand: matplotlib and the recipes are not loaded for
``--help``), so that it is the only place that knows every recipe, and a recipe module imports the
registry, never this module. A new recipe is one module and one name in :func:`load_all`.
"""

from __future__ import annotations

import re

from springblock.paper.registry import REGISTRY, Experiment


def _natural(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def load_all() -> dict[str, Experiment]:
    """Import every recipe module and return the registry: the figures in the paper's order, the
    videos, the studies built on the figures (``sensitivity-<variant>``: hours at full size, not
    part of ``all``), then the analyses of data already made (``reanalysis``, ``sensitivity``,
    ``archive``)."""
    # imported for their registrations, in the paper's order
    from springblock.paper import (  # noqa: F401
        archive,
        fig1,
        fig1b_scan,
        fig2,
        fig2_relax,
        fig4,
        fig4_shapes,
        fig5,
        fig5_dip,
        fig7,
        fig9,
        reanalysis,
        sensitivity,
        videos,
    )

    kinds = ("figure", "video", "study", "analysis")
    order = sorted(REGISTRY.values(), key=lambda e: (kinds.index(e.kind), _natural(e.name)))
    return {e.name: e for e in order}


def figure_targets() -> list[str]:
    """The figure targets, in the paper's order (what ``springblock paper all`` makes)."""
    return [n for n, e in load_all().items() if e.kind == "figure"]


# Not ``videos()``: the recipe module ``springblock.paper.videos`` takes that name in the package
# once imported, and a function of the same name re-exported there would be shadowed by it.
def video_targets() -> list[str]:
    """The video targets (what ``springblock paper videos`` makes)."""
    return [n for n, e in load_all().items() if e.kind == "video"]
