//! NumPy `.npy` arrays through `npyz`.
//!
//! Reading accepts float64 and float32 (either byte order, C or Fortran order):
//! curves as shape `(points, D)` or `(points,)` (D = 1), grids as
//! `(rows, cols)` (scalar) or `(rows, cols, D)`. Writing produces
//! little-endian float64 in C order: `(points, D)` for curves, `(rows, cols)`
//! for scalar grids and `(rows, cols, D)` otherwise.
//!
//! A file is read header first: the magic, a header of at most
//! [`MAX_HEADER_BYTES`] (nested at most [`MAX_HEADER_DEPTH`] deep), and a
//! shape of at most [`crate::limits::MAX_INPUT_VALUES`] values are checked before
//! any data is read; then the data must be exactly what the header declares
//! (checked against the file's size for a regular file, by reading at most
//! one byte past it otherwise): a short file and trailing bytes are errors.
//! [`read_path`] reads the data in blocks straight into the f64 values (no
//! copy of the file's bytes is held), after checking a memory budget
//! against the header's count.

use crate::data::{Curve, Data, Grid, MAX_DIM};
use crate::error::{excerpt, Error, Result};
use npyz::WriterBuilder;
use std::io::{Read, Write};
use std::path::Path;

/// The longest `.npy` header read, in bytes (NumPy itself refuses headers
/// over 10,000 bytes by default).
pub const MAX_HEADER_BYTES: usize = 64 << 10;

/// The deepest nesting of brackets in an `.npy` header (a real one nests 2).
pub const MAX_HEADER_DEPTH: usize = 8;

/// The fixed part before the header text: magic, version, header length.
fn preamble(bytes: &[u8]) -> std::result::Result<(usize, usize), String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an .npy file (missing the \\x93NUMPY magic)".into());
    }
    let (len, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        2 | 3 => return Err("the header is cut short".into()),
        v => return Err(format!("unsupported .npy version {v}")),
    };
    if len > MAX_HEADER_BYTES {
        return Err(format!(
            "the header is {len} bytes long, over the limit of {MAX_HEADER_BYTES}"
        ));
    }
    Ok((start, start + len))
}

/// The shape and header length of an `.npy` file, read without trusting them:
/// the element count is computed with overflow checks before any data is read.
fn prescan(bytes: &[u8]) -> std::result::Result<(Vec<u64>, usize), String> {
    let (start, end) = preamble(bytes)?;
    if end > bytes.len() {
        return Err("the header is cut short".into());
    }
    let text = String::from_utf8_lossy(&bytes[start..end]);
    // npyz parses the header recursively: refuse deep nesting first.
    let mut depth = 0usize;
    for c in text.chars() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > MAX_HEADER_DEPTH {
            return Err(format!(
                "the header nests deeper than {MAX_HEADER_DEPTH} levels"
            ));
        }
    }
    let shape_at = text.find("'shape'").ok_or("the header has no 'shape'")?;
    let rest = &text[shape_at..];
    let open = rest
        .find('(')
        .ok_or("the header's 'shape' is not a tuple")?;
    let close = rest
        .find(')')
        .ok_or("the header's 'shape' is not a tuple")?;
    if close < open {
        return Err("the header's 'shape' is not a tuple".into());
    }
    let shape = rest[open + 1..close]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.trim_end_matches('L')
                .parse::<u64>()
                .map_err(|_| format!("shape entry \"{}\" is not a size", excerpt(s)))
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    Ok((shape, end))
}

/// What the header declares: shape, element count, bytes per element, and
/// where the data start.
struct Declared {
    shape: Vec<u64>,
    count: usize,
    item: usize,
    data_start: usize,
}

impl Declared {
    /// Bytes of data the header declares.
    fn data_bytes(&self) -> u64 {
        self.count as u64 * self.item as u64
    }
}

/// Checks the header at the start of `bytes` (which must hold all of it).
fn declared(bytes: &[u8], origin: &Path) -> Result<Declared> {
    let (shape, data_start) = prescan(bytes).map_err(|r| parse_err(origin, r))?;
    let count = shape
        .iter()
        .try_fold(1u64, |a, &d| a.checked_mul(d))
        .filter(|&c| c <= crate::limits::MAX_INPUT_VALUES as u64)
        .ok_or_else(|| {
            parse_err(
                origin,
                format!(
                    "shape {} holds more than {} values, the limit for an input",
                    shape_text(&shape),
                    crate::limits::MAX_INPUT_VALUES
                ),
            )
        })? as usize;
    let npy = npyz::NpyFile::new(&bytes[..data_start])
        .map_err(|e| parse_err(origin, excerpt(&e.to_string())))?;
    let dtype = npy.dtype();
    let item = match &dtype {
        npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => {
            t.num_bytes().filter(|&s| s == 4 || s == 8).unwrap_or(0)
        }
        _ => 0,
    };
    if item == 0 {
        return Err(parse_err(
            origin,
            format!(
                "dtype {} is not supported; save the array as float64 or float32",
                excerpt(&dtype.descr())
            ),
        ));
    }
    Ok(Declared {
        shape,
        count,
        item,
        data_start,
    })
}

/// Reads an `.npy` file header first and then exactly the data it declares
/// (see the module docs for the checks); returns the whole file's bytes.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    let io_err = |e| Error::io("read", path, e);
    let file = std::fs::File::open(path).map_err(io_err)?;
    let meta = file.metadata().map_err(io_err)?;
    let mut r = std::io::BufReader::new(file);
    // Magic, version and header length first, then the header itself.
    let mut bytes = Vec::new();
    (&mut r).take(12).read_to_end(&mut bytes).map_err(io_err)?;
    let (_, end) = preamble(&bytes).map_err(|m| parse_err(path, m))?;
    let more = end.saturating_sub(bytes.len()) as u64;
    (&mut r)
        .take(more)
        .read_to_end(&mut bytes)
        .map_err(io_err)?;
    let d = declared(&bytes, path)?;
    let want = d.data_start as u64 + d.data_bytes();
    if meta.is_file() && meta.len() != want {
        return Err(size_mismatch(&d, meta.len(), true, path));
    }
    // One byte past the declared end tells trailing data apart from none,
    // also where the size is unknown (a pipe, /dev/zero).
    let more = want + 1 - bytes.len() as u64;
    if meta.is_file() {
        bytes.reserve_exact(more as usize);
    }
    r.take(more).read_to_end(&mut bytes).map_err(io_err)?;
    if bytes.len() as u64 != want {
        return Err(size_mismatch(&d, bytes.len() as u64, false, path));
    }
    Ok(bytes)
}

/// The error for data of `file_len` bytes in all where the header declares
/// otherwise; `exact` is false where only "at least one byte too many" is known.
fn size_mismatch(d: &Declared, file_len: u64, exact: bool, origin: &Path) -> Error {
    let have = file_len.saturating_sub(d.data_start as u64);
    let need = d.data_bytes();
    let shape = shape_text(&d.shape);
    let reason = if have < need {
        format!("the file is cut short: shape {shape} needs {need} bytes of data, it has {have}")
    } else {
        let extra = if exact {
            format!("{} bytes", have - need)
        } else {
            "more bytes".to_string()
        };
        format!(
            "{extra} follow the data of shape {shape} ({need} bytes); the file must hold one array and nothing after it"
        )
    };
    parse_err(origin, reason)
}

fn parse_err(origin: &Path, reason: impl Into<String>) -> Error {
    Error::Parse {
        path: origin.to_path_buf(),
        reason: reason.into(),
    }
}

fn shape_text(shape: &[u64]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Reads the values of an `.npy` file in C order as f64, with its shape.
pub fn parse_array(bytes: &[u8], origin: &Path) -> Result<(Vec<usize>, Vec<f64>)> {
    let d = declared(bytes, origin)?;
    let want = d.data_start as u64 + d.data_bytes();
    if bytes.len() as u64 != want {
        return Err(size_mismatch(&d, bytes.len() as u64, true, origin));
    }
    let npy = npyz::NpyFile::new(bytes).map_err(|e| parse_err(origin, excerpt(&e.to_string())))?;
    let fortran = npy.order() == npyz::Order::Fortran;
    let big = big_endian(&bytes[..d.data_start]);
    let mut stored = reserve(d.count, origin)?;
    decode(&bytes[d.data_start..], d.item, big, &mut stored);
    finish_array(&d.shape, stored, fortran, origin)
}

/// Whether the header (the file's bytes up to its data) declares big-endian
/// data: its `descr` starts with `>` (or `=`/`|` on a big-endian host).
fn big_endian(header: &[u8]) -> bool {
    let text = String::from_utf8_lossy(header);
    let order = text.find("'descr'").and_then(|at| {
        let rest = &text[at + "'descr'".len()..];
        let q = rest.find(['\'', '"'])?;
        rest[q + 1..].chars().next()
    });
    match order {
        Some('>') => true,
        Some('<') => false,
        _ => cfg!(target_endian = "big"),
    }
}

/// An empty vector with room for `count` values, or [`Error::OutOfMemory`]-style
/// refusal naming the input when the system has no room for them.
fn reserve(count: usize, origin: &Path) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(count).map_err(|_| {
        parse_err(
            origin,
            format!(
                "cannot hold its {count} values ({} bytes as f64) in memory",
                count as u64 * 8
            ),
        )
    })?;
    Ok(v)
}

/// Appends the values of raw data bytes (`item` 4 or 8 bytes each, whole
/// items only) to `out` as f64.
fn decode(bytes: &[u8], item: usize, big: bool, out: &mut Vec<f64>) {
    for c in bytes.chunks_exact(item) {
        let v = match (item, big) {
            (8, false) => f64::from_le_bytes(c.try_into().expect("8 bytes")),
            (8, true) => f64::from_be_bytes(c.try_into().expect("8 bytes")),
            (_, false) => f64::from(f32::from_le_bytes(c.try_into().expect("4 bytes"))),
            (_, true) => f64::from(f32::from_be_bytes(c.try_into().expect("4 bytes"))),
        };
        out.push(v);
    }
}

/// The values in file order (`stored`) as C-order values of `shape`, each
/// checked to be finite.
fn finish_array(
    shape: &[u64],
    stored: Vec<f64>,
    fortran: bool,
    origin: &Path,
) -> Result<(Vec<usize>, Vec<f64>)> {
    let shape: Vec<usize> = shape.iter().map(|&d| d as usize).collect();
    // A Fortran-order file is reordered once (the one copy of its values).
    let values = if fortran && shape.len() > 1 {
        let mut strides = vec![1usize; shape.len()];
        for a in 1..shape.len() {
            strides[a] = strides[a - 1] * shape[a - 1];
        }
        let mut v = reserve(stored.len(), origin)?;
        let mut idx = vec![0usize; shape.len()];
        for _ in 0..stored.len() {
            v.push(stored[idx.iter().zip(&strides).map(|(i, s)| i * s).sum::<usize>()]);
            for a in (0..idx.len()).rev() {
                idx[a] += 1;
                if idx[a] < shape[a] {
                    break;
                }
                idx[a] = 0;
            }
        }
        v
    } else {
        stored
    };
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        let mut idx = vec![0usize; shape.len()];
        let mut rest = k;
        for a in (0..shape.len()).rev() {
            idx[a] = rest % shape[a].max(1);
            rest /= shape[a].max(1);
        }
        return Err(Error::NonFinite {
            location: format!(
                "element [{}] of {}",
                idx.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", "),
                crate::error::echo_path(origin)
            ),
            value: values[k].to_string(),
        });
    }
    Ok((shape, values))
}

/// Reads a curve or, with `grid`, a grid from the `.npy` file at `path`:
/// header first (see the module docs for its checks), then the data in
/// blocks straight into one vector of f64 (no copy of the file's bytes;
/// a Fortran-order file is reordered once). `budget` (bytes), when given,
/// is checked against the input's f64 values from the header, before any
/// data are read.
pub fn read_path(path: &Path, grid: bool, budget: Option<u64>) -> Result<Data> {
    let io_err = |e| Error::io("read", path, e);
    let file = std::fs::File::open(path).map_err(io_err)?;
    let meta = file.metadata().map_err(io_err)?;
    let mut r = std::io::BufReader::new(file);
    let mut head = Vec::new();
    (&mut r).take(12).read_to_end(&mut head).map_err(io_err)?;
    let (_, end) = preamble(&head).map_err(|m| parse_err(path, m))?;
    let more = end.saturating_sub(head.len()) as u64;
    (&mut r).take(more).read_to_end(&mut head).map_err(io_err)?;
    let d = declared(&head, path)?;
    let want = d.data_start as u64 + d.data_bytes();
    if meta.is_file() && meta.len() != want {
        return Err(size_mismatch(&d, meta.len(), true, path));
    }
    if let Some(budget) = budget {
        let needed = d.count as u64 * 8;
        if needed > budget {
            return Err(Error::MemoryBudget {
                budget,
                needed,
                what: format!("the input's {} values as f64", d.count),
            });
        }
    }
    let npy = npyz::NpyFile::new(&head[..d.data_start])
        .map_err(|e| parse_err(path, excerpt(&e.to_string())))?;
    let fortran = npy.order() == npyz::Order::Fortran;
    let big = big_endian(&head[..d.data_start]);
    // The header may have been read with some data after it.
    let mut stored = reserve(d.count, path)?;
    let mut carry: Vec<u8> = head[d.data_start.min(head.len())..].to_vec();
    if carry.len() as u64 > d.data_bytes() {
        return Err(size_mismatch(&d, want + 1, false, path));
    }
    let mut left = d.data_bytes() - carry.len() as u64;
    let mut block = vec![0u8; 1 << 20];
    loop {
        let whole = carry.len() / d.item * d.item;
        decode(&carry[..whole], d.item, big, &mut stored);
        carry.drain(..whole);
        if left == 0 {
            break;
        }
        let n = (block.len() as u64).min(left) as usize;
        let got = read_some(&mut r, &mut block[..n]).map_err(io_err)?;
        if got == 0 {
            let have = d.data_start as u64 + d.data_bytes() - left;
            return Err(size_mismatch(&d, have, false, path));
        }
        left -= got as u64;
        carry.extend_from_slice(&block[..got]);
    }
    // One byte past the declared end tells trailing data apart from none,
    // also where the size is unknown (a pipe, /dev/zero).
    if read_some(&mut r, &mut block[..1]).map_err(io_err)? > 0 {
        return Err(size_mismatch(&d, want + 1, false, path));
    }
    let (shape, values) = finish_array(&d.shape, stored, fortran, path)?;
    to_data(shape, values, path, grid)
}

/// The shape an `.npy` file's header declares, read and checked as
/// [`read_path`] does, without reading its data.
pub fn read_shape(path: &Path) -> Result<Vec<u64>> {
    let io_err = |e| Error::io("read", path, e);
    let mut r = std::io::BufReader::new(std::fs::File::open(path).map_err(io_err)?);
    let mut head = Vec::new();
    (&mut r).take(12).read_to_end(&mut head).map_err(io_err)?;
    let (_, end) = preamble(&head).map_err(|m| parse_err(path, m))?;
    let more = end.saturating_sub(head.len()) as u64;
    (&mut r).take(more).read_to_end(&mut head).map_err(io_err)?;
    Ok(declared(&head, path)?.shape)
}

/// Reads at most `buf.len()` bytes, retrying on interruption; 0 at the end.
fn read_some(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match r.read(buf) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            res => return res,
        }
    }
}

/// Parses `.npy` bytes as a curve or, with `grid`, as a grid.
pub fn parse(bytes: &[u8], origin: &Path, grid: bool) -> Result<Data> {
    let (shape, values) = parse_array(bytes, origin)?;
    to_data(shape, values, origin, grid)
}

/// The curve or grid of C-order `values` of `shape`.
fn to_data(shape: Vec<usize>, values: Vec<f64>, origin: &Path, grid: bool) -> Result<Data> {
    if values.is_empty() {
        return Err(Error::Empty(format!(
            "{} holds an array of shape {}",
            crate::error::echo_path(origin),
            shape_text(&shape.iter().map(|&d| d as u64).collect::<Vec<_>>())
        )));
    }
    let st = || shape_text(&shape.iter().map(|&d| d as u64).collect::<Vec<_>>());
    match (grid, shape.as_slice()) {
        (false, &[_]) => Ok(Data::Curve(Curve::new(1, values)?)),
        (false, &[_, d]) if (1..=MAX_DIM).contains(&d) => Ok(Data::Curve(Curve::new(d, values)?)),
        (false, _) => Err(Error::Shape(format!(
            "{} holds shape {}; a curve is (points,) or (points, D) with D = 1..={MAX_DIM}; if it is a grid, pass --grid",
            crate::error::echo_path(origin),
            st()
        ))),
        (true, &[r, c]) => Ok(Data::Grid(Grid::new(r, c, 1, values)?)),
        (true, &[r, c, d]) => Ok(Data::Grid(Grid::new(r, c, d, values)?)),
        (true, _) => Err(Error::Shape(format!(
            "{} holds shape {}; a grid is (rows, cols) or (rows, cols, D)",
            crate::error::echo_path(origin),
            st()
        ))),
    }
}

/// The shape `data` is written with (the one layout of
/// [`super::npy_stream::npy_shape`], which streams use too).
pub fn shape_of(data: &Data) -> Vec<u64> {
    let axes = match data {
        Data::Curve(c) => vec![c.len()],
        Data::Grid(g) => vec![g.rows, g.cols],
    };
    super::npy_stream::npy_shape(&axes, data.dim())
        .into_iter()
        .map(|d| d as u64)
        .collect()
}

/// Writes `data` as a little-endian float64 C-order `.npy` array.
pub fn write(w: &mut dyn Write, data: &Data) -> std::io::Result<()> {
    let mut out = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(&shape_of(data))
        .writer(w)
        .begin_nd()?;
    out.extend(data.values().iter().copied())?;
    out.finish()
}
