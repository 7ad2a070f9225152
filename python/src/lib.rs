//! `subdiv._subdiv`: the native half of the Python package. The Python half
//! (`py/subdiv/`) turns keyword arguments into these calls; everything that
//! decides a result — schemes, plans, boundaries, backends, checks — is the
//! Rust library's, so Python and the command line cannot disagree.

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use serde::de::DeserializeOwned;
use std::path::Path;
use subdiv::backend::{self, Backend, BackendUsed};
use subdiv::block::BlockPlan;
use subdiv::cpu::CpuOptions;
use subdiv::{Boundary, Curve, Data, Error, Grid, Precision, Scheme};

/// Input errors become `ValueError`, a missing file `FileNotFoundError`
/// (other file errors `OSError`), GPU failures `RuntimeError`; each carries
/// the library's message with the command line's flags spelled as this
/// package's keywords ([`keywords_for_flags`]).
fn py_err(e: Error) -> PyErr {
    let msg = keywords_for_flags(&e.to_string());
    match e {
        Error::Io { source, path, .. } => {
            let errno = source.raw_os_error().unwrap_or(0);
            let args = (errno, msg, path.display().to_string());
            match source.kind() {
                std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(args),
                std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(args),
                _ => PyOSError::new_err(args),
            }
        }
        Error::Gpu(_)
        | Error::NoAdapter(_)
        | Error::NoRenderAdapter(_)
        | Error::DeviceLimit { .. } => PyRuntimeError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// The switches among the command line's flags (they take no value).
const SWITCHES: &[&str] = &[
    "grid",
    "allow-nonconvergent",
    "all-levels",
    "no-separable",
    "no-fuse",
    "gpu-tiles",
    "colormap",
    "control-net",
    "no-axes",
    "json",
    "quick",
];

/// A library message with the command line's flags written as this
/// package's keywords: `--backend cpu` becomes `backend='cpu'`, `--grid`
/// `grid=True`, `--memory-budget` `memory_budget=`; the advice to stream
/// with `--memory-budget` becomes the advice to use `subdiv.dask.refine`.
fn keywords_for_flags(msg: &str) -> String {
    let msg = msg.replace(
        "stream it to a .npy file with --memory-budget",
        "refine it block by block with subdiv.dask.refine (e.g. into zarr)",
    );
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg.as_str();
    while let Some(at) = rest.find("--") {
        let (head, tail) = rest.split_at(at);
        out.push_str(head);
        let name_len = tail[2..]
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
            .unwrap_or(tail.len() - 2);
        let name = &tail[2..2 + name_len];
        let starts_word = head.is_empty() || head.ends_with([' ', '(', '`', '\'', '"']);
        if name.is_empty() || !starts_word || !name.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str("--");
            rest = &tail[2..];
            continue;
        }
        let key = name.replace('-', "_");
        let after = &tail[2 + name_len..];
        if SWITCHES.contains(&name) {
            out.push_str(&format!("{key}=True"));
            rest = after;
            continue;
        }
        // A value written after the flag (`--backend cpu`): quote it.
        let value = after
            .strip_prefix(' ')
            .map(|v| {
                let n = v
                    .find(|c: char| c.is_whitespace() || matches!(c, ',' | ';' | ')'))
                    .unwrap_or(v.len());
                &v[..n]
            })
            .filter(|v| !v.is_empty() && !v.starts_with("--") && *v != "to" && *v != "or");
        match value {
            Some(v) if v.parse::<f64>().is_ok() => {
                out.push_str(&format!("{key}={v}"));
                rest = &after[1 + v.len()..];
            }
            Some(v)
                if v.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "._/".contains(c)) =>
            {
                out.push_str(&format!("{key}='{v}'"));
                rest = &after[1 + v.len()..];
            }
            _ => {
                out.push_str(&format!("{key}="));
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// The scheme keywords as `subdiv._scheme_args` packs them: scheme, m, n,
/// mu (text), beta0, mask (JSON text or a path), mask is a path,
/// allow_nonconvergent.
type SchemeSpec = (String, u32, u32, String, f64, Option<String>, bool, bool);

fn scheme_from(s: &SchemeSpec) -> PyResult<Scheme> {
    scheme_of(&s.0, s.1, s.2, &s.3, s.4, s.5.as_deref(), s.6, s.7)
}

/// The input array as the engine's data (f64; f32 values widen exactly),
/// and whether it had no components axis.
fn input_of<T: numpy::Element + Copy + Into<f64>>(
    data: &PyReadonlyArrayDyn<'_, T>,
    grid: bool,
) -> PyResult<(Data, bool)> {
    let (shape, dim) = shape_of(data.shape(), grid)?;
    let scalar = data.ndim() == shape.len();
    // Read straight from numpy's buffer when it is contiguous; the engine
    // takes one copy as its input (1/r^K of the output).
    let values: Vec<f64> = match data.as_slice() {
        Ok(s) => s.iter().map(|&x| x.into()).collect(),
        Err(_) => data.as_array().iter().map(|&x| x.into()).collect(),
    };
    Ok((data_of(values, &shape, dim)?, scalar))
}

/// The input array (float64 or float32) as the engine's data.
fn any_input_of(data: &Bound<'_, PyAny>, grid: bool) -> PyResult<(Data, bool)> {
    if let Ok(a) = data.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        return input_of(&a, grid);
    }
    let a = data.extract::<PyReadonlyArrayDyn<'_, f64>>()?;
    input_of(&a, grid)
}

/// The scheme named by the Python keywords (see `subdiv.refine`).
#[allow(clippy::too_many_arguments)]
fn scheme_of(
    scheme: &str,
    m: u32,
    n: u32,
    mu: &str,
    beta0: f64,
    mask: Option<&str>,
    mask_is_path: bool,
    allow_nonconvergent: bool,
) -> PyResult<Scheme> {
    // A mask with another scheme would be ignored: refused, as on the command line.
    subdiv::scheme_args::check_custom_only(
        scheme == "custom",
        mask.is_some(),
        allow_nonconvergent,
        subdiv::scheme_args::Spelling::PYTHON,
    )
    .map_err(py_err)?;
    match scheme {
        "binary" => {
            // The command line's own parser: exact for p/q, the same messages.
            let mu = subdiv::scheme_args::parse_real("mu", mu).map_err(py_err)?;
            Scheme::binary(m, n, mu.value).map_err(py_err)
        }
        "ternary" => Scheme::ternary(beta0).map_err(py_err),
        "custom" => {
            let mask = mask.ok_or_else(|| {
                value_err("scheme=\"custom\" needs mask= (a dict in the JSON format, or a path)")
            })?;
            if mask_is_path {
                subdiv::custom::load_custom(Path::new(mask), allow_nonconvergent)
            } else {
                subdiv::custom::parse_custom(mask, Path::new("<mask dict>"), allow_nonconvergent)
            }
            .map_err(py_err)
        }
        other => Err(value_err(format!(
            "invalid parameter scheme = {other}: use \"binary\", \"ternary\" or \"custom\""
        ))),
    }
}

fn boundary_of(s: &str) -> PyResult<Boundary> {
    s.parse::<Boundary>().map_err(py_err)
}

fn backend_of(s: &str) -> PyResult<Backend> {
    s.parse::<Backend>().map_err(py_err)
}

/// `(points, D)` of a curve array `(N,)` or `(N, D)`; `(rows, cols, D)` of
/// a grid array `(R, C)` or `(R, C, D)`.
fn shape_of(shape: &[usize], grid: bool) -> PyResult<(Vec<usize>, usize)> {
    match (grid, shape) {
        (false, [n]) => Ok((vec![*n], 1)),
        (false, [n, d]) if *d > subdiv::data::MAX_DIM => Err(value_err(format!(
            "a curve is an array of shape (N,) or (N, D) with D = 1..={} components, got \
             shape ({n}, {d}); pass grid=True to refine it as an {n}×{d} grid",
            subdiv::data::MAX_DIM
        ))),
        (false, [n, d]) => Ok((vec![*n], *d)),
        (true, [r, c]) => Ok((vec![*r, *c], 1)),
        (true, [r, c, d]) => Ok((vec![*r, *c], *d)),
        (false, s) => Err(value_err(format!(
            "a curve is an array of shape (N,) or (N, D), got {s:?}; pass grid=True for a grid"
        ))),
        (true, s) => Err(value_err(format!(
            "a grid is an array of shape (R, C) or (R, C, D), got {s:?}"
        ))),
    }
}

fn data_of(values: Vec<f64>, shape: &[usize], dim: usize) -> PyResult<Data> {
    match shape {
        [_] => Curve::new(dim, values).map(Data::Curve).map_err(py_err),
        [r, c] => Grid::new(*r, *c, dim, values)
            .map(Data::Grid)
            .map_err(py_err),
        _ => Err(value_err("curves and grids only")),
    }
}

/// The numpy shape of refined data, in the layout of its input.
fn out_shape(d: &Data, scalar: bool) -> Vec<usize> {
    let mut s = match d {
        Data::Curve(c) => vec![c.len()],
        Data::Grid(g) => vec![g.rows, g.cols],
    };
    if !scalar {
        s.push(d.dim());
    }
    s
}

fn to_numpy<'py>(py: Python<'py>, d: Data, scalar: bool) -> PyResult<Bound<'py, PyAny>> {
    let shape = out_shape(&d, scalar);
    let values = match d {
        Data::Curve(c) => c.data,
        Data::Grid(g) => g.data,
    };
    // The engine's vector becomes the array's buffer: no copy.
    Ok(values.into_pyarray(py).reshape(shape)?.into_any())
}

/// f32 values of `shape` (points per axis), with `dim` components unless
/// `scalar`, as a numpy array that owns them.
fn f32_to_numpy<'py>(
    py: Python<'py>,
    values: Vec<f32>,
    shape: &[usize],
    dim: usize,
    scalar: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = shape.to_vec();
    if !scalar {
        shape.push(dim);
    }
    Ok(values.into_pyarray(py).reshape(shape)?.into_any())
}

/// What ran, for `subdiv.BackendUsed`: the words (as the CLI prints them),
/// the backend's name and the precision it computed in.
type Used = (String, String, String);

fn used_of(u: &BackendUsed, precision: Precision) -> Used {
    let name = match u {
        BackendUsed::Cpu => "cpu",
        BackendUsed::Reference => "reference",
        BackendUsed::Gpu { .. } => "gpu",
    };
    let precision = match precision {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    };
    let words = match (u, precision) {
        (BackendUsed::Cpu, "f32") => "cpu (fast f32)".to_string(),
        _ => u.to_string(),
    };
    (words, name.into(), precision.into())
}

/// Where the last level's points sit per axis: `(origin, step)` in input
/// indices.
type AxesOut = Vec<(f64, f64)>;

/// Where a refinement's last level goes when it is not returned: the
/// caller's array (written band by band, straight into its buffer) or a
/// `.npy` file.
enum Target<'py> {
    Memory,
    Array(numpy::PyReadwriteArrayDyn<'py, f64>),
    Array32(numpy::PyReadwriteArrayDyn<'py, f32>),
    File(String),
}

/// The bands of a stream written into a C-contiguous buffer of `len`
/// values at `addr` (f32 or f64): the library hands each band with the
/// index of its first value.
fn bands_into(addr: usize, len: usize, single: bool) -> subdiv::BandFn {
    subdiv::BandFn::new(move |first, v| {
        let first = first as usize;
        if first + v.len() > len {
            return Err(Error::Shape(format!(
                "a band of {} values at {first} does not fit the {len} values of out",
                v.len()
            )));
        }
        // SAFETY: `addr` is the data pointer of a C-contiguous, writable
        // numpy array of `len` elements of this type, borrowed mutably
        // (numpy's borrow checker) for the whole refinement, which ends
        // before the borrow does; bands never overlap and lie within it.
        unsafe {
            if single {
                let p = (addr as *mut f32).add(first);
                for (k, &x) in v.iter().enumerate() {
                    *p.add(k) = x as f32;
                }
            } else {
                let p = (addr as *mut f64).add(first);
                std::ptr::copy_nonoverlapping(v.as_ptr(), p, v.len());
            }
        }
        Ok(())
    })
}

/// The progress reports as `tick(done, total)` calls to a Python callable
/// (with the GIL taken for each), which may raise — `KeyboardInterrupt`
/// from a Ctrl-C it checks for, or the caller's own error — to stop the
/// run at that band, tile or level. The first error is kept in `raised`.
fn progress_to(
    tick: Py<PyAny>,
    raised: std::sync::Arc<std::sync::Mutex<Option<PyErr>>>,
) -> subdiv::progress::ProgressFn {
    use subdiv::progress::Progress;
    let total = std::sync::atomic::AtomicU64::new(0);
    subdiv::progress::ProgressFn::cancellable(move |p| {
        let (done, all) = match p {
            Progress::Start { total: t, .. } => {
                total.store(t, std::sync::atomic::Ordering::Relaxed);
                (0, t)
            }
            Progress::Step { done } => (done, total.load(std::sync::atomic::Ordering::Relaxed)),
            Progress::End => return true,
        };
        Python::attach(
            |py| match py.check_signals().and_then(|_| tick.call1(py, (done, all))) {
                Ok(_) => true,
                Err(e) => {
                    raised.lock().unwrap().get_or_insert(e);
                    false
                }
            },
        )
    })
}

/// Refines `data` (a float64 or float32 array) through the library's door
/// on `backend`; returns `(levels, used)` with the last level only unless
/// `all_levels` (then levels 1..=K). float32 input is computed in f32
/// (the fast CPU backend as the Dask path's blocks; the GPU always is) and
/// comes back as float32, float64 as float64.
///
/// With `out` (a C-contiguous writable array of the result's shape and
/// dtype) or `npy` (a path) the last level is streamed there in bands
/// (under `budget` bytes when given) and no level is returned. `tick`, when
/// given, is called as `tick(done, total)` at each band, tile or level
/// (the run's cancellation points); an error it raises stops the run and is
/// raised here. Also returns where the last level's points sit per axis,
/// `(origin, step)` in input indices (the library's `Refined::axes`:
/// output point `i` at input index `origin + i·step`).
#[pyfunction]
#[pyo3(signature = (data, grid, spec, levels, boundary, backend, all_levels, out=None, npy=None, budget=None, tick=None))]
#[allow(clippy::too_many_arguments)]
fn refine<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    grid: bool,
    spec: SchemeSpec,
    levels: usize,
    boundary: &str,
    backend: &str,
    all_levels: bool,
    out: Option<&Bound<'py, PyAny>>,
    npy: Option<String>,
    budget: Option<u64>,
    tick: Option<Py<PyAny>>,
) -> PyResult<(Vec<Bound<'py, PyAny>>, Used, AxesOut)> {
    let scheme = scheme_from(&spec)?;
    let boundary = boundary_of(boundary)?;
    let backend = backend_of(backend)?;
    let single = data.extract::<PyReadonlyArrayDyn<'py, f32>>().is_ok();
    let (input, scalar) = any_input_of(data, grid)?;
    let dim = input.dim();
    let mut target = match (out, npy) {
        (Some(o), _) => {
            if let Ok(a) = o.extract::<numpy::PyReadwriteArrayDyn<'py, f32>>() {
                Target::Array32(a)
            } else {
                Target::Array(o.extract::<numpy::PyReadwriteArrayDyn<'py, f64>>()?)
            }
        }
        (None, Some(p)) => Target::File(p),
        (None, None) => Target::Memory,
    };
    let precision = if single {
        Precision::F32
    } else {
        Precision::F64
    };
    let sink = match &mut target {
        Target::Memory | Target::File(_) => None,
        Target::Array(a) => {
            let s = a
                .as_slice_mut()
                .map_err(|_| value_err("invalid parameter out: a C-contiguous array"))?;
            Some(bands_into(s.as_mut_ptr() as usize, s.len(), false))
        }
        Target::Array32(a) => {
            let s = a
                .as_slice_mut()
                .map_err(|_| value_err("invalid parameter out: a C-contiguous array"))?;
            Some(bands_into(s.as_mut_ptr() as usize, s.len(), true))
        }
    };
    let file = match &target {
        Target::File(p) => Some(std::path::PathBuf::from(p)),
        _ => None,
    };
    let raised = std::sync::Arc::new(std::sync::Mutex::new(None::<PyErr>));
    let progress = tick.map(|t| progress_to(t, raised.clone()));
    type Out = (Vec<Data>, Used, AxesOut);
    let result = py.detach(move || -> subdiv::Result<Out> {
        // The library's one door: the same job, plan and checks as the CLI.
        let mut job = subdiv::Job::new(input, scheme, levels, boundary);
        job.options.precision = precision;
        job.options.memory_budget = budget;
        if let Some(p) = progress {
            job.options.progress = p;
        }
        if all_levels {
            job = job.every_level();
        } else if let Some(to) = sink {
            job = job.bands_to(to, precision);
        } else if let Some(path) = file {
            job = job.stream_to(path, precision);
        }
        let r = subdiv::refine(&job, backend)?;
        let used = used_of(&r.used, r.precision);
        let axes = r.axes.iter().map(|a| (a.origin, a.step)).collect();
        Ok((r.into_levels(), used, axes))
    });
    drop(target);
    if let Some(e) = raised.lock().unwrap().take() {
        return Err(e);
    }
    let (levels_out, used, axes) = result.map_err(py_err)?;
    let arrays = levels_out
        .into_iter()
        .map(|d| {
            if !single {
                return to_numpy(py, d, scalar);
            }
            let shape = match &d {
                Data::Curve(c) => vec![c.len()],
                Data::Grid(g) => vec![g.rows, g.cols],
            };
            let v: Vec<f32> = d.values().iter().map(|&x| x as f32).collect();
            f32_to_numpy(py, v, &shape, dim, scalar)
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok((arrays, used, axes))
}

/// A whole-array job planned once and refined block by block (the Dask
/// path): `subdiv.dask` builds one per process and reuses it for every chunk.
#[pyclass(frozen)]
struct Plan {
    inner: BlockPlan,
}

#[pymethods]
impl Plan {
    #[new]
    fn new(
        shape: Vec<usize>,
        dim: usize,
        spec: SchemeSpec,
        levels: usize,
        boundary: &str,
    ) -> PyResult<Self> {
        let scheme = scheme_from(&spec)?;
        let boundary = boundary_of(boundary)?;
        let opts = CpuOptions::default();
        if !matches!(shape.len(), 1 | 2) {
            return Err(value_err(format!(
                "a plan is for a curve or a grid, got shape {shape:?}"
            )));
        }
        let inner =
            BlockPlan::new(&shape, dim, &scheme, levels, boundary, &opts).map_err(py_err)?;
        Ok(Plan { inner })
    }

    /// Points per axis of the whole output.
    fn output_shape(&self) -> Vec<usize> {
        self.inner.output_shape().to_vec()
    }

    /// Whether input windows wrap around the array's ends (periodic).
    fn wraps(&self) -> bool {
        self.inner.wraps()
    }

    /// Inclusive input index windows per axis for inclusive output ranges `out`.
    fn input_window(&self, out: Vec<(i64, i64)>) -> PyResult<Vec<(i64, i64)>> {
        self.inner.input_window(&out).map_err(py_err)
    }

    /// Refines the output box `out` from its input window (f64 or f32 array
    /// of the window's points, components last); returns the block, in the
    /// input's precision, shaped like the window.
    fn refine_block<'py>(
        &self,
        py: Python<'py>,
        out: Vec<(i64, i64)>,
        window: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dims: Vec<usize> = out
            .iter()
            .map(|&(a, b)| (b - a + 1).max(0) as usize)
            .collect();
        if let Ok(w) = window.extract::<PyReadonlyArrayDyn<'py, f32>>() {
            let shape = block_shape(&dims, w.ndim(), self.inner.dim());
            let v = block(py, &self.inner, &out, &w)?;
            return Ok(v.into_pyarray(py).reshape(shape)?.into_any());
        }
        let w = window.extract::<PyReadonlyArrayDyn<'py, f64>>()?;
        let shape = block_shape(&dims, w.ndim(), self.inner.dim());
        let v = block(py, &self.inner, &out, &w)?;
        Ok(v.into_pyarray(py).reshape(shape)?.into_any())
    }
}

fn block_shape(dims: &[usize], ndim: usize, dim: usize) -> Vec<usize> {
    let mut s = dims.to_vec();
    if ndim > dims.len() {
        s.push(dim);
    }
    s
}

fn block<T: subdiv::cpu::Float + numpy::Element>(
    py: Python<'_>,
    plan: &BlockPlan,
    out: &[(i64, i64)],
    w: &PyReadonlyArrayDyn<'_, T>,
) -> PyResult<Vec<T>> {
    if let Ok(s) = w.as_slice() {
        // Contiguous: the kernels read numpy's buffer in place.
        let s: &[T] = s;
        return py.detach(|| plan.refine_block(out, s)).map_err(py_err);
    }
    let owned: Vec<T> = w.as_array().iter().copied().collect();
    py.detach(|| plan.refine_block(out, &owned)).map_err(py_err)
}

/// The fields a struct deserializes (its keywords), read from its
/// `Deserialize` impl: serde hands them to `deserialize_struct`.
fn fields_of<T: DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{self, Visitor};
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields read"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map
            enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// The keyword arguments of `what` (a JSON object from `subdiv/__init__.py`)
/// as the library's option struct `T`, with errors that name the keyword:
/// an unknown one with the list of those `what` takes, a bad value with
/// the message of the parser the command line's flag uses.
fn from_keywords<T: DeserializeOwned>(what: &str, json: &str) -> PyResult<T> {
    use serde_json::{Map, Value};
    let map: Map<String, Value> = serde_json::from_str(json)
        .map_err(|e| value_err(format!("keywords of {what} are not a JSON object: {e}")))?;
    let known = fields_of::<T>();
    if let Some(k) = map.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(value_err(format!(
            "unknown keyword '{k}' for {what}; expected one of {}",
            known.join(", ")
        )));
    }
    serde_json::from_value(Value::Object(map.clone())).map_err(|e| {
        // Every field has a default, so each keyword can be read alone:
        // the first that fails alone is the one to name.
        let bad = map.iter().find_map(|(k, v)| {
            let one: Map<String, Value> = [(k.clone(), v.clone())].into_iter().collect();
            serde_json::from_value::<T>(Value::Object(one))
                .err()
                .map(|e| (k, e))
        });
        match bad {
            Some((k, e)) => value_err(format!("invalid value for keyword '{k}' of {what}: {e}")),
            None => value_err(format!("invalid keywords for {what}: {e}")),
        }
    })
}

/// `subdiv analyze` with the keywords of `subdiv.analyze` as a JSON object
/// (the fields of [`subdiv::analyze::AnalyzeRequest`]); returns the
/// `--json` report as text.
#[pyfunction]
fn analyze_json(py: Python<'_>, keywords: &str) -> PyResult<String> {
    let request: subdiv::analyze::AnalyzeRequest = from_keywords("analyze", keywords)?;
    let report = py
        .detach(|| subdiv::analyze::render(&request))
        .map_err(py_err)?;
    serde_json::to_string(&report.json).map_err(|e| value_err(e.to_string()))
}

/// `subdiv render` on `data`: `options` are the picture keywords of
/// `subdiv.render` as a JSON object (the fields of
/// [`subdiv::render::RenderOptions`], `output` included); returns the
/// files written and what refined.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn render(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    grid: bool,
    spec: SchemeSpec,
    levels: usize,
    boundary: &str,
    backend: &str,
    options: &str,
) -> PyResult<(Vec<String>, String)> {
    let options: subdiv::render::RenderOptions = from_keywords("render", options)?;
    let scheme = scheme_from(&spec)?;
    let boundary = boundary_of(boundary)?;
    let backend = backend_of(backend)?;
    let (input, _) = any_input_of(data, grid)?;
    let (files, used) = py
        .detach(|| {
            let how = subdiv::render::job::Refinement {
                scheme: &scheme,
                levels,
                boundary,
            };
            subdiv::render::job::render_data(&options, &input, how, backend)
        })
        .map_err(py_err)?;
    Ok((
        files.iter().map(|p| p.display().to_string()).collect(),
        used,
    ))
}

/// Whether `analyze` proves P(`m`, `n`, `mu`) divergent, cheaply: when a
/// transition matrix of its difference scheme (the C^0 test's) has spectral
/// radius above 1, no power of the difference scheme contracts, so the
/// scheme does not converge and the differences grow level by level.
/// Returns the reason in words, or `None` (not proved; the full analysis
/// may still find more).
#[pyfunction]
fn diverges(py: Python<'_>, m: u32, n: u32, mu: &str) -> PyResult<Option<String>> {
    use subdiv::analyze::{budget::Limits, smoothness, symbol};
    let mu = subdiv::scheme_args::parse_real("mu", mu).map_err(py_err)?;
    subdiv::scheme::check_binary(m, n, mu.value).map_err(py_err)?;
    Ok(py.detach(|| {
        let mask = subdiv::scheme::binary_mask(m, n, mu.value);
        let exact = mu
            .exact
            .as_ref()
            .map(|e| symbol::binary_mask_exact(m, n, e));
        let f = symbol::Factored::new(&mask, exact.as_ref());
        let facts = symbol::symbol_facts(&mask, exact.as_ref(), &f);
        let c = smoothness::continuity(&f, facts.sum_rules, &Limits::max_l(2).clock(1.0));
        c.tests
            .first()
            .filter(|t| t.k == 0 && !t.proved)
            .and_then(|t| t.hopeless)
            .filter(|rho| *rho > 1.0)
            .map(|rho| {
                format!(
                    "its difference scheme has a transition matrix of spectral radius {rho:.4} > 1"
                )
            })
    }))
}

/// Whether a GPU adapter opens, and its description.
#[pyfunction]
fn gpu_info(py: Python<'_>) -> Option<String> {
    py.detach(|| backend::gpu_info().ok())
}

#[pymodule]
fn _subdiv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The library sets no environment variable itself: give Mesa's drivers
    // a valid XDG_RUNTIME_DIR (else they print "error: XDG_RUNTIME_DIR is
    // invalid or not set") once, at import, before any wgpu instance.
    subdiv::gpu::ensure_runtime_dir();
    m.add_function(wrap_pyfunction!(refine, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_json, m)?)?;
    m.add_function(wrap_pyfunction!(gpu_info, m)?)?;
    m.add_function(wrap_pyfunction!(diverges, m)?)?;
    m.add("MAX_OUTPUT_VALUES", subdiv::MAX_OUTPUT_VALUES as u64)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_class::<Plan>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
