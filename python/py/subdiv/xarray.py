"""Refinement of xarray ``DataArray`` s, keeping dims, attrs and coordinates.

``subdiv.xarray.refine(arr, **keywords)`` refines ``arr.values`` with
:func:`subdiv.refine` (same keywords; ``all_levels`` is not taken) and
returns a ``DataArray`` with the same dims, name and attrs. The refined
dims are the first one (a curve) or the first two (``grid=True``); a
further dim holds the components and keeps its coordinate.

Coordinates of a refined dim come from where the library says each output
point sits (``Refined::axes``): output point ``i`` lies at input index
``t = origin + i·step``, and its coordinate is the input coordinate read
at ``t``, linearly between the two input points around it, and past the
first or the last input point linearly continued from the two end points.
So a uniform coordinate stays uniform with its step divided by the arity
``r^K``. Where ``t`` lies depends on the boundary (docs/python.md). Other
coordinates along a refined dim (not its own index) cannot be refined and
are dropped; coordinates of the other dims and scalar coordinates are kept.
"""

from __future__ import annotations

from typing import Any, List, Tuple

import numpy as np

from . import refine_and_report

__all__ = ["refine"]


def _at(coord: np.ndarray, t: np.ndarray, name: str) -> np.ndarray:
    """``coord`` (1D) read at fractional indices ``t``: linear between
    neighbours, linearly continued past the ends."""
    kind = coord.dtype.kind
    if kind == "M" or kind == "m":
        base = coord.astype("int64").astype(np.float64)
        return np.rint(_at(base, t, name)).astype("int64").astype(coord.dtype)
    if kind not in "iuf":
        raise ValueError(f"coordinate {name!r} is not numeric (dtype {coord.dtype}): it cannot be refined")
    c = coord.astype(np.float64)
    if c.size == 1:
        return np.full(t.shape, c[0])
    j = np.clip(np.floor(t).astype(np.int64), 0, c.size - 2)
    return c[j] + (t - j) * (c[j + 1] - c[j])


def refine(arr: Any, **kw: Any) -> Any:
    """``arr`` (an ``xarray.DataArray``) refined by :func:`subdiv.refine`
    with the keywords ``kw``, as a ``DataArray`` with the same dims, name
    and attrs and refined coordinates (see the module docs)."""
    import xarray as xr

    if not isinstance(arr, xr.DataArray):
        raise TypeError(f"subdiv.xarray.refine takes an xarray.DataArray, got {type(arr).__name__}")
    if kw.get("all_levels"):
        raise ValueError("invalid parameter all_levels: subdiv.xarray.refine returns the last level")
    if "out" in kw:
        raise ValueError("invalid parameter out: subdiv.xarray.refine returns a new DataArray")
    spatial = 2 if kw.get("grid") else 1
    if arr.ndim not in (spatial, spatial + 1):
        want = "2 or 3 dims (rows, cols[, components])" if spatial == 2 else "1 or 2 dims (points[, components])"
        raise ValueError(f"expected a DataArray of {want}, got dims {arr.dims}")
    axes: List[Tuple[float, float]] = []
    values, _used = refine_and_report(arr.values, _axes=axes, _stacklevel=3, **kw)
    refined = arr.dims[:spatial]
    coords = {}
    for name, c in arr.coords.items():
        on = set(c.dims) & set(refined)
        if not on:
            coords[name] = c
        elif c.dims == (name,) and name in refined:
            a = refined.index(name)
            origin, step = axes[a]
            t = origin + step * np.arange(values.shape[a], dtype=np.float64)
            coords[name] = xr.Variable((name,), _at(np.asarray(c.values), t, name), attrs=c.attrs)
    return xr.DataArray(values, dims=arr.dims, coords=coords, name=arr.name, attrs=dict(arr.attrs))
