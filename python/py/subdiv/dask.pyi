# Type stub of subdiv.dask (the signatures of subdiv/dask.py).
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import dask.array

from . import BoundaryName, DType, Mask, Mu, Scheme

Chunks = Union[int, str, Sequence[Any], None]

@overload
def refine(
    darr: Any,
    *,
    scheme: Scheme = ...,
    m: int = ...,
    n: int = ...,
    mu: Mu = ...,
    beta0: float = ...,
    mask: Mask = ...,
    levels: int = ...,
    boundary: BoundaryName = ...,
    grid: bool = ...,
    backend: Literal["auto", "cpu"] = ...,
    all_levels: Literal[False] = ...,
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out_chunks: Chunks = ...,
) -> dask.array.Array: ...
@overload
def refine(
    darr: Any,
    *,
    scheme: Scheme = ...,
    m: int = ...,
    n: int = ...,
    mu: Mu = ...,
    beta0: float = ...,
    mask: Mask = ...,
    levels: int = ...,
    boundary: BoundaryName = ...,
    grid: bool = ...,
    backend: Literal["auto", "cpu"] = ...,
    all_levels: Literal[True],
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out_chunks: Chunks = ...,
) -> List[dask.array.Array]: ...
def plan_blocks(
    shape: Sequence[int],
    dim: int,
    chunks: Sequence[Sequence[int]],
    *,
    levels: int = ...,
    boundary: BoundaryName = ...,
    **scheme_kw: Any,
) -> Dict[str, Any]: ...
