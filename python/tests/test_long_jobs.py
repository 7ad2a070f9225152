"""Long and large jobs: Ctrl-C, progress=, fork after GPU use, memory near
the output's size (out=, .npy paths, memory_budget=), divergence warnings."""

import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import warnings

import dask.array as da
import numpy as np
import pytest

import subdiv


def _python(code: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "SUBDIV_BACKEND": "cpu"}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, timeout=timeout, env=env, **kw,
    )


# --- Ctrl-C --------------------------------------------------------------------

_CTRL_C = """
    import os, signal, sys, threading, time
    import numpy as np, subdiv
    g = np.random.default_rng(0).standard_normal((1024, 1024))
    seen = []
    sent = []
    def fire():
        # SIGINT at 0.3 s, or sooner on a machine fast enough to be a
        # quarter done by then.
        while time.monotonic() - t0 < 0.3 and not (seen and seen[-1][0] * 4 >= seen[-1][1]):
            time.sleep(0.002)
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)
    out = {out}
    t0 = time.monotonic()
    threading.Thread(target=fire, daemon=True).start()
    try:
        subdiv.refine(g, grid=True, m=16, n=16, levels=3, backend="cpu", out=out,
                      progress=lambda done, total: seen.append((done, total)))
        print("finished", time.monotonic() - t0, seen[-1])
    except KeyboardInterrupt:
        print("interrupted", time.monotonic() - sent[0], seen[-1] if seen else None)
"""


@pytest.mark.parametrize("out", ["None", "np.empty((8192, 8192))"])
def test_ctrl_c_stops_a_long_refine_within_half_a_second(out):
    # 1024² → 8192² (512 MiB) with P(16,16): about 2 s on two cores, in
    # bands of 1 Mi values; SIGINT at 0.3 s (or once a quarter is done).
    r = _python(_CTRL_C.format(out=out))
    assert r.returncode == 0, r.stderr
    word, t, last = r.stdout.split(maxsplit=2)
    assert word == "interrupted", r.stdout
    done, total = eval(last)
    assert total >= 32 and done <= total // 2, "stopped early in the run"
    assert float(t) <= 0.5, f"KeyboardInterrupt {float(t):.2f} s after SIGINT"


# --- progress= -----------------------------------------------------------------

def test_progress_is_called_with_done_and_total(rng, capsys):
    g = rng.standard_normal((512, 512))
    seen = []
    got = subdiv.refine(g, grid=True, levels=2, backend="cpu", progress=lambda d, t: seen.append((d, t)))
    total = seen[0][1]
    assert total >= 4  # 2048² values in bands of 1 Mi
    assert seen == [(k, total) for k in range(total + 1)]
    assert np.array_equal(got, subdiv.refine(g, grid=True, levels=2, backend="cpu"))
    subdiv.refine(g, grid=True, levels=2, backend="cpu", progress=True)
    err = capsys.readouterr().err
    assert f"{total}/{total}" in err and "subdiv: [" in err
    with pytest.raises(TypeError, match="progress"):
        subdiv.refine(g, progress="yes")


def test_an_error_raised_by_progress_stops_the_run(rng):
    class Stop(Exception):
        pass

    def stop(done, total):
        if done == 2:
            raise Stop

    with pytest.raises(Stop):
        subdiv.refine(rng.standard_normal((512, 512)), grid=True, levels=2, backend="cpu", progress=stop)


# --- fork after GPU use --------------------------------------------------------

def _child(backend):
    try:
        r = subdiv.refine(np.arange(8.0), backend=backend)
        return ("ok", r.shape)
    except RuntimeError as e:
        return ("RuntimeError", str(e))


def test_a_forked_child_never_hangs_on_the_gpu(gpu):
    subdiv.refine(np.arange(8.0), backend="auto")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", subdiv.PrecisionWarning)
        subdiv.refine(np.arange(8.0), backend="gpu")
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        assert pool.apply_async(_child, ("auto",)).get(timeout=60) == ("ok", (16,))
        kind, msg = pool.apply_async(_child, ("gpu",)).get(timeout=60)
        assert kind == "RuntimeError" and "forked" in msg and "spawn" in msg
        assert pool.apply_async(_child, ("cpu",)).get(timeout=60) == ("ok", (16,))


# --- memory --------------------------------------------------------------------

_PEAK = """
    import resource, numpy as np, subdiv
    g = np.random.default_rng(0).standard_normal((1024, 1024))
    subdiv.refine(g[:64, :64], grid=True, levels=2, backend="cpu")  # load everything first
    out = {out}
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    r = subdiv.refine(g, grid=True, levels=2, backend="cpu", out=out, memory_budget={budget})
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    assert r.shape == (4096, 4096) and np.isfinite(r[-1, -1])
    print((peak - base) / (4096 * 4096 * 8))
"""


@pytest.mark.parametrize(
    "out, budget",
    [("None", "None"), ("np.empty((4096, 4096))", "None"), ("np.empty((4096, 4096))", "'16MiB'")],
)
def test_peak_memory_is_near_the_output(out, budget):
    # 1024² → 4096² f64: 128 MiB out; the growth of peak RSS over it.
    r = _python(_PEAK.format(out=out, budget=budget))
    assert r.returncode == 0, r.stderr
    ratio = float(r.stdout)
    print(f"out={out} memory_budget={budget}: peak RSS {ratio:.3f}× the output")
    assert ratio <= 1.25, ratio


def test_streaming_into_a_npy_path_holds_far_less_than_the_output(tmp_path):
    path = tmp_path / "x.npy"
    r = _python(_PEAK.format(out=repr(str(path)), budget="'16MiB'"))
    assert r.returncode == 0, r.stderr
    assert float(r.stdout) <= 0.5, r.stdout
    g = np.random.default_rng(0).standard_normal((1024, 1024))
    back = np.load(path)
    want = subdiv.refine(g, grid=True, levels=2, backend="cpu")
    assert back.shape == want.shape and np.max(np.abs(back - want)) <= 1e-12 * np.max(np.abs(want))


def test_out_npy_returns_a_memmap_and_budgets_are_checked(rng, tmp_path):
    g = rng.standard_normal((40, 30)).astype(np.float32)
    got = subdiv.refine(g, grid=True, levels=2, backend="cpu", out=tmp_path / "y.npy")
    assert isinstance(got, np.memmap) and got.dtype == np.float32
    assert np.array_equal(got, subdiv.refine(g, grid=True, levels=2, backend="cpu"))
    with pytest.raises(ValueError, match="memory_budget"):
        subdiv.refine(g, grid=True, memory_budget="lots")
    with pytest.raises(ValueError, match="memory_budget"):
        subdiv.refine(g, grid=True, levels=2, memory_budget=100)
    with pytest.raises(ValueError, match=r"out.*\.npy"):
        subdiv.refine(g, grid=True, out=str(tmp_path / "y.txt"))


def test_unbudgeted_bands_equal_the_whole_result_bit_for_bit(rng):
    # The result is written band by band; the bands are the in-memory
    # plan's rows, for every boundary, curves and grids.
    for boundary in ("periodic", "trim", "extrapolate", "reflect"):
        c = rng.standard_normal((3000, 2))
        levels = subdiv.refine(c, levels=9, boundary=boundary, backend="cpu", all_levels=True)
        one = subdiv.refine(c, levels=9, boundary=boundary, backend="cpu")
        assert np.max(np.abs(levels[-1] - one)) <= 1e-12 * np.max(np.abs(one))
        lazy = subdiv.dask.refine(da.from_array(c, chunks=(500, 2)), levels=9, boundary=boundary)
        assert np.array_equal(lazy.compute(scheduler="sync"), one), boundary


# --- divergence ----------------------------------------------------------------

def test_a_divergent_scheme_warns_before_refining():
    x = np.linspace(-1, 1, 16)
    with pytest.warns(subdiv.DivergenceWarning, match="does not converge") as w:
        subdiv.refine(x, mu=10, levels=6, backend="cpu")
    assert w[0].filename == __file__  # the caller's line
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        subdiv.refine(x, mu="1/10", levels=6, backend="cpu")
        subdiv.refine(x, mu=10, levels=1, backend="cpu")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", subdiv.DivergenceWarning)
        subdiv.refine(x, mu=10, levels=6, backend="cpu")
    # allow_nonconvergent= is for custom masks only (the library refuses it here).
    with warnings.catch_warnings(), pytest.raises(ValueError, match="allow_nonconvergent"):
        warnings.simplefilter("ignore", subdiv.DivergenceWarning)
        subdiv.refine(x, mu=10, levels=6, backend="cpu", allow_nonconvergent=True)
    with pytest.warns(subdiv.DivergenceWarning) as w:
        subdiv.dask.refine(da.from_array(x, chunks=4), mu=10, levels=6)
    assert w[0].filename == __file__


def test_a_non_contiguous_out_is_written_too(rng):
    x = rng.standard_normal(8)
    backing = np.full(64, np.nan)
    out = backing[::2]
    assert subdiv.refine(x, levels=2, backend="cpu", out=out) is out
    assert np.array_equal(out, subdiv.refine(x, levels=2, backend="cpu"))
    assert np.isnan(backing[1::2]).all()


def test_the_gpu_streams_its_tiles_into_out_too(gpu, rng, tmp_path):
    g = rng.standard_normal((300, 200)).astype(np.float32)
    out = np.full((2400, 1600), np.nan, dtype=np.float32)
    seen = []
    got, used = subdiv.refine_and_report(g, grid=True, levels=3, backend="gpu", out=out,
                                         progress=lambda d, t: seen.append((d, t)))
    assert got is out and used.backend == "gpu" and seen[-1][0] == seen[-1][1] >= 1
    assert np.array_equal(out, subdiv.refine(g, grid=True, levels=3, backend="gpu", out=tmp_path / "g.npy"))
    want = subdiv.refine(g.astype(np.float64), grid=True, levels=3, backend="cpu")
    assert np.max(np.abs(out - want)) <= 1e-5 * np.max(np.abs(want))
