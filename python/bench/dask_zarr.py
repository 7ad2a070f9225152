"""Benchmark: an f32 grid refined by 3 levels into Zarr with subdiv.dask.

    python python/bench/dask_zarr.py [--size 4096] [--chunk 1024] [--out DIR]

Runs the same job in a single process (dask's threaded scheduler) and on a
2-worker distributed.LocalCluster, in the same run, and measures:
- the per-chunk overhead: a job of many tiny chunks, time per block minus
  the refinement's own time per block;
- the halo overhead: input points each block reads beyond its own chunk,
  from the plan (subdiv.dask.plan_blocks), and the extra compute that costs
  (blocks refined one by one vs the whole array at once, in memory).
Medians of --runs runs; times are wall-clock on whatever machine runs it.
"""

import argparse
import shutil
import statistics
import tempfile
import time

import numpy as np

import subdiv
import subdiv.dask as sdask


def timed(f, runs):
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main():
    import dask
    import dask.array as da
    import distributed

    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=4096)
    ap.add_argument("--chunk", type=int, default=1024)
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--out", default=None, help="where the Zarr stores go (default: a temporary folder)")
    a = ap.parse_args()

    kw = dict(grid=True, levels=a.levels, mu="1/16", boundary="periodic")
    rng = np.random.default_rng(1)
    src = da.random.default_rng(1).random((a.size, a.size), chunks=a.chunk, dtype=np.float32)
    out_side = a.size * 2**a.levels
    gib = out_side * out_side * 4 / 2**30
    print(f"job: {a.size}x{a.size} f32 -> {out_side}x{out_side} f32 ({gib:.2f} GiB), "
          f"binary P(1,0,1/16), {a.levels} levels, periodic, input chunks {a.chunk}x{a.chunk}")

    # Halo arithmetic from the plan.
    info = sdask.plan_blocks((a.size, a.size), 1, src.chunks, levels=a.levels, mu="1/16", boundary="periodic")
    cuts = np.diff(np.concatenate([[0], np.cumsum(src.chunks[0])]))
    reads = [w[1] - w[0] + 1 for w in info["axes"][0]["windows"]]
    halo = statistics.mean(r / c for r, c in zip(reads, cuts))
    print(f"halo: each block reads {reads[0] - cuts[0]} extra input rows and columns "
          f"({(halo**2 - 1) * 100:.2f} % more input points than its chunk)")

    tmp = a.out or tempfile.mkdtemp(prefix="subdiv-bench-")
    try:
        def to_zarr(name, **compute_kw):
            path = f"{tmp}/{name}.zarr"
            shutil.rmtree(path, ignore_errors=True)
            sdask.refine(src, **kw).to_zarr(path, **compute_kw)

        with dask.config.set(scheduler="threads"):
            t_single = timed(lambda: to_zarr("single"), a.runs)
        print(f"single process (threads): {t_single:.2f} s, {gib / t_single:.2f} GiB/s into Zarr")
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, distributed.Client(cluster):
            t_cluster = timed(lambda: to_zarr("cluster"), a.runs)
        print(f"LocalCluster, 2 workers:   {t_cluster:.2f} s, {gib / t_cluster:.2f} GiB/s into Zarr")

        # Compute only (no store): the whole array at once vs block by block.
        small = np.asarray(src[: a.size // 4, : a.size // 4]).astype(np.float32)
        t_whole = timed(lambda: subdiv.refine(small, backend="cpu", **kw), 3)
        blocks = sdask.refine(da.from_array(small, chunks=a.chunk // 4), **kw)
        with dask.config.set(scheduler="sync"):
            t_blocks = timed(lambda: blocks.compute(), 3)
        nblk = blocks.numblocks[0] * blocks.numblocks[1]
        print(f"block by block vs whole array: {t_blocks:.3f} s vs {t_whole:.3f} s "
              f"({(t_blocks / t_whole - 1) * 100:+.0f} %, {nblk} blocks, in memory, synchronous; halo and per-block overhead together)")

        tiny = da.from_array(rng.random((256, 256)), chunks=16)
        lazy = sdask.refine(tiny, grid=True, levels=1, boundary="periodic")
        n_tiny = lazy.numblocks[0] * lazy.numblocks[1]
        with dask.config.set(scheduler="sync"):
            t_tiny = timed(lambda: lazy.compute(), 3)
        t_tiny_whole = timed(lambda: subdiv.refine(np.asarray(tiny), grid=True, levels=1, backend="cpu"), 3)
        print(f"per-chunk overhead: {(t_tiny - t_tiny_whole) / n_tiny * 1e3:.2f} ms per block "
              f"({n_tiny} blocks of 16x16, synchronous scheduler)")
        print(f"cost on N machines: T(N) ≈ blocks/N · (t_block + overhead) + store bandwidth limits")
    finally:
        if a.out is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
