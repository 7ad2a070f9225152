"""Every bad input raises ValueError with the command line's message; GPU
failures raise RuntimeError."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import subdiv


def test_non_finite_data():
    with pytest.raises(ValueError, match="non-finite"):
        subdiv.refine(np.array([0.0, 1.0, np.nan, 2.0]), backend="cpu")
    with pytest.raises(ValueError, match="non-finite"):
        subdiv.refine(np.array([[0.0, np.inf], [1.0, 2.0]]), grid=True, backend="reference")


def test_too_few_points():
    with pytest.raises(ValueError, match="too few points"):
        subdiv.refine(np.arange(4.0), boundary="trim", levels=4, m=4, n=2, backend="cpu")


def test_singular_beta0():
    with pytest.raises(ValueError, match="beta0"):
        subdiv.refine(np.arange(8.0), scheme="ternary", beta0=-1.0)


def test_bad_mu():
    with pytest.raises(ValueError, match="mu"):
        subdiv.refine(np.arange(8.0), mu="one tenth")
    with pytest.raises(ValueError, match="mu"):
        subdiv.refine(np.arange(8.0), mu=float("nan"))


def test_mask_breaking_sum_rules(tmp_path):
    bad = {"arity": 2, "mask": {"lo": 0, "coeffs": [0.5, 0.5, 0.5, 0.25]}}
    with pytest.raises(ValueError, match="sum rule"):
        subdiv.refine(np.arange(8.0), scheme="custom", mask=bad)
    # ... unless the caller opts out.
    out = subdiv.refine(np.arange(8.0), scheme="custom", mask=bad, allow_nonconvergent=True, backend="reference")
    assert out.shape == (16,)


def test_mask_file_that_does_not_parse(tmp_path):
    p = tmp_path / "m.json"
    p.write_text("{ not json")
    with pytest.raises(ValueError):
        subdiv.refine(np.arange(8.0), scheme="custom", mask=str(p))
    with pytest.raises(FileNotFoundError, match="keyword mask.*missing.json"):
        subdiv.refine(np.arange(8.0), scheme="custom", mask=str(tmp_path / "missing.json"))


def test_mask_with_another_scheme_is_refused():
    dd = {"arity": 2, "mask": {"lo": -3, "coeffs": ["-1/16", 0, "9/16", 1, "9/16", 0, "-1/16"]}}
    # (scheme="binary" is the default: with a mask it means "custom".)
    with pytest.raises(ValueError, match=r'mask= applies only to scheme="custom"'):
        subdiv.refine(np.arange(8.0), scheme="ternary", mask=dd)


def test_custom_without_mask():
    with pytest.raises(ValueError, match="mask"):
        subdiv.refine(np.arange(8.0), scheme="custom")


def test_bad_names():
    with pytest.raises(ValueError, match="boundary"):
        subdiv.refine(np.arange(8.0), boundary="mirror-ish")
    with pytest.raises(ValueError, match="backend"):
        subdiv.refine(np.arange(8.0), backend="tpu")
    with pytest.raises(ValueError, match="scheme"):
        subdiv.refine(np.arange(8.0), scheme="quaternary")


def test_bad_shapes_and_types():
    with pytest.raises(ValueError, match="shape"):
        subdiv.refine(np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="shape"):
        subdiv.refine(np.zeros(5), grid=True)
    with pytest.raises(ValueError):
        subdiv.refine(np.zeros((4, 5)))  # D = 5 > 4 components
    with pytest.raises(ValueError):
        subdiv.refine(np.array(["a", "b"]))
    with pytest.raises(ValueError):
        subdiv.refine(np.zeros(0))
    with pytest.raises(ValueError, match="levels"):
        subdiv.refine(np.arange(8.0), levels=-1)
    with pytest.raises(ValueError, match="m"):
        subdiv.refine(np.arange(8.0), m=-1)


def test_too_large():
    with pytest.raises(ValueError, match="too large"):
        subdiv.refine(np.arange(11.0), levels=30, backend="cpu")


def test_gpu_missing_is_runtime_error():
    # A process whose Vulkan loader finds no driver has no adapter.
    code = (
        "import numpy, subdiv\n"
        "try:\n"
        "    subdiv.refine(numpy.arange(8.0), backend='gpu')\n"
        "except RuntimeError as e:\n"
        "    print('RuntimeError:', e)\n"
    )
    env = dict(os.environ, VK_ICD_FILENAMES="/nonexistent.json", VK_DRIVER_FILES="/nonexistent.json",
               WGPU_BACKEND="vulkan")
    env.pop("CI", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert "RuntimeError:" in out.stdout, out.stdout + out.stderr
    assert "error:" not in out.stderr.lower().replace("runtimeerror", "")


def test_keyword_errors_name_the_keyword():
    with pytest.raises(ValueError, match="unknown keyword 'sise' for render; expected one of .*size"):
        subdiv.render(np.arange(8.0), sise="800x600")
    with pytest.raises(ValueError, match="unknown keyword 'max_ll' for analyze; expected one of .*max_l"):
        subdiv.analyze(max_ll=3)
    with pytest.raises(ValueError, match="keyword 'size' of render: invalid parameter size = 0x10"):
        subdiv.render(np.arange(8.0), size="0x10")
    with pytest.raises(ValueError, match="keyword 'azimuth' of render"):
        subdiv.render(np.arange(8.0), azimuth="left")
    with pytest.raises(ValueError, match="keyword 'levels' of analyze"):
        subdiv.analyze(levels=[1, 2])
    with pytest.raises(ValueError, match="keyword 'scheme' of analyze"):
        subdiv.analyze(scheme="quaternary")
    # A flag's spelling is not a keyword.
    with pytest.raises(ValueError, match="unknown keyword 'max-l'"):
        subdiv.analyze(**{"max-l": 3})


def test_keywords_take_text_numbers_and_numpy_scalars_alike():
    want = subdiv.analyze(m=0, n=1, mu="1/16", max_l=3)
    assert subdiv.analyze(m="0", n="1", mu="1/16", max_l="3") == want
    assert subdiv.analyze(m=np.int64(0), n=np.uint8(1), mu="1/16", max_l=np.int32(3)) == want
    # None and False leave the default, as an absent flag does.
    assert subdiv.analyze(m=0, n=1, mu="1/16", max_l=3, grid=False, work_budget=None) == want


def test_gpu_use_prints_no_xdg_warning(gpu):
    # Importing the package gives the process a valid XDG_RUNTIME_DIR (the
    # library itself sets no environment variable), so Mesa stays quiet.
    code = (
        "import numpy, subdiv\n"
        "subdiv.refine(numpy.arange(8.0), levels=2, backend='gpu')\n"
        "png = subdiv.render(numpy.arange(16.0).reshape(4, 4), grid=True, levels=1, boundary='trim')\n"
        "print('ok', len(png) > 0)\n"
    )
    env = dict(os.environ)
    env.pop("XDG_RUNTIME_DIR", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert "ok True" in out.stdout, out.stdout + out.stderr
    assert "XDG_RUNTIME_DIR" not in out.stderr, out.stderr
    assert "error:" not in out.stderr.lower(), out.stderr
