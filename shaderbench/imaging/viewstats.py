"""What a view's display mapping needs from all of its pixels: ranges and counts (pure numpy).

The GPU computes these per block of texels (``resources/viewmap.glsl``, ``SB_STATS``) and
reads back only the blocks; :func:`combine_blocks` finishes the reduction and
:func:`choose_mapping` makes ``map_view``'s choices from it (``auto``'s mapping, heat's
automatic range), so that the GPU's display and the numpy one decide alike.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

__all__ = ["ViewStats", "choose_mapping", "combine_blocks", "scaled_counts", "view_label"]


@dataclass(frozen=True)
class ViewStats:
    """Ranges over a view's finite, reached pixels and its problem counts.

    ``lo``/``hi``: over every value channel of those pixels (0, 0 when there are none);
    ``scalar``: (min, max) of heat's scalar (the first channel, or the vector's length)
    over them, None when there are none. Counts are of pixels, as in ``MappedView``;
    ``exact`` is False when they come from a strided sample (estimates: ranges of the
    samples, counts scaled up).
    """

    lo: float
    hi: float
    scalar: tuple[float, float] | None
    nan: int
    inf: int
    negative: int
    not_reached: int
    exact: bool = True


def combine_blocks(ranges: np.ndarray, counts: np.ndarray, weight: int = 1) -> ViewStats:
    """Finish the GPU's reduction (``weight``: texels each sample stands for; > 1 makes the
    counts estimates and ``exact`` False).

    ranges : (h, w, 4) float32, per block (lo, hi, scalar min, scalar max); an empty block
        holds (+Inf, -Inf, +Inf, -Inf)
    counts : (h, w, 4) float32, per block the NaN, Inf, negative and not-reached pixels
    """
    r = np.asarray(ranges, dtype=np.float32).reshape(-1, 4)
    c = np.rint(np.asarray(counts, dtype=np.float64).reshape(-1, 4)).astype(np.int64).sum(axis=0)
    lo, hi = float(r[:, 0].min(initial=np.inf)), float(r[:, 1].max(initial=-np.inf))
    slo, shi = float(r[:, 2].min(initial=np.inf)), float(r[:, 3].max(initial=-np.inf))
    if not lo <= hi:  # no finite pixel
        lo = hi = 0.0
    scalar = (slo, shi) if slo <= shi else None
    c = c * weight
    n = (int(c[0]), int(c[1]), int(c[2]), int(c[3]))
    return ViewStats(lo, hi, scalar, *n, exact=weight == 1)


def scaled_counts(stats: ViewStats, factor: float) -> ViewStats:
    """``stats`` of a sample standing for ``factor`` times its pixels (a view shaded
    smaller): the counts scaled up, estimates (``exact`` False); the ranges are the
    sample's."""
    return replace(
        stats,
        nan=round(stats.nan * factor),
        inf=round(stats.inf * factor),
        negative=round(stats.negative * factor),
        not_reached=round(stats.not_reached * factor),
        exact=False,
    )


def choose_mapping(
    stats: ViewStats, mapping: str, value_range: tuple[float, float] | None = None
) -> tuple[str, tuple[float, float]]:
    """``map_view``'s choice: the mapping used (``auto`` resolved) and its range.

    ``auto`` is ``unit`` when every finite value lies in 0..1, ``signed`` in -1..1, ``heat``
    otherwise; heat's range is ``value_range`` or the scalar's (0..1 when no finite pixel).
    """
    chosen = mapping
    if mapping == "auto":
        if stats.lo >= 0.0 and stats.hi <= 1.0:
            chosen = "unit"
        elif stats.lo >= -1.0 and stats.hi <= 1.0:
            chosen = "signed"
        else:
            chosen = "heat"
    if chosen == "signed":
        return chosen, (-1.0, 1.0)
    if chosen in ("unit", "abs"):
        return chosen, (0.0, 1.0)
    if value_range is not None:
        return chosen, (float(value_range[0]), float(value_range[1]))
    return chosen, stats.scalar if stats.scalar is not None else (0.0, 1.0)


def view_label(mapping: str, value_range: tuple[float, float] | None) -> str:
    """``heat [0.1, 2.5]``: the mapping and its range, as the views grid shows them."""
    if value_range is None:
        return mapping
    lo, hi = value_range
    return f"{mapping} [{lo:.3g}, {hi:.3g}]"
