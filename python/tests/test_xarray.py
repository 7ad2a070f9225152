"""subdiv.xarray.refine: dims, name and attrs kept, coordinates refined from
where the library says the output points sit."""

import numpy as np
import pytest
import xarray as xr

import subdiv


def test_a_curve_keeps_dims_attrs_and_gets_its_coordinates_per_boundary(rng):
    v = rng.standard_normal(10)
    arr = xr.DataArray(v, dims=("x",), coords={"x": 10 + 0.5 * np.arange(10), "run": 3},
                       name="h", attrs={"units": "m"})
    # (first input index, count) per boundary for P(1,0,1/10), 2 levels.
    for boundary, first, count in (("extrapolate", 0.0, 37), ("reflect", 0.0, 37),
                                   ("trim", 1.5, 25), ("periodic", -2.25, 40)):
        got = subdiv.xarray.refine(arr, levels=2, boundary=boundary, backend="cpu")
        assert got.dims == ("x",) and got.name == "h" and got.attrs == {"units": "m"}
        assert int(got.coords["run"]) == 3
        np.testing.assert_array_equal(got.values, subdiv.refine(v, levels=2, boundary=boundary, backend="cpu"))
        want = 10 + 0.5 * (first + 0.25 * np.arange(count))
        np.testing.assert_allclose(got.coords["x"].values, want, rtol=0, atol=1e-12)


def test_a_grid_refines_both_coordinates_and_keeps_the_components(rng):
    v = rng.standard_normal((8, 6, 2))
    arr = xr.DataArray(
        v, dims=("y", "x", "c"),
        coords={"y": np.linspace(0, 7, 8) ** 2, "x": np.arange(6) * 2.0, "c": ["u", "v"],
                "label": ("x", list("abcdef"))},
        attrs={"source": "test"},
    )
    got = subdiv.xarray.refine(arr, grid=True, levels=1, scheme="ternary", boundary="extrapolate", backend="cpu")
    assert got.dims == ("y", "x", "c") and got.attrs == {"source": "test"}
    assert list(got.coords["c"].values) == ["u", "v"]
    assert "label" not in got.coords  # a non-index coordinate along a refined dim
    np.testing.assert_allclose(got.coords["x"].values, np.arange(16) * 2.0 / 3, atol=1e-12)
    # A non-uniform coordinate: linear between its input points.
    y = got.coords["y"].values
    assert y[0] == 0 and abs(y[-1] - 49) < 1e-12 and abs(y[3] - 1) < 1e-12 and abs(y[1] - 1 / 3) < 1e-12
    with pytest.raises(TypeError):
        subdiv.xarray.refine(v)
    with pytest.raises(ValueError, match="all_levels"):
        subdiv.xarray.refine(arr, grid=True, all_levels=True)
