"""subdiv.refine against the Rust library's f64 reference, and against masks
computed here, independently, from the papers' closed forms."""

from fractions import Fraction

import numpy as np
import pytest

import subdiv

BOUNDARIES = ["periodic", "trim", "extrapolate", "reflect"]

SCHEMES = [
    dict(scheme="binary", m=1, n=0, mu="1/10"),
    dict(scheme="binary", m=0, n=0, mu="1/16"),  # half-integer centre
    dict(scheme="binary", m=2, n=1, mu=0.04),
    dict(scheme="binary", m=3, n=0, mu=Fraction(1, 32)),
    dict(scheme="ternary", beta0=6.0),
    dict(scheme="ternary", beta0=2.26),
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


# --- independent masks: polynomial products with exact fractions ----------

def poly_mul(a, b):
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def binary_mask(m, n, mu):
    """q_{m,n,mu}(z) = alpha^m beta^n gamma_mu, lowest power first (paper 000, eq. 1-5)."""
    mu = Fraction(mu)
    alpha = [Fraction(1, 2), Fraction(1, 2)]
    beta = poly_mul(alpha, [Fraction(-1, 8), Fraction(10, 8), Fraction(-1, 8)])
    gamma = poly_mul(poly_mul(poly_mul(alpha, alpha), alpha), [8 * mu, 2 - 16 * mu, 8 * mu])
    q = gamma
    for _ in range(m):
        q = poly_mul(q, alpha)
    for _ in range(n):
        q = poly_mul(q, beta)
    return q


@pytest.mark.parametrize("m,n,mu", [(1, 0, "1/10"), (0, 0, "1/16"), (2, 1, "3/100"), (0, 2, "-1/7")])
def test_impulse_gives_the_mask(m, n, mu):
    # Periodic refinement of an impulse at index 0 on N points gives the
    # mask itself at fine indices 0..L-1 (no re-centring), zeros after.
    q = binary_mask(m, n, Fraction(mu))
    N = len(q)  # 2N > L: no wrap-around overlap
    x = np.zeros(N)
    x[0] = 1.0
    for backend in ("reference", "cpu"):
        out = subdiv.refine(x, m=m, n=n, mu=mu, backend=backend)
        want = np.array([float(c) for c in q] + [0.0] * (2 * N - len(q)))
        assert out.shape == (2 * N,)
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-15)


def test_ternary_stationary_weights():
    # beta0 = 2 gives gamma = 1/27 at every level: weights -13/180, 139/180,
    # 61/180, -7/180 (paper 002, eq. 2.3 with 90*gamma = 10/3).
    x = np.zeros(6)
    x[2] = 1.0
    out = subdiv.refine(x, scheme="ternary", beta0=2.0, backend="reference")
    w0, w1, w2, w3 = -13 / 180, 139 / 180, 61 / 180, -7 / 180
    # g_{3i+1} = w0 f_{i-1} + w1 f_i + w2 f_{i+1} + w3 f_{i+2}
    assert out[6] == pytest.approx(1.0)
    assert out[7] == pytest.approx(w1)
    assert out[8] == pytest.approx(w2)
    assert out[4] == pytest.approx(w2)
    assert out[5] == pytest.approx(w1)
    assert out[1] == pytest.approx(w3)
    assert out[2] == pytest.approx(w0)
    assert out[10] == pytest.approx(w0)
    assert out[11] == pytest.approx(w3)


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("job", range(len(SCHEMES)))
@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_curves_cpu_equal_reference(rng, boundary, job, dim):
    if not _supported(boundary):
        pytest.skip(f"boundary {boundary} not built")
    kw = SCHEMES[job]
    n = int(rng.integers(12, 40))
    data = rng.uniform(-1, 1, size=(n, dim)) if dim > 1 else rng.uniform(-1, 1, size=n)
    levels = int(rng.integers(0, 4))
    ref = subdiv.refine(data, levels=levels, boundary=boundary, backend="reference", **kw)
    fast, used = subdiv.refine_and_report(data, levels=levels, boundary=boundary, backend="cpu", **kw)
    assert used.startswith("cpu")
    assert fast.shape == ref.shape
    assert fast.ndim == data.ndim
    assert rel_err(fast, ref) <= 1e-12


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("job", [0, 1, 4])
@pytest.mark.parametrize("dim", [1, 3])
def test_grids_cpu_equal_reference(rng, boundary, job, dim):
    if not _supported(boundary):
        pytest.skip(f"boundary {boundary} not built")
    kw = SCHEMES[job]
    r, c = int(rng.integers(9, 20)), int(rng.integers(9, 20))
    shape = (r, c, dim) if dim > 1 else (r, c)
    data = rng.uniform(-1, 1, size=shape)
    ref = subdiv.refine(data, grid=True, levels=2, boundary=boundary, backend="reference", **kw)
    fast = subdiv.refine(data, grid=True, levels=2, boundary=boundary, backend="cpu", **kw)
    assert fast.shape == ref.shape and fast.ndim == data.ndim
    assert rel_err(fast, ref) <= 1e-12


def test_gpu_within_f32_bound(rng, gpu):
    data = rng.uniform(-1, 1, size=(100, 2))
    ref = subdiv.refine(data, levels=3, boundary="trim", backend="reference")
    # float64 data computed in f32: the caller is told, every time.
    with pytest.warns(subdiv.PrecisionWarning, match="f32"):
        out, used = subdiv.refine_and_report(data, levels=3, boundary="trim", backend="gpu")
    assert used.startswith("gpu")
    assert out.dtype == np.float64
    # f32 kernels: about 1e-7..1e-6 relative per level (docs/gpu.md, "Precision").
    assert rel_err(out, ref) <= 1e-5
    g = rng.uniform(-1, 1, size=(17, 23))
    gref = subdiv.refine(g, grid=True, levels=2, boundary="extrapolate", backend="reference")
    with pytest.warns(subdiv.PrecisionWarning):
        gout = subdiv.refine(g, grid=True, levels=2, boundary="extrapolate", backend="gpu")
    assert rel_err(gout, gref) <= 1e-5


def test_shapes_and_layouts(rng):
    c = rng.uniform(size=10)
    assert subdiv.refine(c, backend="cpu").shape == (20,)
    assert subdiv.refine(c[:, None], backend="cpu").shape == (20, 1)
    assert subdiv.refine(rng.uniform(size=(10, 3)), backend="cpu").shape == (20, 3)
    g = rng.uniform(size=(5, 6))
    assert subdiv.refine(g, grid=True, backend="cpu").shape == (10, 12)
    assert subdiv.refine(rng.uniform(size=(5, 6, 2)), grid=True, backend="cpu").shape == (10, 12, 2)
    # Non-contiguous and non-float input is read correctly.
    big = rng.uniform(size=(20, 3))
    view = big[::2, ::-1]
    np.testing.assert_array_equal(
        subdiv.refine(view, backend="cpu"), subdiv.refine(np.ascontiguousarray(view), backend="cpu")
    )
    ints = np.arange(10)
    np.testing.assert_array_equal(subdiv.refine(ints, backend="cpu"), subdiv.refine(ints.astype(float), backend="cpu"))


def test_all_levels(rng):
    data = rng.uniform(size=(12, 2))
    levels = subdiv.refine(data, levels=3, boundary="trim", all_levels=True, backend="reference")
    assert len(levels) == 3
    for k, lv in enumerate(levels, start=1):
        one = subdiv.refine(data, levels=k, boundary="trim", backend="reference")
        np.testing.assert_array_equal(lv, one)


def test_mu_exact_forms_agree(rng):
    data = rng.uniform(size=16)
    a = subdiv.refine(data, mu="1/10", backend="reference")
    b = subdiv.refine(data, mu=0.1, backend="reference")
    c = subdiv.refine(data, mu=Fraction(1, 10), backend="reference")
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_mask_as_path(tmp_path, rng):
    import json

    mask = SCHEMES[-1]["mask"]
    p = tmp_path / "dd.json"
    p.write_text(json.dumps(mask))
    data = rng.uniform(size=12)
    np.testing.assert_array_equal(
        subdiv.refine(data, scheme="custom", mask=str(p), backend="reference"),
        subdiv.refine(data, scheme="custom", mask=mask, backend="reference"),
    )


def test_analyze_matches_closed_forms():
    rep = subdiv.analyze(m=1, n=0, mu="1/10")
    # q_{1,0,mu} has (1+z)^4 as a factor: generation degree 3; symmetric
    # with tau = 3; sum rules hold (paper 000, Thm 2.1 and eq. 5).
    assert rep["sum_rules"] in (True, {"holds": True}) or rep["sum_rules"].get("holds", False)
    assert rep["generation_degree"] == 3
    assert rep["tau"] in (3, 3.0, "3")


def test_analyze_errors_are_value_errors():
    with pytest.raises(ValueError, match="mu"):
        subdiv.analyze(mu="abc")


def test_render_curve_returns_png_bytes(rng):
    pts = np.cumsum(rng.uniform(0.1, 1.0, size=(12, 2)), axis=0)
    png = subdiv.render(pts, levels=2, boundary="trim", backend="reference", size="320x240")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import struct

    # IHDR: width and height as asked.
    assert struct.unpack(">II", png[16:24]) == (320, 240)


def test_render_surface_to_a_file(tmp_path, rng, gpu):
    z = rng.uniform(size=(6, 7))
    out = tmp_path / "s.png"
    assert subdiv.render(z, grid=True, levels=2, boundary="reflect" if _supported("reflect") else "trim",
                         output=out, size="200x150", colormap=True) is None
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"


def test_render_errors():
    with pytest.raises(ValueError, match="size"):
        subdiv.render(np.arange(8.0), size="0x10")
    with pytest.raises(ValueError):
        subdiv.render(np.arange(8.0), size="100000x100000")
