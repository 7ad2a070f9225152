"""subdiv.dask.refine equals subdiv.refine on the whole array, for every
boundary, scheme and chunking, on threads, on a 2-process cluster, and
through Zarr."""

import numpy as np
import pytest

import subdiv

da = pytest.importorskip("dask.array")
import subdiv.dask as sdask  # noqa: E402

BOUNDARIES = ["periodic", "trim", "extrapolate", "reflect"]
SCHEMES = [
    dict(scheme="binary", m=1, n=0, mu="1/10"),
    dict(scheme="binary", m=0, n=1, mu="1/16"),
    dict(scheme="ternary", beta0=6.0),
    dict(scheme="custom", mask={"arity": 2, "mask": {"lo": -3, "coeffs": ["-1/16", 0, "9/16", 1, "9/16", 0, "-1/16"]}}),
]


def _supported(boundary):
    try:
        subdiv.refine(np.arange(8.0), boundary=boundary, backend="reference")
        return True
    except ValueError:
        return False


def rel_err(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def _chunks(rng, n):
    """Random chunk sizes summing to n, some of 1 or 2 points (smaller than any halo)."""
    out, left = [], n
    while left:
        c = int(min(left, rng.choice([1, 2, 3, 5, 7, 11, 16])))
        out.append(c)
        left -= c
    return tuple(out)


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("job", range(len(SCHEMES)))
def test_curves_equal_whole_array(rng, boundary, job):
    if not _supported(boundary):
        pytest.skip(f"boundary {boundary} not built")
    kw = SCHEMES[job]
    for dim in (1, 3):
        n = int(rng.integers(20, 60))
        data = rng.uniform(-1, 1, size=(n, dim)) if dim > 1 else rng.uniform(-1, 1, size=n)
        levels = int(rng.integers(0, 4))
        whole = subdiv.refine(data, levels=levels, boundary=boundary, backend="reference", **kw)
        chunks = (_chunks(rng, n),) + (((dim,),) if dim > 1 else ())
        lazy = sdask.refine(
            da.from_array(data, chunks=chunks), levels=levels, boundary=boundary, out_chunks="input", **kw
        )
        assert lazy.shape == whole.shape
        got = lazy.compute(scheduler="threads")
        assert rel_err(got, whole) <= 1e-12


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("job", [0, 2])
def test_grids_equal_whole_array(rng, boundary, job):
    if not _supported(boundary):
        pytest.skip(f"boundary {boundary} not built")
    kw = SCHEMES[job]
    r, c = int(rng.integers(14, 30)), int(rng.integers(14, 30))
    for dim in (1, 2):
        shape = (r, c, dim) if dim > 1 else (r, c)
        data = rng.uniform(-1, 1, size=shape)
        whole = subdiv.refine(data, grid=True, levels=2, boundary=boundary, backend="reference", **kw)
        chunks = (_chunks(rng, r), _chunks(rng, c)) + (((dim,),) if dim > 1 else ())
        lazy = sdask.refine(
            da.from_array(data, chunks=chunks), grid=True, levels=2, boundary=boundary, out_chunks="input", **kw
        )
        got = lazy.compute(scheduler="threads")
        assert got.shape == whole.shape
        assert rel_err(got, whole) <= 1e-12
        # Output blocks line up with the input's chunks: at most one per chunk.
        assert lazy.numblocks[0] <= len(chunks[0]) and lazy.numblocks[1] <= len(chunks[1])


def test_all_levels_and_f32(rng):
    data = rng.uniform(-1, 1, size=(40, 40))
    lv = sdask.refine(da.from_array(data, chunks=(9, 13)), grid=True, levels=3, boundary="trim", all_levels=True)
    assert len(lv) == 3
    for k, x in enumerate(lv, start=1):
        whole = subdiv.refine(data, grid=True, levels=k, boundary="trim", backend="reference")
        assert rel_err(x.compute(), whole) <= 1e-12
    f32 = sdask.refine(da.from_array(data.astype(np.float32), chunks=(9, 13)), grid=True, levels=2)
    out = f32.compute()
    assert out.dtype == np.float32
    whole = subdiv.refine(data.astype(np.float32), grid=True, levels=2, backend="reference")
    assert rel_err(out, whole) <= 1e-5


def test_components_axis_rechunked(rng):
    data = rng.uniform(size=(30, 3))
    lazy = sdask.refine(da.from_array(data, chunks=(7, 1)), boundary="reflect" if _supported("reflect") else "trim")
    whole = subdiv.refine(data, boundary="reflect" if _supported("reflect") else "trim", backend="reference")
    assert rel_err(lazy.compute(), whole) <= 1e-12


def test_errors():
    x = da.from_array(np.arange(20.0), chunks=5)
    with pytest.raises(ValueError, match="backend"):
        sdask.refine(x, backend="gpu")
    with pytest.raises(ValueError, match="too few points"):
        sdask.refine(da.from_array(np.arange(4.0), chunks=2), boundary="trim", levels=3, m=4)
    with pytest.raises(ValueError, match="shape"):
        sdask.refine(da.zeros((4, 4, 4, 4), chunks=2), grid=True)
    with pytest.raises(ValueError, match="real numbers"):
        sdask.refine(da.from_array(np.array([1 + 2j, 3j]), chunks=1))
    # NaN is found when the block that holds it runs.
    bad = da.from_array(np.array([0.0, 1.0, np.nan, 3.0, 4.0, 5.0]), chunks=2)
    with pytest.raises(ValueError, match="non-finite"):
        sdask.refine(bad).compute(scheduler="sync")


def test_plan_blocks_halo_arithmetic():
    # P(1,0,mu) periodic, 1 level: the 7 taps (exponents 0..6) reach 3 coarse
    # points below each block (ceil(6/2)) and none above; output cuts are 2x
    # the input cuts.
    info = sdask.plan_blocks((20,), 1, ((5, 5, 5, 5),), levels=1, boundary="periodic")
    assert info["output_shape"] == [40]
    assert info["axes"][0]["cuts"] == [0, 10, 20, 30, 40]
    assert info["axes"][0]["windows"][1] == (2, 9)  # outputs 10..19 need inputs 2..9
    assert info["axes"][0]["windows"][0] == (-3, 4)  # wraps below 0


def test_distributed_cluster_and_zarr(rng, tmp_path):
    distributed = pytest.importorskip("distributed")
    zarr = pytest.importorskip("zarr")
    data = rng.uniform(-1, 1, size=(64, 48))
    whole = subdiv.refine(data, grid=True, levels=2, boundary="extrapolate", backend="reference")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            lazy = sdask.refine(da.from_array(data, chunks=(20, 15)), grid=True, levels=2, boundary="extrapolate")
            got = client.compute(lazy).result()
            assert rel_err(got, whole) <= 1e-12
            store = str(tmp_path / "out.zarr")
            lazy.to_zarr(store)
    back = np.asarray(zarr.open(store, mode="r")[...])
    assert back.shape == whole.shape
    assert rel_err(back, whole) <= 1e-12


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_bit_for_bit_equal_to_refine_on_the_cpu(rng, boundary, dtype):
    # The same backend and dtype give the same values, not just close ones,
    # however the output is cut into blocks.
    if not _supported(boundary):
        pytest.skip(f"{boundary} not supported")
    for job in SCHEMES:
        for grid, shape in ((False, (97, 2)), (False, (101,)), (True, (23, 19)), (True, (17, 13, 3))):
            x = rng.standard_normal(shape).astype(dtype)
            chunks = tuple(_chunks(rng, n) for n in shape[: 2 if grid else 1]) + tuple(shape[2 if grid else 1:])
            want = subdiv.refine(x, grid=grid, levels=3, boundary=boundary, backend="cpu", **job)
            got = sdask.refine(
                da.from_array(x, chunks=chunks), grid=grid, levels=3, boundary=boundary, out_chunks="input", **job
            )
            got = got.compute(scheduler="sync")
            assert got.dtype == want.dtype == dtype
            assert np.array_equal(got, want), (job, shape, np.max(np.abs(got - want)))


def test_out_chunks_are_the_callers(rng):
    x = rng.standard_normal((40, 30))
    want = subdiv.refine(x, grid=True, levels=2, boundary="reflect", backend="cpu")
    R, C = want.shape

    def cut(n, size):
        return (size,) * (n // size) + ((n % size,) if n % size else ())

    for out_chunks, sizes in (
        (64, (cut(R, 64), cut(C, 64))),
        ((50, C), (cut(R, 50), (C,))),
        (((100, R - 100), (17, C - 17)), ((100, R - 100), (17, C - 17))),
    ):
        lazy = sdask.refine(da.from_array(x, chunks=7), grid=True, levels=2, boundary="reflect", out_chunks=out_chunks)
        assert lazy.chunks == sizes
        assert np.array_equal(lazy.compute(scheduler="sync"), want)
    c = rng.standard_normal((50, 3))
    lazy = sdask.refine(da.from_array(c, chunks=(9, 3)), levels=3, out_chunks=(100,))
    assert lazy.chunks == ((100, 100, 100, 100), (3,))
    assert np.array_equal(lazy.compute(scheduler="sync"), subdiv.refine(c, levels=3, backend="cpu"))
    with pytest.raises(ValueError, match="out_chunks.*components"):
        sdask.refine(da.from_array(c, chunks=(9, 3)), levels=3, out_chunks=(100, 1))
    with pytest.raises(ValueError, match="out_chunks"):
        sdask.refine(da.from_array(x, chunks=7), grid=True, levels=2, out_chunks=((10, 10), (120,)))


def test_graph_build_checks_shape_d_and_chunks():
    # Unknown chunk sizes (e.g. after boolean indexing) are refused by name.
    a = da.from_array(np.arange(20.0), chunks=5)
    unknown = a[a > 3]
    with pytest.raises(ValueError, match="chunk sizes are unknown.*compute_chunk_sizes"):
        sdask.refine(unknown)
    # Too many components fails now, not at compute().
    with pytest.raises(ValueError, match="D = 1..4"):
        sdask.refine(da.zeros((10, 10, 10), chunks=5), grid=True)
    with pytest.raises(ValueError, match="grid=True"):
        sdask.refine(da.zeros((64, 64), chunks=16))


def test_default_output_chunks_are_regular_blocks_that_to_zarr_writes_as_they_are(rng, tmp_path):
    import warnings

    import zarr

    # 700² → 2800² f64 (60 MiB) with input chunks 300 and a trimming
    # boundary: the input-aligned blocks would be irregular.
    x = da.from_array(rng.standard_normal((700, 700)), chunks=300)
    lazy = sdask.refine(x, grid=True, levels=2, boundary="trim")
    for axis in lazy.chunks:
        assert len(set(axis[:-1])) <= 1 and axis[-1] <= axis[0], lazy.chunks
    assert sdask.refine(x, grid=True, levels=2, boundary="trim", out_chunks="input").chunks[0][0] != lazy.chunks[0][0]
    # Large outputs: regular blocks of about 128 MiB, the components whole.
    big = sdask.refine(da.zeros((20000, 20000, 2), chunks=(5000, 5000, 1)), grid=True, levels=1, boundary="extrapolate")
    sizes = {c for axis in big.chunks[:2] for c in axis[:-1]}
    assert len(big.chunks[0]) > 1 and big.chunks[2] == (2,)
    block = big.chunks[0][0] * big.chunks[1][0] * 2 * 8
    assert 64 * 2**20 <= block <= 128 * 2**20, (sizes, block)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lazy.to_zarr(str(tmp_path / "out.zarr"))
    back = zarr.open(str(tmp_path / "out.zarr"), mode="r")
    assert np.array_equal(back[...], subdiv.refine(x.compute(), grid=True, levels=2, boundary="trim", backend="cpu"))


def test_a_three_column_array_without_grid_is_a_curve_of_three_components(rng):
    c = rng.standard_normal((1000, 3))
    lazy = sdask.refine(da.from_array(c, chunks=(128, 3)), levels=2)
    assert lazy.shape == (4000, 3)
    assert np.array_equal(lazy.compute(scheduler="sync"), subdiv.refine(c, levels=2, backend="cpu"))
