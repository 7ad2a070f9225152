# Type stub of the subdiv package (the signatures of subdiv/__init__.py).
import os
from fractions import Fraction
from typing import Any, Callable, Dict, List, Literal, Optional, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

from . import dask as dask
from . import xarray as xarray

__version__: str

Mask = Union[Dict[str, Any], str, os.PathLike[str], None]
Mu = Union[float, int, str, Fraction]
Scheme = Literal["binary", "ternary", "custom"]
BoundaryName = Literal["periodic", "trim", "open", "extrapolate", "reflect"]
BackendName = Literal["auto", "cpu", "gpu", "reference", "ref"]
DType = Union[type[np.float32], type[np.float64], np.dtype[Any], str, None]
Array = npt.NDArray[Any]

class PrecisionWarning(UserWarning): ...
class DivergenceWarning(UserWarning): ...

Budget = Union[int, float, str, None]
Progress = Union[Callable[[int, int], object], bool, None]
Out = Union[Array, str, os.PathLike[str], None]

class BackendUsed(str):
    backend: str
    precision: str
    def __new__(cls, words: str, backend: str, precision: str) -> BackendUsed: ...

class Picture(bytes):
    def _repr_png_(self) -> bytes: ...

@overload
def refine(
    data: npt.ArrayLike,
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
    backend: Optional[BackendName] = ...,
    all_levels: Literal[False] = ...,
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out: Out = ...,
    memory_budget: Budget = ...,
    progress: Progress = ...,
) -> Array: ...
@overload
def refine(
    data: npt.ArrayLike,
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
    backend: Optional[BackendName] = ...,
    all_levels: Literal[True],
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out: None = ...,
    memory_budget: Budget = ...,
    progress: Progress = ...,
) -> List[Array]: ...
@overload
def refine_and_report(
    data: npt.ArrayLike,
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
    backend: Optional[BackendName] = ...,
    all_levels: Literal[False] = ...,
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out: Out = ...,
    memory_budget: Budget = ...,
    progress: Progress = ...,
) -> Tuple[Array, BackendUsed]: ...
@overload
def refine_and_report(
    data: npt.ArrayLike,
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
    backend: Optional[BackendName] = ...,
    all_levels: Literal[True],
    allow_nonconvergent: bool = ...,
    dtype: DType = ...,
    out: None = ...,
    memory_budget: Budget = ...,
    progress: Progress = ...,
) -> Tuple[List[Array], BackendUsed]: ...
def analyze(**kw: Any) -> Dict[str, Any]: ...
@overload
def render(
    data: npt.ArrayLike,
    *,
    output: None = ...,
    scheme: Scheme = ...,
    m: int = ...,
    n: int = ...,
    mu: Mu = ...,
    beta0: float = ...,
    mask: Mask = ...,
    levels: int = ...,
    boundary: BoundaryName = ...,
    grid: bool = ...,
    backend: Optional[BackendName] = ...,
    allow_nonconvergent: bool = ...,
    **flags: Any,
) -> Picture: ...
@overload
def render(
    data: npt.ArrayLike,
    *,
    output: Union[str, os.PathLike[str]],
    scheme: Scheme = ...,
    m: int = ...,
    n: int = ...,
    mu: Mu = ...,
    beta0: float = ...,
    mask: Mask = ...,
    levels: int = ...,
    boundary: BoundaryName = ...,
    grid: bool = ...,
    backend: Optional[BackendName] = ...,
    allow_nonconvergent: bool = ...,
    **flags: Any,
) -> None: ...
def gpu_info() -> Optional[str]: ...
