//! NumPy `.npy` arrays through `npyz`.
//!
//! Reading accepts float64 and float32 (either byte order, C or Fortran order):
//! curves as shape `(points, D)` or `(points,)` (D = 1), grids as
//! `(rows, cols)` (scalar) or `(rows, cols, D)`. Writing produces
//! little-endian float64 in C order: `(points, D)` for curves, `(rows, cols)`
//! for scalar grids and `(rows, cols, D)` otherwise.

use crate::data::{Curve, Data, Grid, MAX_DIM};
use crate::error::{Error, Result};
use npyz::WriterBuilder;
use std::io::Write;
use std::path::Path;

/// The shape and header length of an `.npy` file, read without trusting them:
/// the element count is computed with overflow checks before any data is read.
fn prescan(bytes: &[u8]) -> std::result::Result<(Vec<u64>, usize), String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an .npy file (missing the \\x93NUMPY magic)".into());
    }
    let (len, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(format!("unsupported .npy version {v}")),
    };
    let end = start
        .checked_add(len)
        .filter(|&e| e <= bytes.len())
        .ok_or("the header is cut short")?;
    let text = String::from_utf8_lossy(&bytes[start..end]);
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
                .map_err(|_| format!("shape entry \"{s}\" is not a size"))
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    Ok((shape, end))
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
    let (shape, header_end) = prescan(bytes).map_err(|r| parse_err(origin, r))?;
    let count = shape
        .iter()
        .try_fold(1u64, |a, &d| a.checked_mul(d))
        .filter(|&c| c <= usize::MAX as u64 / 8)
        .ok_or_else(|| parse_err(origin, format!("shape {} is too large", shape_text(&shape))))?
        as usize;
    let npy = npyz::NpyFile::new(bytes).map_err(|e| parse_err(origin, e.to_string()))?;
    let dtype = npy.dtype();
    let item = match &dtype {
        npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => {
            t.num_bytes().filter(|&s| s == 4 || s == 8).unwrap_or(0)
        }
        _ => 0,
    };
    let descr = dtype.descr();
    if item == 0 {
        return Err(parse_err(
            origin,
            format!("dtype {descr} is not supported; save the array as float64 or float32"),
        ));
    }
    let have = bytes.len() - header_end;
    if (have as u64) < count as u64 * item as u64 {
        return Err(parse_err(
            origin,
            format!(
                "the file is cut short: shape {} needs {} bytes of data, it has {have}",
                shape_text(&shape),
                count * item
            ),
        ));
    }
    let strides: Vec<usize> = npy.strides().iter().map(|&s| s as usize).collect();
    let stored: Vec<f64> = if item == 8 {
        npy.into_vec::<f64>()
    } else {
        npy.into_vec::<f32>()
            .map(|v| v.into_iter().map(f64::from).collect())
    }
    .map_err(|e| parse_err(origin, e.to_string()))?;
    let shape: Vec<usize> = shape.iter().map(|&d| d as usize).collect();
    // Visit C-order indices and fetch each through the file's strides, so a
    // Fortran-order file reads the same as its C-order twin.
    let mut values = Vec::with_capacity(count);
    let mut idx = vec![0usize; shape.len()];
    for _ in 0..count {
        let off: usize = idx.iter().zip(&strides).map(|(i, s)| i * s).sum();
        let v = stored[off];
        if !v.is_finite() {
            return Err(Error::NonFinite {
                location: format!(
                    "element [{}] of {}",
                    idx.iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                    origin.display()
                ),
                value: v.to_string(),
            });
        }
        values.push(v);
        for a in (0..idx.len()).rev() {
            idx[a] += 1;
            if idx[a] < shape[a] {
                break;
            }
            idx[a] = 0;
        }
    }
    Ok((shape, values))
}

/// Parses `.npy` bytes as a curve or, with `grid`, as a grid.
pub fn parse(bytes: &[u8], origin: &Path, grid: bool) -> Result<Data> {
    let (shape, values) = parse_array(bytes, origin)?;
    if values.is_empty() {
        return Err(Error::Empty(format!(
            "{} holds an array of shape {}",
            origin.display(),
            shape_text(&shape.iter().map(|&d| d as u64).collect::<Vec<_>>())
        )));
    }
    let st = || shape_text(&shape.iter().map(|&d| d as u64).collect::<Vec<_>>());
    match (grid, shape.as_slice()) {
        (false, &[_]) => Ok(Data::Curve(Curve::new(1, values)?)),
        (false, &[_, d]) if (1..=MAX_DIM).contains(&d) => Ok(Data::Curve(Curve::new(d, values)?)),
        (false, _) => Err(Error::Shape(format!(
            "{} holds shape {}; a curve is (points,) or (points, D) with D = 1..={MAX_DIM}; if it is a grid, pass --grid",
            origin.display(),
            st()
        ))),
        (true, &[r, c]) => Ok(Data::Grid(Grid::new(r, c, 1, values)?)),
        (true, &[r, c, d]) => Ok(Data::Grid(Grid::new(r, c, d, values)?)),
        (true, _) => Err(Error::Shape(format!(
            "{} holds shape {}; a grid is (rows, cols) or (rows, cols, D)",
            origin.display(),
            st()
        ))),
    }
}

/// The shape `data` is written with.
pub fn shape_of(data: &Data) -> Vec<u64> {
    match data {
        Data::Curve(c) => vec![c.len() as u64, c.dim as u64],
        Data::Grid(g) if g.dim == 1 => vec![g.rows as u64, g.cols as u64],
        Data::Grid(g) => vec![g.rows as u64, g.cols as u64, g.dim as u64],
    }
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
