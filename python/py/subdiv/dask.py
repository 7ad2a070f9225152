"""Refinement of dask arrays, chunk by chunk (``pip install 'subdiv[dask]'``).

The job is planned once for the whole array (its true shape), so boundary
rules apply only at the array's real edges. The output is split into blocks
(see ``out_chunks`` below). For each output block the plan gives the input window its level groups
reach (the halo, per axis); the task reads that window — from the chunk and
as many neighbours as the halo spans, modulo the length for ``periodic`` —
and refines the block on the fast CPU backend. Blocks are independent, so
any scheduler (threads, processes, a ``distributed`` cluster) runs them in
any order, and ``to_zarr`` writes results larger than memory block by block.
The result equals :func:`subdiv.refine` on the whole array; chunks smaller
than the halo are allowed (their windows span several chunks).

float64 input refines in f64; float32 input refines in f32 (half the memory
and traffic) and stays float32; ``dtype=`` overrides. The values are those
of :func:`subdiv.refine` with ``backend="cpu"`` and the same dtype, bit for
bit.

The output's chunks are regular blocks of about 128 MiB by default (equal
sizes along each axis, the last one the remainder, the components axis
whole), so ``to_zarr`` writes them without rechunking; ``out_chunks=``
chooses them instead (anything ``dask.array.core.normalize_chunks`` takes
for the output's shape: a block size, a size per axis, explicit sizes per
axis, ``"auto"``), or ``"input"``: the blocks that line up with the
input's chunks, input chunk ``[a, b)`` owning the output indices
``[o(a), o(b))`` with ``o(x) = round(x · N_out / N_in)`` (exactly
``r^K · x`` for ``periodic``; irregular for the other boundaries). Each
output block reads the input window its own range needs, whatever the
input's chunks.
"""

from __future__ import annotations

import functools
import math
from typing import Any, List, Sequence, Tuple

import numpy as np

from . import _levels_arg, _result_dtype, _scheme_args, _subdiv, _warn_if_divergent

__all__ = ["refine", "plan_blocks"]

Box = List[Tuple[int, int]]


@functools.lru_cache(maxsize=32)
def _plan(shape: Tuple[int, ...], dim: int, args: tuple, levels: int, boundary: str):
    # Planning is cheap, and the plan itself does not pickle: each process
    # builds its own from these plain values and keeps it for every chunk.
    return _subdiv.Plan(list(shape), dim, args, levels, boundary)


def _refine_block(shape, dim, args, levels, boundary, out_box, window):
    plan = _plan(shape, dim, args, levels, boundary)
    return plan.refine_block([tuple(w) for w in out_box], np.ascontiguousarray(window))


def _out_cuts(chunks: Sequence[int], n_in: int, n_out: int) -> List[int]:
    """Output cut points per input cut point, strictly increasing, 0 … n_out."""
    cuts = [0]
    acc = 0
    for c in chunks[:-1]:
        acc += c
        o = (acc * n_out + n_in // 2) // n_in
        if cuts[-1] < o < n_out:
            cuts.append(o)
    cuts.append(n_out)
    return cuts


def plan_blocks(shape, dim, chunks, *, levels=1, boundary="periodic", **scheme_kw) -> dict:
    """The block layout of :func:`refine` with ``out_chunks="input"``, for
    inspection: the output shape, per axis the output cut points, and for
    every output range its inclusive input window."""
    args = _scheme_args(**_scheme_defaults(scheme_kw))
    plan = _plan(tuple(shape), dim, args, _levels_arg(levels), boundary)
    out_shape = plan.output_shape()
    axes = []
    for a, n_in in enumerate(shape):
        cuts = _out_cuts(chunks[a], n_in, out_shape[a])
        wins = [_window(plan, len(shape), a, (cuts[k], cuts[k + 1] - 1)) for k in range(len(cuts) - 1)]
        axes.append({"cuts": cuts, "windows": wins})
    return {"output_shape": out_shape, "axes": axes, "wraps": plan.wraps()}


def _scheme_defaults(kw: dict) -> dict:
    d = dict(scheme="binary", m=1, n=0, mu="1/10", beta0=6.0, mask=None, allow_nonconvergent=False)
    unknown = set(kw) - set(d)
    if unknown:
        raise TypeError(f"unexpected keyword(s): {', '.join(sorted(unknown))}")
    d.update(kw)
    return d


def _window(plan, ndim: int, axis: int, rng: Tuple[int, int]) -> Tuple[int, int]:
    # Windows are per axis; the other axes' ranges do not matter.
    box = [(0, 0)] * ndim
    box[axis] = rng
    return tuple(plan.input_window(box)[axis])


def _take(x, axis: int, win: Tuple[int, int], n: int):
    lo, hi = win
    if 0 <= lo and hi < n:
        index = [slice(None)] * x.ndim
        index[axis] = slice(lo, hi + 1)
        return x[tuple(index)]
    # A periodic window past an end: read it modulo the length.
    index = [slice(None)] * x.ndim
    index[axis] = np.arange(lo, hi + 1) % n
    return x[tuple(index)]


def refine(
    darr,
    *,
    scheme: str = "binary",
    m: int = 1,
    n: int = 0,
    mu: Any = "1/10",
    beta0: float = 6.0,
    mask=None,
    levels: int = 1,
    boundary: str = "periodic",
    grid: bool = False,
    backend: str = "auto",
    all_levels: bool = False,
    allow_nonconvergent: bool = False,
    dtype=None,
    out_chunks=None,
):
    """A lazy dask array: ``darr`` refined chunk by chunk (see the module docs).

    Same keywords as :func:`subdiv.refine`. Blocks run on the fast CPU
    backend in every worker (``backend`` may be ``"auto"`` or ``"cpu"``).
    ``out_chunks`` chooses the output chunks (default: regular blocks of
    about 128 MiB, which ``to_zarr`` writes as they are). With ``all_levels=True`` returns a list of lazy arrays,
    levels 1..K. The shape, the components axis (D = 1..4) and the chunk
    sizes (they must be known) are checked here, when the graph is built,
    and a divergent scheme warns here (:class:`subdiv.DivergenceWarning`).
    """
    import dask
    import dask.array as da

    if backend not in ("auto", "cpu"):
        raise ValueError(
            f"invalid parameter backend = {backend}: the Dask path refines each block on the "
            "fast CPU backend of its worker; use backend='cpu' (or 'auto')"
        )
    args = _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent)
    levels = _levels_arg(levels)
    _warn_if_divergent(args, levels, 3)
    darr = da.asarray(darr)
    if darr.dtype.kind not in "fiub":
        raise ValueError(f"input data must be real numbers, got dtype {darr.dtype}")
    if any(math.isnan(c) for axis in darr.chunks for c in axis):
        raise ValueError(
            "the dask array's chunk sizes are unknown (NaN); call darr.compute_chunk_sizes() "
            "(or build it with known chunks) before subdiv.dask.refine"
        )
    dtype = _result_dtype(darr, dtype).type
    darr = darr.astype(dtype)
    spatial = 2 if grid else 1
    if darr.ndim not in (spatial, spatial + 1):
        want = "(R, C) or (R, C, D)" if grid else "(N,) or (N, D); pass grid=True for a grid"
        raise ValueError(f"expected an array of shape {want}, got {darr.shape}")
    shape = tuple(int(s) for s in darr.shape[:spatial])
    dim = int(darr.shape[spatial]) if darr.ndim > spatial else 1
    if not 1 <= dim <= 4:
        hint = (
            f"; pass grid=True to refine it as a {shape[0]}×{dim} grid"
            if not grid and darr.ndim == 2
            else ""
        )
        raise ValueError(
            f"the last axis holds a point's components, D = 1..4, got shape {darr.shape}{hint}"
        )
    if darr.ndim > spatial and len(darr.chunks[spatial]) > 1:
        # Components belong together: one chunk along the last axis.
        darr = darr.rechunk({spatial: -1})
    boundary = str(boundary)
    if all_levels:
        return [
            _refine_levels(darr, shape, dim, args, k, boundary, spatial, dtype, out_chunks, dask, da)
            for k in range(1, levels + 1)
        ]
    return _refine_levels(darr, shape, dim, args, levels, boundary, spatial, dtype, out_chunks, dask, da)


# The default output block: about this many bytes (dask's own default chunk size).
DEFAULT_BLOCK_BYTES = 128 * 2**20


def _default_chunks(spatial: int, tail: tuple):
    """Regular output chunks of about :data:`DEFAULT_BLOCK_BYTES` (dask's
    ``"auto"`` with that limit: equal sizes along each axis, the last chunk
    the remainder), with the components axis whole: ``to_zarr`` writes
    such chunks as they are."""
    from dask.array.core import normalize_chunks

    auto = ("auto",) * spatial + ((-1,) if tail else ())
    return functools.partial(normalize_chunks, auto, limit=DEFAULT_BLOCK_BYTES)


def _chosen_cuts(out_chunks, out_shape, spatial: int, tail: tuple, dtype) -> List[List[int]]:
    """Output cut points per axis from ``out_chunks`` (checked here)."""
    from dask.array.core import normalize_chunks

    full = tuple(out_shape) + tail
    if isinstance(out_chunks, functools.partial):  # the default
        chunks = out_chunks(shape=full, dtype=dtype)
        return [[0] + [int(x) for x in np.cumsum(chunks[a])] for a in range(spatial)]
    given = out_chunks
    if isinstance(given, (tuple, list)) and len(given) == spatial and tail:
        given = tuple(given) + (-1,)
    try:
        chunks = normalize_chunks(given, shape=full, dtype=dtype)
    except Exception as e:
        raise ValueError(f"invalid parameter out_chunks = {out_chunks!r} for an output of shape {full}: {e}") from None
    if tail and len(chunks[spatial]) > 1:
        raise ValueError(
            f"invalid parameter out_chunks = {out_chunks!r}: the components axis (D = {tail[0]}) "
            "is one chunk"
        )
    cuts = []
    for a in range(spatial):
        c = [0]
        for size in chunks[a]:
            c.append(c[-1] + int(size))
        cuts.append(c)
    return cuts


def _refine_levels(darr, shape, dim, args, levels, boundary, spatial, dtype, out_chunks, dask, da):
    # Plan here, in the client, so that a bad job fails now with its message.
    plan = _plan(shape, dim, args, levels, boundary)
    out_shape = plan.output_shape()
    tail = (dim,) if darr.ndim > spatial else ()
    if isinstance(out_chunks, str) and out_chunks == "input":
        cuts = [_out_cuts(darr.chunks[a], shape[a], out_shape[a]) for a in range(spatial)]
    else:
        if out_chunks is None:
            out_chunks = _default_chunks(spatial, tail)
        cuts = _chosen_cuts(out_chunks, out_shape, spatial, tail, dtype)
    ranges = [[(c[k], c[k + 1] - 1) for k in range(len(c) - 1)] for c in cuts]
    wins = [[_window(plan, spatial, a, r) for r in ranges[a]] for a in range(spatial)]
    task = dask.delayed(_refine_block, pure=True)

    def block(idx: Tuple[int, ...]):
        piece = darr
        for a, k in enumerate(idx):
            piece = _take(piece, a, wins[a][k], shape[a])
        box = [ranges[a][k] for a, k in enumerate(idx)]
        bshape = tuple(r[1] - r[0] + 1 for r in box) + tail
        t = task(shape, dim, args, levels, boundary, box, piece)
        return da.from_delayed(t, shape=bshape, dtype=dtype)

    if spatial == 1:
        return da.concatenate([block((k,)) for k in range(len(ranges[0]))], axis=0)
    rows = [
        da.concatenate([block((i, j)) for j in range(len(ranges[1]))], axis=1)
        for i in range(len(ranges[0]))
    ]
    return da.concatenate(rows, axis=0)
