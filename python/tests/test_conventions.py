"""What numpy, scipy and dask users expect: the backend `auto` picks and the
SUBDIV_BACKEND variable, reports and PrecisionWarning, dtypes kept, `out=`,
errors that name keywords, exception types, Picture, typing (mypy)."""

import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import subdiv


def _software_or_none() -> bool:
    """Whether `auto` must run on the CPU here: no adapter, or a CPU device."""
    info = subdiv.gpu_info()
    return info is None or "(Cpu)" in info


# --- the backend auto picks, SUBDIV_BACKEND, the report ----------------------

def test_auto_without_a_hardware_gpu_is_the_cpu_in_f64(rng):
    if not _software_or_none():
        pytest.skip("a hardware GPU is what auto picks here")
    x = np.array([0.1, 0.2, 0.3, 0.4])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no PrecisionWarning, no other warning
        same, used = subdiv.refine_and_report(x, levels=0)
    # f32 would give 0.30000001192092896.
    assert same.tolist() == [0.1, 0.2, 0.3, 0.4]
    assert (used.backend, used.precision) == ("cpu", "f64")
    g = rng.standard_normal((13, 11, 2)) * 1000
    a = subdiv.refine(g, grid=True, levels=3, boundary="reflect")
    c = subdiv.refine(g, grid=True, levels=3, boundary="reflect", backend="cpu")
    assert a.dtype == np.float64
    assert np.array_equal(a, c)


def test_subdiv_backend_is_read_when_no_keyword_is_given(monkeypatch):
    x = np.arange(8.0)
    monkeypatch.setenv("SUBDIV_BACKEND", "reference")
    assert subdiv.refine_and_report(x)[1].backend == "reference"
    assert str(subdiv.refine_and_report(x)[1]) == "cpu (f64 reference)"
    # The keyword wins over the environment.
    assert subdiv.refine_and_report(x, backend="cpu")[1].backend == "cpu"
    monkeypatch.setenv("SUBDIV_BACKEND", "cpu")
    assert subdiv.refine_and_report(x)[1] == "cpu (fast f64)"
    monkeypatch.setenv("SUBDIV_BACKEND", "tpu")
    with pytest.raises(ValueError, match="SUBDIV_BACKEND"):
        subdiv.refine(x)


def test_subdiv_backend_gpu_runs_on_the_gpu_and_warns(monkeypatch, gpu):
    monkeypatch.setenv("SUBDIV_BACKEND", "gpu")
    x = np.array([0.1, 0.2, 0.3, 0.4])
    with pytest.warns(subdiv.PrecisionWarning, match="f32"):
        out, used = subdiv.refine_and_report(x, levels=0)
    assert (used.backend, used.precision) == ("gpu", "f32")
    assert out.dtype == np.float64
    assert out[2] == np.float32(0.3)  # the value f32 holds, not 0.3
    # float32 data get float32 values: nothing to warn about.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out32 = subdiv.refine(x.astype(np.float32), levels=2)
    assert out32.dtype == np.float32


def test_gpu_errors_name_keywords_not_flags(gpu):
    with pytest.raises(ValueError) as e:
        subdiv.refine(np.array([0, 1e308, -1e308, 1.7e308]), backend="gpu")
    assert "backend='cpu'" in str(e.value) and "--" not in str(e.value), e.value
    # auto never gives such input to the f32 GPU.
    out = subdiv.refine(np.array([0, 1e308, -1e308, 1.7e308]))
    assert np.isfinite(out).all() and np.abs(out).max() > 1e307


# --- dtypes ------------------------------------------------------------------

def test_float32_stays_float32_and_is_computed_in_f32(rng):
    x = rng.standard_normal((40, 2)).astype(np.float32)
    for levels in (0, 3):
        out, used = subdiv.refine_and_report(x, levels=levels, boundary="extrapolate", backend="cpu")
        assert out.dtype == np.float32
        assert (used.backend, used.precision) == ("cpu", "f32")
    want = subdiv.refine(x.astype(np.float64), levels=3, boundary="extrapolate", backend="reference")
    assert np.max(np.abs(out - want)) <= 1e-5 * np.max(np.abs(want))
    every = subdiv.refine(x, levels=3, boundary="extrapolate", backend="cpu", all_levels=True)
    assert [a.dtype for a in every] == [np.float32] * 3
    assert np.array_equal(every[-1], out)


def test_dtype_keyword_overrides_and_integers_promote(rng):
    x = rng.standard_normal(30)
    x32 = x.astype(np.float32)
    a = subdiv.refine(x32, levels=2, backend="cpu", dtype=np.float64)
    assert a.dtype == np.float64
    assert np.array_equal(a, subdiv.refine(x32.astype(np.float64), levels=2, backend="cpu"))
    b, used = subdiv.refine_and_report(x, levels=2, backend="cpu", dtype="float32")
    assert b.dtype == np.float32 and used.precision == "f32"
    assert np.array_equal(b, subdiv.refine(x32, levels=2, backend="cpu"))
    i = np.arange(12, dtype=np.int32)
    c = subdiv.refine(i, levels=2, backend="cpu")
    assert c.dtype == np.float64
    assert np.array_equal(c, subdiv.refine(np.arange(12.0), levels=2, backend="cpu"))
    with pytest.raises(ValueError, match="dtype"):
        subdiv.refine(x, dtype=np.int64)
    with pytest.raises(TypeError, match="dtype"):
        subdiv.refine(x, dtype="no such dtype")


# --- out= --------------------------------------------------------------------

def test_out_is_written_in_place(rng, tmp_path):
    g = rng.standard_normal((9, 7))
    want = subdiv.refine(g, grid=True, levels=2, boundary="trim", backend="cpu")
    out = np.full(want.shape, np.nan)
    got = subdiv.refine(g, grid=True, levels=2, boundary="trim", backend="cpu", out=out)
    assert got is out
    assert np.array_equal(out, want)
    mm = np.lib.format.open_memmap(tmp_path / "o.npy", mode="w+", dtype=np.float32, shape=want.shape)
    assert subdiv.refine(g.astype(np.float32), grid=True, levels=2, boundary="trim", backend="cpu", out=mm) is mm
    mm.flush()
    del mm
    back = np.load(tmp_path / "o.npy")
    assert back.dtype == np.float32
    assert np.array_equal(back, subdiv.refine(g.astype(np.float32), grid=True, levels=2, boundary="trim", backend="cpu"))


def test_out_of_the_wrong_shape_or_dtype_is_refused_before_any_work():
    x = np.arange(8.0)
    with pytest.raises(ValueError, match=r"out.*\(32,\)"):
        subdiv.refine(x, levels=2, out=np.zeros(31))
    with pytest.raises(ValueError, match="out.*float64.*float32"):
        subdiv.refine(x, levels=2, out=np.zeros(32, dtype=np.float32))
    ro = np.zeros(32)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="out.*read-only"):
        subdiv.refine(x, levels=2, out=ro)
    with pytest.raises(ValueError, match="out"):
        subdiv.refine(x, levels=2, all_levels=True, out=np.zeros(32))
    with pytest.raises(TypeError, match="out"):
        subdiv.refine(x, levels=2, out=[0.0] * 32)


# --- conventions -------------------------------------------------------------

def test_subdiv_dask_is_an_attribute_after_import_subdiv():
    code = textwrap.dedent(
        """
        import sys, subdiv
        assert "subdiv.dask" not in sys.modules
        print(subdiv.dask.refine.__module__)
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "subdiv.dask", r.stdout + r.stderr
    with pytest.raises(AttributeError):
        subdiv.no_such_thing  # noqa: B018


def test_messages_name_keywords_not_flags():
    with pytest.raises(ValueError) as e:
        subdiv.refine(np.arange(11.0), levels=40, backend="cpu")
    assert "subdiv.dask.refine" in str(e.value) and "--" not in str(e.value), e.value
    bad = {"arity": 2, "mask": {"lo": 0, "coeffs": [0.5, 0.5, 0.5, 0.25]}}
    with pytest.raises(ValueError) as e:
        subdiv.refine(np.arange(8.0), mask=bad)
    assert "allow_nonconvergent=True" in str(e.value) and "--" not in str(e.value), e.value


def test_bad_arguments_raise_value_or_type_errors():
    x = np.arange(8.0)
    for kw in (dict(levels=10**30), dict(m=2**40), dict(n=10**20), dict(beta0=10**400, scheme="ternary")):
        with pytest.raises(ValueError):
            subdiv.refine(x, **kw)
    for kw in (dict(boundary=3), dict(backend=2), dict(beta0="x", scheme="ternary")):
        with pytest.raises(TypeError):
            subdiv.refine(x, **kw)


def test_a_square_array_without_grid_is_told_about_grid():
    with pytest.raises(ValueError, match="grid=True"):
        subdiv.refine(np.zeros((1024, 1024)))


def test_missing_files_raise_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="mask"):
        subdiv.refine(np.arange(8.0), mask=str(tmp_path / "nope.json"))
    with pytest.raises(FileNotFoundError, match="input"):
        subdiv.analyze(input=tmp_path / "nope.csv")


def test_analyze_takes_arrays_and_lists(tmp_path):
    values = [0.0, 1.0, 4.0, 9.0, 16.0, 25.0, 36.0, 49.0]
    path = tmp_path / "v.csv"
    path.write_text("".join(f"{v!r}\n" for v in values))
    want = subdiv.analyze(m=1, n=0, mu="1/10", input=path)
    assert subdiv.analyze(m=1, n=0, mu="1/10", input=np.array(values)) == want
    assert subdiv.analyze(m=1, n=0, mu="1/10", input=values) == want
    assert subdiv.analyze(m=1, n=0, mu="1/10", input=np.array(values, dtype=np.float32)) == want


def test_render_returns_a_picture_and_refuses_other_extensions(tmp_path):
    pic = subdiv.render(np.sin(np.arange(16.0)), levels=2, size="320x240", backend="cpu")
    assert isinstance(pic, subdiv.Picture)
    assert bytes(pic)[:8] == b"\x89PNG\r\n\x1a\n"
    assert pic._repr_png_() == bytes(pic)
    for name in ("x.svg", "x.jpg", "x"):
        with pytest.raises(ValueError, match="png"):
            subdiv.render(np.arange(8.0), output=tmp_path / name)
        assert not (tmp_path / name).exists()


def test_docstrings_name_the_boundaries_as_numpy_and_scipy_do():
    doc = subdiv.refine.__doc__
    assert "scipy" in doc and "mirror" in doc and "wrap" in doc


# --- typing ------------------------------------------------------------------

def _mypy():
    try:
        import mypy  # noqa: F401
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but mypy is not installed (it is in the test extra)")
        pytest.skip("mypy is not installed (pip install './python[test]')")


def _run_mypy(tmp_path, code: str):
    f = tmp_path / "snippet.py"
    f.write_text(textwrap.dedent(code))
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir", str(tmp_path / "c"), str(f)],
        capture_output=True, text=True, timeout=600,
    )


def test_mypy_sees_precise_types(tmp_path):
    _mypy()
    ok = _run_mypy(tmp_path, """
        from typing import List
        import numpy as np
        import numpy.typing as npt
        import subdiv

        x: npt.NDArray[np.float64] = np.arange(8.0)
        a: npt.NDArray[np.float64] = subdiv.refine(x, levels=2, boundary="reflect", backend="cpu")
        every: List[npt.NDArray[np.float64]] = subdiv.refine(x, levels=2, all_levels=True)
        out, used = subdiv.refine_and_report(x, dtype=np.float32, out=None)
        p: str = used.precision
        pic: subdiv.Picture = subdiv.render(x)
        nothing: None = subdiv.render(x, output="x.png")
        info: dict[str, object] = subdiv.analyze(m=1)
        big: npt.NDArray[np.float64] = subdiv.refine(
            x, out="x.npy", memory_budget="1MiB", progress=lambda done, total: None
        )
        bar: npt.NDArray[np.float64] = subdiv.refine(x, out=np.empty(16), progress=True, memory_budget=1 << 20)
        w: type[Warning] = subdiv.DivergenceWarning
        import subdiv.xarray
        coords: object = subdiv.xarray.refine(x)
    """)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    bad = _run_mypy(tmp_path, """
        import numpy as np
        import subdiv

        s: str = subdiv.refine(np.arange(8.0))
        subdiv.refine(np.arange(8.0), boundary="mirror-ish")
        subdiv.refine(np.arange(8.0), levles=2)
    """)
    assert bad.returncode == 1, bad.stdout + bad.stderr
    for needle in ("snippet.py:5", "snippet.py:6", "snippet.py:7"):
        assert needle in bad.stdout, bad.stdout
