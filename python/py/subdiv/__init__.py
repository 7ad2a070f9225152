"""subdiv: refinement of curves and grids by subdivision, numpy in and out.

The binary family P(m, n, mu) (and its bivariate form on grids), the ternary
4-point non-stationary interpolating scheme, and custom masks, refined on the
GPU (wgpu, f32), the fast multi-threaded CPU backend (f64) or the f64
reference. The keywords mirror ``subdiv refine``; every result and every
error comes from the Rust library, so Python and the command line agree.

>>> import numpy as np, subdiv
>>> subdiv.refine(np.array([1.0, 0, 0, 0]), backend="reference")[:4]
array([0.05 , 0.225, 0.45 , 0.55 ])

``subdiv.dask.refine`` refines dask arrays chunk by chunk (``pip install
'subdiv[dask]'``).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from fractions import Fraction
from numbers import Integral, Real
from typing import Any, Optional, Union

import numpy as np

from . import _subdiv

__all__ = ["refine", "refine_and_report", "analyze", "render", "gpu_info", "__version__"]
__version__ = _subdiv.__version__

Mask = Union[dict, str, "os.PathLike[str]", None]


def _mu_text(mu: Any) -> str:
    """μ as the exact text the library parses: a decimal or ``"p/q"``."""
    if isinstance(mu, bool):
        raise ValueError(f"invalid parameter mu = {mu!r}: give a number or a string like '1/10'")
    if isinstance(mu, str):
        return mu.strip()
    if isinstance(mu, Fraction):
        return f"{mu.numerator}/{mu.denominator}"
    if isinstance(mu, Integral):
        return str(int(mu))
    if isinstance(mu, Real):
        x = float(mu)
        if not math.isfinite(x):
            raise ValueError(f"invalid parameter mu = {x}: mu must be finite")
        # repr() is the shortest decimal that reads back as the same double.
        return repr(x)
    raise ValueError(f"invalid parameter mu = {mu!r}: give a number or a string like '1/10'")


def _mask_arg(mask: Mask) -> tuple[Optional[str], bool]:
    """(text or path, is_path) for the native call."""
    if mask is None:
        return None, False
    if isinstance(mask, dict):
        return json.dumps(mask), False
    if isinstance(mask, (str, os.PathLike)):
        return os.fspath(mask), True
    raise ValueError(
        f"invalid parameter mask = {type(mask).__name__}: give a dict in the JSON mask format or a path"
    )


def _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent):
    if not isinstance(scheme, str):
        raise ValueError(f"invalid parameter scheme = {scheme!r}: use 'binary', 'ternary' or 'custom'")
    if mask is not None and scheme == "binary":
        scheme = "custom"
    for name, v in (("m", m), ("n", n)):
        if isinstance(v, bool) or not isinstance(v, Integral) or v < 0:
            raise ValueError(f"invalid parameter {name} = {v!r}: a non-negative integer")
    beta0 = float(beta0)
    text, is_path = _mask_arg(mask)
    return (scheme, int(m), int(n), _mu_text(mu), beta0, text, is_path, bool(allow_nonconvergent))


def _levels_arg(levels) -> int:
    if isinstance(levels, bool) or not isinstance(levels, Integral) or levels < 0:
        raise ValueError(f"invalid parameter levels = {levels!r}: a non-negative integer")
    return int(levels)


def _as_input(data) -> np.ndarray:
    try:
        a = np.asarray(data)
    except Exception as e:  # ragged lists and the like
        raise ValueError(f"input data is not an array of numbers: {e}") from None
    if a.dtype.kind not in "fiub":
        raise ValueError(f"input data must be real numbers, got dtype {a.dtype}")
    # No copy when the array is already contiguous float64.
    return np.ascontiguousarray(a, dtype=np.float64)


def refine(
    data,
    *,
    scheme: str = "binary",
    m: int = 1,
    n: int = 0,
    mu: Union[float, str, Fraction] = "1/10",
    beta0: float = 6.0,
    mask: Mask = None,
    levels: int = 1,
    boundary: str = "periodic",
    grid: bool = False,
    backend: str = "auto",
    all_levels: bool = False,
    allow_nonconvergent: bool = False,
):
    """Refines a curve or a grid; returns float64 numpy arrays.

    ``data`` is a curve ``(N,)`` or ``(N, D)``, or with ``grid=True`` a grid
    ``(R, C)`` or ``(R, C, D)`` (``D = 1..4`` components). The result has the
    same layout. ``scheme`` is ``"binary"`` (P(m, n, mu); ``mu`` a float or an
    exact ``"p/q"`` string), ``"ternary"`` (``beta0``) or ``"custom"``
    (``mask``: a dict in the JSON mask format or a path to one). ``boundary``
    is ``periodic``, ``trim`` (``open``), ``extrapolate`` or ``reflect``.
    ``backend`` is ``auto`` (the GPU when an adapter opens, else the fast
    CPU backend), ``gpu`` (f32), ``cpu`` (fast f64) or ``reference`` (the f64
    oracle). With ``all_levels=True`` returns the list of levels 1..K.

    Bad input raises ``ValueError``, GPU failures ``RuntimeError``, each
    with the command line's message. The GIL is released while refining.
    """
    out, _used = refine_and_report(
        data,
        scheme=scheme,
        m=m,
        n=n,
        mu=mu,
        beta0=beta0,
        mask=mask,
        levels=levels,
        boundary=boundary,
        grid=grid,
        backend=backend,
        all_levels=all_levels,
        allow_nonconvergent=allow_nonconvergent,
    )
    return out


def refine_and_report(
    data,
    *,
    scheme="binary",
    m=1,
    n=0,
    mu="1/10",
    beta0=6.0,
    mask=None,
    levels=1,
    boundary="periodic",
    grid=False,
    backend="auto",
    all_levels=False,
    allow_nonconvergent=False,
):
    """:func:`refine`, returning ``(result, backend_used)``, where
    ``backend_used`` names what ran, e.g. ``"cpu (fast f64)"`` or
    ``"gpu (llvmpipe …)"``."""
    args = _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent)
    arr = _as_input(data)
    out, used = _subdiv.refine(
        arr, bool(grid), args, _levels_arg(levels), str(boundary), str(backend), bool(all_levels)
    )
    return (out if all_levels else out[0]), used


def _json_value(value: Any) -> Any:
    """A keyword's value as JSON takes it: paths as text, numpy scalars as
    numbers, anything else as its text (as the command line would read it)."""
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        return float(value)
    return str(value)


def _keywords(kw: dict, tmp: str) -> str:
    """The keywords as the JSON object the native call reads (the fields of
    the library's option struct), with ``None`` and ``False`` left out (the
    defaults), ``mu`` as its exact text, a ``mask`` dict and an ``input``
    array written to files in ``tmp``. Unknown keywords are refused there,
    by name."""
    out: dict = {}
    for key, value in kw.items():
        if value is None or value is False:
            continue
        if key == "mu":
            value = _mu_text(value)
        if key == "mask" and isinstance(value, dict):
            path = os.path.join(tmp, "mask.json")
            with open(path, "w", encoding="utf-8") as f:
                json.dump(value, f)
            value = path
        if key == "input" and not isinstance(value, (str, os.PathLike)):
            path = os.path.join(tmp, "input.csv")
            np.savetxt(path, np.asarray(value, dtype=np.float64), delimiter=",", fmt="%r")
            value = path
        out[key] = value
    return json.dumps(out, default=_json_value)


def analyze(**kw) -> dict:
    """``subdiv analyze --json`` as a dict (same keys).

    The keywords are the command's flags with ``_`` for ``-`` (the fields
    of the library's ``AnalyzeRequest``): ``scheme``, ``m``, ``n``, ``mu``
    (float or exact ``"p/q"``), ``beta0``, ``mask`` (dict or path),
    ``grid``, ``levels``, ``input`` (path or array of values),
    ``sweep_mu="lo:hi:step"``, ``max_l``, ``work_budget``, ``paper``,
    ``claims``, ``allow_nonconvergent``; ``True`` turns a switch on. Each
    takes what its flag takes (text, or a number). An unknown keyword or a
    bad value raises ``ValueError`` naming the keyword.
    """
    kw.pop("json", None)
    tmp = tempfile.mkdtemp(prefix="subdiv-analyze-")
    try:
        text = _subdiv.analyze_json(_keywords(kw, tmp))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return json.loads(text)


def render(
    data,
    *,
    output=None,
    scheme: str = "binary",
    m: int = 1,
    n: int = 0,
    mu="1/10",
    beta0: float = 6.0,
    mask: Mask = None,
    levels: int = 1,
    boundary: str = "periodic",
    grid: bool = False,
    backend: str = "auto",
    allow_nonconvergent: bool = False,
    **flags,
):
    """``subdiv render``: refines ``data`` (keywords as :func:`refine`) and
    draws it — a surface through the GPU render pipeline (``grid=True``;
    needs a GPU adapter, e.g. lavapipe) or a curve plot.

    With ``output=None`` returns the PNG's bytes; with a path, writes it
    there and returns ``None``. The other keywords are the command's picture
    flags with ``_`` for ``-`` (the fields of the library's
    ``RenderOptions``): ``size="800x600"``, ``azimuth``, ``elevation``,
    ``colormap=True`` (or ``"viridis"``), ``control_net=True``,
    ``overlay=["P(1,1,1/10)", "T(6)"]``, ``overlay_mu="0,0.05"``,
    ``spacing``, ``origin``, ``title``, ``no_axes=True``,
    ``mesh="surface.ply"``. An unknown keyword or a bad value raises
    ``ValueError`` naming the keyword.
    """
    args = _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent)
    tmp = tempfile.mkdtemp(prefix="subdiv-render-")
    try:
        target = os.path.join(tmp, "picture.png") if output is None else os.fspath(output)
        options = _keywords({**flags, "output": target}, tmp)
        _subdiv.render(
            _as_input(data), bool(grid), args, _levels_arg(levels), str(boundary), str(backend), options
        )
        if output is None:
            with open(target, "rb") as f:
                return f.read()
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def gpu_info() -> Optional[str]:
    """The GPU adapter and its limits, or ``None`` when no adapter opens."""
    return _subdiv.gpu_info()
