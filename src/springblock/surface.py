"""Contact masks: which blocks touch the rigid plane.

A surface is a boolean array ``contact`` of shape (nx, ny), indexed ``[i, j]`` with ``i`` along x and
``j`` along y as in the paper. Blocks outside the contact feel no friction and no normal force;
the total load F_N is shared evenly by the contact blocks.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError


def smooth(nx: int, ny: int) -> np.ndarray:
    """The non-patterned surface: every block in contact."""
    return np.ones((nx, ny), dtype=bool)


def check_mask(contact, nx: int, ny: int) -> np.ndarray:
    """Validate a contact mask for an nx x ny mesh and return it as a C-contiguous bool array."""
    if contact is None:
        return smooth(nx, ny)
    a = np.asarray(contact)
    if a.shape != (nx, ny):
        raise ConfigError("surface", f"contact mask has shape {a.shape}, the mesh needs (nx, ny) = ({nx}, {ny})")
    if a.dtype != bool:
        if not np.issubdtype(a.dtype, np.number) or not np.all(np.isin(a, (0, 1))):
            raise ConfigError("surface", "contact mask must be boolean (or 0/1)")
        a = a.astype(bool)
    if not a.any():
        raise ConfigError("surface", "contact mask has no contact block; at least one is needed")
    return np.ascontiguousarray(a)


def contact_fraction(contact: np.ndarray) -> float:
    """Fraction of the blocks in contact, S / S_tot."""
    return float(np.count_nonzero(contact)) / contact.size


def from_spec(spec, nx: int, ny: int) -> np.ndarray:
    """Contact mask from a ``[surface]`` table of a config (or a bare pattern name).

    ``None``, ``{}``, ``"smooth"`` and ``{"pattern": "smooth"}`` give the smooth surface.
    """
    if spec is None:
        return smooth(nx, ny)
    if isinstance(spec, str):
        spec = {"pattern": spec}
    if not isinstance(spec, dict):
        raise ConfigError("surface", f"expected a table or a pattern name, got {spec!r}")
    spec = dict(spec)
    pattern = spec.pop("pattern", "smooth")
    if pattern == "smooth":
        if spec:
            raise ConfigError(f"surface.{next(iter(spec))}", "unknown key for pattern 'smooth'")
        return smooth(nx, ny)
    raise ConfigError("surface.pattern", f"unknown pattern {pattern!r}; allowed: smooth")
