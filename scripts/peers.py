#!/usr/bin/env python3
"""Times the tools a user would otherwise reach for on subdiv's workloads,
and `subdiv bench` on the same machine in the same run.

Peers (f32, level by level, all cores they use by default):
  numpy    the polyphase loop: one strided multiply-add per tap
  scipy    scipy.signal.upfirdn per axis (W6: fftconvolve of the
           zero-stuffed grid, as upfirdn has no 2D form)
  torch    conv_transpose1d / conv_transpose2d with stride r (if installed)

Every peer's levels are first checked against subdiv's own levels
(`subdiv.refine(..., all_levels=True)` on the f64 reference) on the same
random input, so a peer that does different work fails loudly instead of
winning. Needs numpy, scipy and the subdiv Python package (`pip install
./python`); torch is optional.

    python3 scripts/peers.py --subdiv target/release/subdiv --runs 5
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from fractions import Fraction

import numpy as np
import scipy.signal

import subdiv

try:
    import torch
except Exception:  # not installed, or no usable build
    torch = None

HERE = os.path.dirname(os.path.abspath(__file__))
W6_MASK = os.path.join(HERE, "..", "assets", "w6_mask.json")

# id: (kind, scheme keywords, input shape, levels, boundary); the table of
# docs/benchmarks.md (W4 and W5 are left out: their peers need GiBs).
WORKLOADS = {
    "W1": ("curve", dict(scheme="binary", m=1, n=0, mu="1/16"), (1024, 3), 10, "periodic"),
    "W2": ("grid", dict(scheme="binary", m=1, n=0, mu="1/16"), (512, 512, 1), 3, "periodic"),
    "W3": ("curve", dict(scheme="ternary", beta0=6.0), (1024, 2), 6, "periodic"),
    "W6": ("grid", dict(scheme="custom", mask=W6_MASK), (512, 512, 1), 3, "periodic"),
    "W7": ("curve", dict(scheme="binary", m=1, n=3, mu="0.04"), (4096, 2), 8, "trim"),
}


def binary_factors(m: int, n: int, mu: float):
    """α(z)^m, β(z)^n and γ_μ(z), coefficients from z^0 on (docs/contract.md §2.1)."""
    half = np.array([0.5, 0.5])
    gamma = np.convolve(np.convolve(np.convolve(half, half), half), [8 * mu, 2 - 16 * mu, 8 * mu])
    a, b = np.array([1.0]), np.array([1.0])
    for _ in range(m):
        a = np.convolve(a, half)
    for _ in range(n):
        b = np.convolve(b, np.convolve(half, np.array([-1.0, 10.0, -1.0]) / 8))
    return a, b, gamma


def level_masks(kind: str, kw: dict, levels: int):
    """Per level: (arity, masks): one 1D mask for a curve, the two axes'
    masks for a separable grid, one 2D array for W6."""
    if kw["scheme"] == "ternary":
        beta = kw["beta0"]
        out = []
        for _ in range(levels):
            beta = math.sqrt(2.0 + beta)
            g = -1.0 / (3.0 * (1.0 - beta * beta) * (1.0 + beta))
            w0, w1, w2, w3 = (-90 * g - 1) / 60, (90 * g + 43) / 60, (90 * g + 17) / 60, (-90 * g + 1) / 60
            c = np.array([w3, w0, 0.0, w2, w1, 1.0, w1, w2, 0.0, w0, w3])
            out.append((3, [c] if kind == "curve" else [c, c]))
        return out
    if kw["scheme"] == "custom":
        spec = json.load(open(kw["mask"]))
        rows = spec["masks"][0]["coeffs"]
        c = np.array([[float(Fraction(v)) for v in row] for row in rows])
        return [(spec["arity"], [c])] * levels
    mu = float(Fraction(kw["mu"]))
    a, b, g = binary_factors(kw["m"], kw["n"], mu)
    if kind == "curve":
        return [(2, [np.convolve(np.convolve(a, b), g)])] * levels
    return [(2, [np.convolve(a, g), np.convolve(b, g)])] * levels


def pad_wrap(x: np.ndarray, p: int, axis: int) -> np.ndarray:
    if p == 0:
        return x
    width = [(0, 0)] * x.ndim
    width[axis] = (p, p)
    return np.pad(x, width, mode="wrap")


# --- one level of each peer along one axis (full transposed convolution) ---

def numpy_up(x, h, r, axis):
    x = np.moveaxis(x, axis, 0)
    n = x.shape[0]
    y = np.zeros(((n - 1) * r + len(h),) + x.shape[1:], dtype=x.dtype)
    for k, hk in enumerate(h):
        y[k : k + (n - 1) * r + 1 : r] += hk * x
    return np.moveaxis(y, 0, axis)


def scipy_up(x, h, r, axis):
    return scipy.signal.upfirdn(h, x, up=r, axis=axis)


def torch_up(x, h, r, axis):
    t = torch.from_numpy(np.ascontiguousarray(np.moveaxis(x, axis, -1)))
    shape = t.shape
    t = t.reshape(-1, 1, shape[-1])
    w = torch.from_numpy(h).reshape(1, 1, -1)
    y = torch.nn.functional.conv_transpose1d(t, w, stride=r)
    return np.moveaxis(y.reshape(shape[:-1] + (y.shape[-1],)).numpy(), -1, axis)


def numpy_up2(x, h, r):
    n0, n1 = x.shape
    y = np.zeros(((n0 - 1) * r + h.shape[0], (n1 - 1) * r + h.shape[1]), dtype=x.dtype)
    for k0 in range(h.shape[0]):
        for k1 in range(h.shape[1]):
            y[k0 : k0 + (n0 - 1) * r + 1 : r, k1 : k1 + (n1 - 1) * r + 1 : r] += h[k0, k1] * x
    return y


def scipy_up2(x, h, r):
    n0, n1 = x.shape
    z = np.zeros(((n0 - 1) * r + 1, (n1 - 1) * r + 1), dtype=x.dtype)
    z[::r, ::r] = x
    return scipy.signal.fftconvolve(z, h)


def torch_up2(x, h, r):
    t = torch.from_numpy(np.ascontiguousarray(x)).reshape(1, 1, *x.shape)
    w = torch.from_numpy(h).reshape(1, 1, *h.shape)
    return torch.nn.functional.conv_transpose2d(t, w, stride=r)[0, 0].numpy()


class Peer:
    """One peer's level-by-level run, with the slice of each level's full
    result that subdiv keeps (found once by matching subdiv's levels)."""

    def __init__(self, name, up, up2, masks, kind, boundary, dtype):
        self.name, self.up, self.up2 = name, up, up2
        self.kind, self.boundary = kind, boundary
        self.masks = [(r, [c.astype(dtype) for c in cs]) for r, cs in masks]
        self.cuts = []

    def pad_of(self, r, cs):
        return 0 if self.boundary == "trim" else max(max(c.shape) for c in cs) // r + 2

    def level(self, x, k):
        """Full (uncut) result of level k on x, wrap-padded when periodic."""
        r, cs = self.masks[k]
        p = self.pad_of(r, cs)
        if self.kind == "curve":
            return self.up(pad_wrap(x, p, 0), cs[0], r, 0)
        if self.name == "torch2d" and len(cs) == 2:
            cs = [np.outer(cs[0], cs[1])]
        if len(cs) == 1:
            planes = [self.up2(pad_wrap(pad_wrap(x[..., d], p, 0), p, 1), cs[0], r) for d in range(x.shape[-1])]
            return np.stack(planes, axis=-1)
        y = self.up(pad_wrap(x, p, 1), cs[1], r, 1)
        return self.up(pad_wrap(y, p, 0), cs[0], r, 0)

    def calibrate(self, x, want):
        """Finds each level's cut against subdiv's levels `want`."""
        self.cuts = []
        for k, w in enumerate(want):
            full = self.level(x, k)
            cut = find_cut(full, w)
            if cut is None:
                raise SystemExit(f"{self.name}: level {k + 1} does not match subdiv's")
            self.cuts.append(cut)
            x = np.ascontiguousarray(full[cut])
        return x

    def run(self, x):
        for k, cut in enumerate(self.cuts):
            x = np.ascontiguousarray(self.level(x, k)[cut])
        return x


def find_cut(full, want, tol=1e-4):
    """The slice of `full` equal to `want` (leading axes searched for an offset)."""
    nax = want.ndim - 1
    ranges = [range(0, full.shape[a] - want.shape[a] + 1) for a in range(nax)]
    scale = max(1.0, float(np.abs(want).max()))
    for off in np.ndindex(*[len(rg) for rg in ranges]):
        cut = tuple(slice(o, o + want.shape[a]) for a, o in enumerate(off)) + (slice(None),)
        part = full[cut]
        if np.abs(part[:8] - want[:8]).max() <= tol * scale and np.abs(part - want).max() <= tol * scale:
            return cut
    return None


def timed(f, runs):
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def subdiv_bench(binary, wid, runs):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "b.json")
        subprocess.run(
            [binary, "bench", "--workload", wid, "--backend", "cpu", "--runs", str(runs), "--json", out],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        res = json.load(open(out))[0]
    if not res["checked"] or res["error"]:
        raise SystemExit(f"subdiv bench {wid} failed: {res['error']}")
    return res["median_s"], res["output_points"] * (res["output_bytes"] // res["output_points"] // 4)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--subdiv", default="target/release/subdiv", help="the subdiv binary to time")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--workloads", default=",".join(WORKLOADS))
    ap.add_argument("--json", help="also write the results here")
    a = ap.parse_args()
    rng = np.random.default_rng(14)
    peers = [("numpy", numpy_up, numpy_up2), ("scipy", scipy_up, scipy_up2)]
    if torch is not None:
        peers.append(("torch", torch_up, torch_up2))
        # Separable grids also as one conv_transpose2d with the outer product.
        peers.append(("torch2d", torch_up, torch_up2))
    print(f"peers: numpy {np.__version__}, scipy {scipy.__version__}, "
          f"torch {torch.__version__ if torch else 'not installed'}; f32, median of {a.runs}")
    print(f"{'id':4} {'tool':7} {'median ms':>10} {'ns/value':>9} {'vs subdiv':>10}")
    rows = []
    for wid in a.workloads.split(","):
        kind, kw, shape, levels, boundary = WORKLOADS[wid]
        masks = level_masks(kind, kw, levels)
        x = rng.uniform(-1, 1, size=shape)
        xin = x[..., 0] if kind == "grid" and shape[-1] == 1 else x
        ref = subdiv.refine(xin, levels=levels, boundary=boundary, grid=kind == "grid",
                            backend="reference", all_levels=True, **kw)
        ref = [np.asarray(v) for v in ref]
        ref = [v[..., None] if v.ndim == len(shape) - 1 else v for v in ref]
        mine_s, values = subdiv_bench(a.subdiv, wid, a.runs)
        print(f"{wid:4} {'subdiv':7} {mine_s * 1e3:10.2f} {mine_s / values * 1e9:9.3f} {'1.00':>10}")
        rows.append(dict(workload=wid, tool="subdiv cpu", median_s=mine_s, values=values))
        x32 = x.astype(np.float32)
        best = None
        for name, up, up2 in peers:
            if name == "torch2d" and (kind == "curve" or len(masks[0][1]) == 1):
                continue  # the same call as torch there
            p = Peer(name, up, up2, masks, kind, boundary, np.float32)
            p.calibrate(x32, ref)
            s = timed(lambda: p.run(x32), a.runs)
            print(f"{wid:4} {name:7} {s * 1e3:10.2f} {s / values * 1e9:9.3f} {s / mine_s:9.1f}×")
            rows.append(dict(workload=wid, tool=name, median_s=s, values=values))
            best = min(best or (s, name), (s, name))
        print(f"{wid:4} best peer {best[1]}: subdiv is {best[0] / mine_s:.1f}× faster")
        sys.stdout.flush()
    if a.json:
        json.dump(rows, open(a.json, "w"), indent=1)


if __name__ == "__main__":
    main()
