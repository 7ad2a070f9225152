"""subdiv: refinement of curves and grids by subdivision, numpy in and out.

The binary family P(m, n, mu) (and its bivariate form on grids), the ternary
4-point non-stationary interpolating scheme, and custom masks, refined on the
fast multi-threaded CPU backend (f64, or f32 for float32 data), the GPU
(wgpu, f32) or the f64 reference. The keywords mirror ``subdiv refine``;
every result and every error comes from the Rust library, so Python and the
command line agree.

>>> import numpy as np, subdiv
>>> subdiv.refine(np.array([1.0, 0, 0, 0]), backend="reference")[:4]
array([0.05 , 0.225, 0.45 , 0.55 ])

``subdiv.dask.refine`` refines dask arrays chunk by chunk (``pip install
'subdiv[dask]'``).
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import sys
import tempfile
import time
import warnings
from fractions import Fraction
from numbers import Integral, Real
from typing import Any, Optional, Union

import numpy as np

from . import _subdiv

__all__ = [
    "refine",
    "refine_and_report",
    "analyze",
    "render",
    "gpu_info",
    "BackendUsed",
    "PrecisionWarning",
    "DivergenceWarning",
    "Picture",
    "__version__",
]
__version__ = _subdiv.__version__

Mask = Union[dict, str, "os.PathLike[str]", None]

# The most levels a job may ask for before any size check: far beyond every
# output limit (each level multiplies the points by the arity, 2 or 3).
_MAX_LEVELS = 2**32
_MAX_INDEX = 2**32 - 1


class PrecisionWarning(UserWarning):
    """A float64 result was computed in f32 (on the GPU): about 7 significant
    digits, not 16. Pass ``backend="cpu"`` for f64, or float32 data (or
    ``dtype=np.float32``) to ask for f32 results."""


class DivergenceWarning(UserWarning):
    """The scheme diverges (``analyze`` proves its limit is no continuous
    function), so refining it many levels grows the values without bound.
    Refining goes on; silence it as any warning, e.g.
    ``warnings.simplefilter("ignore", subdiv.DivergenceWarning)``."""


class BackendUsed(str):
    """What refined a result, as the command line prints it (e.g.
    ``"cpu (fast f64)"`` or ``"gpu (llvmpipe …)"``), with its parts:
    ``backend`` (``"cpu"``, ``"gpu"`` or ``"reference"``) and ``precision``
    (``"f32"`` or ``"f64"``, what the values were computed in)."""

    backend: str
    precision: str

    def __new__(cls, words: str, backend: str, precision: str) -> "BackendUsed":
        self = super().__new__(cls, words)
        self.backend = backend
        self.precision = precision
        return self

    def __reduce__(self):
        return (BackendUsed, (str(self), self.backend, self.precision))


class Picture(bytes):
    """A PNG picture: its bytes (``bytes(picture)``) that notebooks show
    (``_repr_png_``)."""

    def _repr_png_(self) -> bytes:
        return bytes(self)


def __getattr__(name: str):
    # `subdiv.dask` and `subdiv.xarray` without importing them first (they
    # import dask and xarray only when used).
    if name in ("dask", "xarray"):
        import importlib

        return importlib.import_module("." + name, __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


def _must_exist(name: str, path) -> None:
    """``FileNotFoundError`` naming the keyword when ``path`` is no file."""
    p = os.fspath(path)
    if not os.path.exists(p):
        raise FileNotFoundError(errno.ENOENT, f"no such file for keyword {name}", p)


def _mask_arg(mask: Mask) -> tuple:
    """(text or path, is_path) for the native call."""
    if mask is None:
        return None, False
    if isinstance(mask, dict):
        return json.dumps(mask), False
    if isinstance(mask, (str, os.PathLike)):
        _must_exist("mask", mask)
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
        if v > _MAX_INDEX:
            raise ValueError(f"invalid parameter {name} = {v!r}: at most {_MAX_INDEX}")
    if isinstance(beta0, bool) or not isinstance(beta0, Real):
        raise TypeError(f"invalid parameter beta0 = {beta0!r}: a real number")
    try:
        beta0 = float(beta0)
    except OverflowError:
        raise ValueError(f"invalid parameter beta0 = {beta0!r}: beyond the range of a float") from None
    text, is_path = _mask_arg(mask)
    return (scheme, int(m), int(n), _mu_text(mu), beta0, text, is_path, bool(allow_nonconvergent))


def _levels_arg(levels) -> int:
    if isinstance(levels, bool) or not isinstance(levels, Integral) or levels < 0:
        raise ValueError(f"invalid parameter levels = {levels!r}: a non-negative integer")
    if levels > _MAX_LEVELS:
        raise ValueError(
            f"invalid parameter levels = {levels!r}: far too many levels (each multiplies the "
            "points by the scheme's arity); at most a few dozen fit any size limit"
        )
    return int(levels)


def _backend_arg(backend) -> str:
    """The backend keyword, or with ``None`` the ``SUBDIV_BACKEND``
    environment variable (as the command line reads it), else ``auto``."""
    if backend is None:
        env = os.environ.get("SUBDIV_BACKEND", "").strip()
        if not env:
            return "auto"
        if env.lower() not in ("auto", "cpu", "gpu", "reference", "ref"):
            raise ValueError(
                f"invalid value SUBDIV_BACKEND={env!r} in the environment: use cpu, gpu, auto or reference"
            )
        return env
    if not isinstance(backend, str):
        raise TypeError(f"invalid parameter backend = {backend!r}: a string (cpu, gpu, auto or reference)")
    return backend


def _result_dtype(a: np.ndarray, dtype) -> np.dtype:
    """float32 data stay float32, everything else (integers, booleans,
    float16, float64) becomes float64, as numpy promotes; ``dtype``
    overrides (float32 or float64 only)."""
    if dtype is None:
        return np.dtype(np.float32) if a.dtype == np.float32 else np.dtype(np.float64)
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise TypeError(f"invalid parameter dtype = {dtype!r}: np.float32 or np.float64") from None
    if dt not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ValueError(f"invalid parameter dtype = {dtype!r}: np.float32 or np.float64")
    return dt


def _as_input(data, dtype=None) -> np.ndarray:
    """The data as a contiguous float32 or float64 array (the result's
    dtype, see :func:`_result_dtype`), without a copy when it already is."""
    try:
        a = np.asarray(data)
    except Exception as e:  # ragged lists and the like
        raise ValueError(f"input data is not an array of numbers: {e}") from None
    if a.dtype.kind not in "fiub":
        raise ValueError(f"input data must be real numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=_result_dtype(a, dtype))


def _check_out(out, shape: tuple, dtype: np.dtype) -> np.ndarray:
    """``out`` if it is a writable ndarray (an ``np.memmap`` too) of the
    result's ``shape`` and ``dtype``; else ``ValueError`` naming ``out``."""
    if not isinstance(out, np.ndarray):
        raise TypeError(f"invalid parameter out: a numpy array (or np.memmap), got {type(out).__name__}")
    if tuple(out.shape) != tuple(shape):
        raise ValueError(f"invalid parameter out: the result has shape {tuple(shape)}, out has {out.shape}")
    if out.dtype != dtype:
        raise ValueError(f"invalid parameter out: the result has dtype {dtype}, out has {out.dtype}")
    if not out.flags.writeable:
        raise ValueError("invalid parameter out: the array is read-only")
    return out


def _budget_arg(memory_budget) -> Optional[int]:
    """``memory_budget`` in bytes: a positive integer, or text with a unit
    (``"512MiB"``, ``"2GiB"``, ``"64MB"``, ``"1e9"``)."""
    if memory_budget is None:
        return None
    if isinstance(memory_budget, str):
        text = memory_budget.strip().replace(" ", "")
        units = {"": 1, "b": 1, "k": 2**10, "kib": 2**10, "kb": 10**3, "m": 2**20, "mib": 2**20,
                 "mb": 10**6, "g": 2**30, "gib": 2**30, "gb": 10**9, "t": 2**40, "tib": 2**40, "tb": 10**12}
        num = text.rstrip("KMGTiBkmgtib")
        unit = text[len(num):].lower()
        try:
            value = float(num) * units[unit]
        except (ValueError, KeyError):
            raise ValueError(
                f"invalid parameter memory_budget = {memory_budget!r}: bytes, as a number or "
                "with a unit such as '512MiB' or '2GiB'"
            ) from None
    elif isinstance(memory_budget, bool) or not isinstance(memory_budget, Real):
        raise TypeError(f"invalid parameter memory_budget = {memory_budget!r}: a number of bytes")
    else:
        value = float(memory_budget)
    if not math.isfinite(value) or value < 1 or value >= 2**64:
        raise ValueError(f"invalid parameter memory_budget = {memory_budget!r}: at least 1 byte, below 2**64")
    return int(value)


class _Bar:
    """``progress=True``: one line on stderr, redrawn as the bands go."""

    def __init__(self) -> None:
        self.last = -1.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.last < 0.1:
            return
        self.last = now
        width = 30
        fill = width * done // max(total, 1)
        sys.stderr.write(f"\rsubdiv: [{'=' * fill}{' ' * (width - fill)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _progress_arg(progress):
    if progress is None or progress is False:
        return None
    if progress is True:
        return _Bar()
    if not callable(progress):
        raise TypeError(f"invalid parameter progress = {progress!r}: a callable (done, total), or True")
    return progress


# The process that opened the GPU (or asked `auto` to look for one): a
# forked child inherits the GPU context but not the driver's threads, so
# it must not touch it (it would hang).
_gpu_pid: Optional[int] = None


def _gpu_for_this_process(backend: str) -> str:
    """``backend``, unless this process is a fork of one that opened the
    GPU: then ``auto`` runs on the CPU and ``gpu`` raises ``RuntimeError``
    at once (the inherited GPU context cannot work in a forked child)."""
    global _gpu_pid
    b = backend.lower()
    if b not in ("auto", "gpu"):
        return backend
    if _gpu_pid is not None and _gpu_pid != os.getpid():
        if b == "auto":
            return "cpu"
        raise RuntimeError(
            f"backend='gpu' in a forked child: the GPU was opened in process {_gpu_pid} before "
            "this process was forked, and a forked child cannot use it. Start workers with "
            "multiprocessing's 'spawn' or 'forkserver' method, or pass backend='cpu'"
        )
    _gpu_pid = os.getpid()
    return backend


def _warn_if_divergent(args: tuple, levels: int, stacklevel: int) -> None:
    """:class:`DivergenceWarning` when ``analyze`` proves the scheme
    divergent and more than a few levels are asked for."""
    scheme, m, n, mu, _beta0, _mask, _is_path, _allow = args
    if levels < 4 or scheme != "binary":
        return
    try:
        verdict = _subdiv.diverges(m, n, mu)
    except Exception:  # the refinement names a bad scheme itself
        return
    if verdict:
        warnings.warn(
            f"P({m},{n},{mu}) does not converge ({verdict}): {levels} levels grow the data's "
            "differences level by level (filter subdiv.DivergenceWarning to silence this)",
            DivergenceWarning,
            stacklevel=stacklevel,
        )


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
    backend: Optional[str] = None,
    all_levels: bool = False,
    allow_nonconvergent: bool = False,
    dtype=None,
    out=None,
    memory_budget=None,
    progress=None,
):
    """Refines a curve or a grid; returns numpy arrays.

    ``data`` is a curve ``(N,)`` or ``(N, D)``, or with ``grid=True`` a grid
    ``(R, C)`` or ``(R, C, D)`` (``D = 1..4`` components, last axis). The
    result has the same layout: a curve of ``N`` points becomes ``2N``
    (``periodic``, binary schemes; ``3N`` ternary) and a grid refines along
    both axes. ``scheme`` is ``"binary"`` (P(m, n, mu); ``mu`` a float or an
    exact ``"p/q"`` string), ``"ternary"`` (``beta0``) or ``"custom"``
    (``mask``: a dict in the JSON mask format or a path to one).

    ``boundary`` (the names of ``numpy.pad`` and ``scipy.ndimage`` in
    brackets): ``periodic`` (numpy ``wrap``, scipy ``wrap`` / ``grid-wrap``),
    ``trim`` (alias ``open``: only fully determined outputs, no padding),
    ``extrapolate`` (linear ghost points, the input's extent kept) or
    ``reflect`` (mirrored about the end samples, which are not repeated:
    numpy ``reflect``, scipy ``mirror``).

    ``backend``: ``"auto"`` (a hardware GPU when one opens, else the fast CPU
    backend; a software adapter such as lavapipe is never chosen), ``"cpu"``
    (fast, f64 or f32), ``"gpu"`` (f32, any adapter) or ``"reference"`` (the
    f64 oracle); ``None`` reads ``SUBDIV_BACKEND`` from the environment, as
    the command line does, else ``"auto"``. In a process forked after the
    GPU was opened, ``auto`` runs on the CPU and ``gpu`` raises
    ``RuntimeError`` (use the ``spawn`` start method for GPU workers).

    Dtypes: float32 data give float32 results (computed in f32 on the CPU
    backend), everything else float64 (integers are promoted, as numpy
    does); ``dtype=np.float32`` or ``np.float64`` overrides. A float64
    result computed in f32 (on the GPU) warns with :class:`PrecisionWarning`.
    :func:`refine_and_report` also says which backend ran, in which
    precision.

    Memory: the last level is written band by band straight into the
    result's memory, so a refinement holds little more than its input and
    output. ``out``: an array (or ``np.memmap``) of the result's shape and
    dtype to write into (returned), or a path ending in ``.npy`` to stream
    into (a read-only ``np.memmap`` of it is returned).
    ``memory_budget``: at most this many bytes of working buffers besides
    the output (an integer, or text like ``"256MiB"``); under a budget the
    values can differ from the unbudgeted ones in the last bits (other
    levels are fused). With ``all_levels=True`` returns the list of levels
    1..K (``out`` is not taken).

    ``progress``: a callable called as ``progress(done, total)`` at each
    band (or level), or ``True`` for a bar on stderr. Ctrl-C stops the
    refinement at the next band and raises ``KeyboardInterrupt``; so does
    an exception raised by ``progress``.

    A scheme that :func:`analyze` proves divergent warns with
    :class:`DivergenceWarning` before refining 4 levels or more.

    Bad input raises ``ValueError`` (``TypeError`` for a wrong type), a
    missing mask file ``FileNotFoundError``, GPU failures ``RuntimeError``.
    The GIL is released while refining.
    """
    res, _used = refine_and_report(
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
        dtype=dtype,
        out=out,
        memory_budget=memory_budget,
        progress=progress,
        _stacklevel=3,
    )
    return res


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
    backend=None,
    all_levels=False,
    allow_nonconvergent=False,
    dtype=None,
    out=None,
    memory_budget=None,
    progress=None,
    _stacklevel=2,
    _axes=None,
):
    """:func:`refine`, returning ``(result, used)``, where ``used`` is a
    :class:`BackendUsed`: the words the command line prints (e.g.
    ``"cpu (fast f64)"`` or ``"gpu (llvmpipe …)"``), with ``used.backend``
    and ``used.precision`` (``"f32"`` or ``"f64"``)."""
    args = _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent)
    levels = _levels_arg(levels)
    backend = _backend_arg(backend)
    boundary = _str_arg("boundary", boundary)
    budget = _budget_arg(memory_budget)
    tick = _progress_arg(progress)
    arr = _as_input(data, dtype)
    npy = None
    if out is not None and all_levels:
        raise ValueError("invalid parameter out: all_levels=True returns one array per level")
    if isinstance(out, (str, os.PathLike)):
        npy = os.fspath(out)
        if not npy.lower().endswith(".npy"):
            raise ValueError(f"invalid parameter out = {npy!r}: a path ending in .npy, or an array")
        out = None
    shape = None if all_levels else _result_shape(arr, bool(grid), args, levels, boundary)
    if out is not None and shape is not None:  # else the refinement names the shape's fault
        _check_out(out, shape, arr.dtype)
    target = None
    if out is not None:
        target = out if out.flags.c_contiguous else np.empty(out.shape, out.dtype)
    elif npy is None and shape is not None and math.prod(shape) <= _subdiv.MAX_OUTPUT_VALUES:
        # The result's own memory, written band by band: the output is held
        # once, and every band is a point at which Ctrl-C stops the run.
        target = np.empty(shape, arr.dtype)
    _warn_if_divergent(args, levels, _stacklevel + 1)
    backend = _gpu_for_this_process(backend)

    def step(done: int, total: int) -> None:
        if tick is not None:
            tick(done, total)

    res, (words, name, precision), axes = _subdiv.refine(
        arr, bool(grid), args, levels, boundary, backend, bool(all_levels), target, npy, budget, step
    )
    used = BackendUsed(words, name, precision)
    if _axes is not None:
        _axes[:] = axes
    if arr.dtype == np.float64 and precision == "f32":
        warnings.warn(
            f"float64 data were refined in f32 on {used}: about 7 significant digits; "
            "pass backend='cpu' for f64",
            PrecisionWarning,
            stacklevel=_stacklevel,
        )
    if all_levels:
        return res, used
    if npy is not None:
        return np.load(npy, mmap_mode="r"), used
    if target is not None:
        if out is not None and target is not out:
            out[...] = target
            return out, used
        return target, used
    return res[0], used


def _str_arg(name: str, value) -> str:
    if not isinstance(value, str):
        raise TypeError(f"invalid parameter {name} = {value!r}: a string")
    return value


def _result_shape(arr: np.ndarray, grid: bool, args: tuple, levels: int, boundary: str) -> Optional[tuple]:
    """The shape :func:`refine` returns for ``arr``, from the library's plan;
    ``None`` when ``arr`` is no curve or grid (the refinement says why)."""
    spatial = 2 if grid else 1
    dim = int(arr.shape[spatial]) if arr.ndim == spatial + 1 else 1
    if arr.ndim not in (spatial, spatial + 1) or not 1 <= dim <= 4:
        return None
    try:
        plan = _subdiv.Plan([int(s) for s in arr.shape[:spatial]], dim, args, levels, boundary)
    except ValueError:
        return None  # the refinement itself says what is wrong, in its own words
    return tuple(plan.output_shape()) + tuple(arr.shape[spatial:])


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
            # The values themselves (binary float64), not their text.
            path = os.path.join(tmp, "input.npy")
            np.save(path, _as_input(value, np.float64))
            value = path
        if key in ("input", "mask", "claims") and isinstance(value, (str, os.PathLike)):
            _must_exist(key, value)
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


_PICTURE_EXTENSIONS = (".png",)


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
    backend: Optional[str] = None,
    allow_nonconvergent: bool = False,
    **flags,
):
    """``subdiv render``: refines ``data`` (keywords as :func:`refine`) and
    draws it — a surface through the GPU render pipeline (``grid=True``;
    needs a GPU adapter, e.g. lavapipe) or a curve plot.

    With ``output=None`` returns a :class:`Picture`: the PNG's bytes
    (``bytes(picture)``), shown inline by notebooks; with a ``.png`` path,
    writes it there and returns ``None`` (another extension raises
    ``ValueError``). The other keywords are the command's picture
    flags with ``_`` for ``-`` (the fields of the library's
    ``RenderOptions``): ``size="800x600"``, ``azimuth``, ``elevation``,
    ``colormap=True`` (or ``"viridis"``), ``control_net=True``,
    ``overlay=["P(1,1,1/10)", "T(6)"]``, ``overlay_mu="0,0.05"``,
    ``spacing``, ``origin``, ``title``, ``no_axes=True``,
    ``mesh="surface.ply"``. An unknown keyword or a bad value raises
    ``ValueError`` naming the keyword.
    """
    args = _scheme_args(scheme, m, n, mu, beta0, mask, allow_nonconvergent)
    levels = _levels_arg(levels)
    backend = _backend_arg(backend)
    boundary = _str_arg("boundary", boundary)
    if grid:  # a surface is drawn on the GPU whatever refines it
        _gpu_for_this_process("gpu")
    backend = _gpu_for_this_process(backend)
    if output is not None:
        if not isinstance(output, (str, os.PathLike)):
            raise TypeError(f"invalid parameter output = {output!r}: a path to a .png file, or None")
        ext = os.path.splitext(os.fspath(output))[1].lower()
        if ext not in _PICTURE_EXTENSIONS:
            raise ValueError(
                f"invalid parameter output = {os.fspath(output)!r}: render writes PNG pictures; "
                "give a path ending in .png"
            )
    tmp = tempfile.mkdtemp(prefix="subdiv-render-")
    try:
        target = os.path.join(tmp, "picture.png") if output is None else os.fspath(output)
        options = _keywords({**flags, "output": target}, tmp)
        _subdiv.render(_as_input(data), bool(grid), args, levels, boundary, backend, options)
        if output is None:
            with open(target, "rb") as f:
                return Picture(f.read())
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def gpu_info() -> Optional[str]:
    """The GPU adapter and its limits, or ``None`` when no adapter opens.
    In a process forked after the GPU was opened, raises ``RuntimeError``
    (see :func:`refine`)."""
    _gpu_for_this_process("gpu")
    return _subdiv.gpu_info()
