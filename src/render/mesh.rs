//! Mesh export for Blender, MeshLab and friends: refined surfaces as binary
//! PLY or OBJ with per-vertex normals, curves as OBJ polylines.
//!
//! Grid point (r, c) becomes vertex `r·cols + c`; each cell is one quad
//! (r, c) → (r+1, c) → (r+1, c+1) → (r, c+1), counter-clockwise seen from the
//! side the normals point to. Normals are `(P_{r+1,c} − P_{r−1,c}) ×
//! (P_{r,c+1} − P_{r,c−1})` normalised (one-sided at the edges), the same rule
//! as the renderer's GPU kernel, in f64. Files are written atomically.

use super::output::{check_writable, Files};
use super::placement::{Axis, Spacing};
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use std::path::Path;

/// A grid surface ready to export.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Rows of the grid.
    pub rows: usize,
    /// Columns of the grid.
    pub cols: usize,
    /// Vertex positions, row-major.
    pub positions: Vec<[f64; 3]>,
    /// Unit normals, one per vertex.
    pub normals: Vec<[f64; 3]>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The 3D position of grid point (r, c): heights placed by `s` (dim 1),
/// (x, y, 0) (dim 2) or the point itself (dim 3).
pub fn grid_position(g: &Grid, s: &Spacing, r: usize, c: usize) -> Result<[f64; 3]> {
    let p = g.point(r, c);
    match g.dim {
        1 => Ok([s.x.at(r), s.y.at(c), p[0]]),
        2 => Ok([p[0], p[1], 0.0]),
        3 => Ok([p[0], p[1], p[2]]),
        d => Err(Error::Shape(format!(
            "surfaces are made from 1 (height), 2 (x, y) or 3 (x, y, z) components per point, got {d}"
        ))),
    }
}

impl Mesh {
    /// The surface of `g` (at least 2×2), dim-1 heights placed by `s`.
    pub fn from_grid(g: &Grid, s: &Spacing) -> Result<Mesh> {
        if g.rows < 2 || g.cols < 2 {
            return Err(Error::Shape(format!(
                "a surface needs at least 2×2 points, the grid is {}×{}",
                g.rows, g.cols
            )));
        }
        let mut positions = Vec::with_capacity(g.rows * g.cols);
        for r in 0..g.rows {
            for c in 0..g.cols {
                positions.push(grid_position(g, s, r, c)?);
            }
        }
        let at = |r: usize, c: usize| positions[r * g.cols + c];
        let mut normals = Vec::with_capacity(positions.len());
        for r in 0..g.rows {
            for c in 0..g.cols {
                let du = sub(at((r + 1).min(g.rows - 1), c), at(r.saturating_sub(1), c));
                let dv = sub(at(r, (c + 1).min(g.cols - 1)), at(r, c.saturating_sub(1)));
                let n = cross(du, dv);
                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                normals.push(if l > 1e-300 {
                    [n[0] / l, n[1] / l, n[2] / l]
                } else {
                    [0.0, 0.0, 1.0]
                });
            }
        }
        Ok(Mesh {
            rows: g.rows,
            cols: g.cols,
            positions,
            normals,
        })
    }

    /// The cells as quads of 0-based vertex indices.
    pub fn quads(&self) -> impl Iterator<Item = [u32; 4]> + '_ {
        let cols = self.cols;
        (0..self.rows - 1).flat_map(move |r| {
            (0..cols - 1).map(move |c| {
                let k = |r: usize, c: usize| (r * cols + c) as u32;
                [k(r, c), k(r + 1, c), k(r + 1, c + 1), k(r, c + 1)]
            })
        })
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io("write", path, e)
}

/// Writes `mesh` as binary little-endian PLY: float x y z nx ny nz per
/// vertex, one quad per cell.
pub fn write_ply(path: &Path, mesh: &Mesh) -> Result<()> {
    write_ply_into(&mut Files::Now, path, mesh)
}

fn write_ply_into(files: &mut Files<'_>, path: &Path, mesh: &Mesh) -> Result<()> {
    check_writable(path)?;
    let faces = (mesh.rows - 1) * (mesh.cols - 1);
    files.put(path, |w| {
        let head = format!(
            "ply\nformat binary_little_endian 1.0\ncomment subdiv refined surface, {}x{} grid\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             element face {faces}\nproperty list uchar int vertex_indices\nend_header\n",
            mesh.rows,
            mesh.cols,
            mesh.positions.len()
        );
        w.write_all(head.as_bytes()).map_err(io(path))?;
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            for v in p.iter().chain(n) {
                w.write_all(&(*v as f32).to_le_bytes()).map_err(io(path))?;
            }
        }
        for q in mesh.quads() {
            w.write_all(&[4u8]).map_err(io(path))?;
            for k in q {
                w.write_all(&(k as i32).to_le_bytes()).map_err(io(path))?;
            }
        }
        Ok(())
    })
}

/// Writes `mesh` as OBJ: `v` and `vn` per vertex (shortest round-trip
/// decimals), one `f a//a b//b c//c d//d` quad per cell.
pub fn write_obj(path: &Path, mesh: &Mesh) -> Result<()> {
    write_obj_into(&mut Files::Now, path, mesh)
}

fn write_obj_into(files: &mut Files<'_>, path: &Path, mesh: &Mesh) -> Result<()> {
    check_writable(path)?;
    files.put(path, |w| {
        writeln!(
            w,
            "# subdiv refined surface, {}x{} grid",
            mesh.rows, mesh.cols
        )
        .map_err(io(path))?;
        for p in &mesh.positions {
            writeln!(w, "v {} {} {}", p[0], p[1], p[2]).map_err(io(path))?;
        }
        for n in &mesh.normals {
            writeln!(w, "vn {} {} {}", n[0], n[1], n[2]).map_err(io(path))?;
        }
        for q in mesh.quads() {
            let [a, b, c, d] = q.map(|k| k + 1);
            writeln!(w, "f {a}//{a} {b}//{b} {c}//{c} {d}//{d}").map_err(io(path))?;
        }
        Ok(())
    })
}

/// Writes `mesh` as PLY or OBJ by `path`'s extension.
pub fn write_mesh(path: &Path, mesh: &Mesh) -> Result<()> {
    write_mesh_into(&mut Files::Now, path, mesh)
}

/// [`write_mesh`] into `files`.
pub fn write_mesh_into(files: &mut Files<'_>, path: &Path, mesh: &Mesh) -> Result<()> {
    check_mesh_path(path, true)?;
    match extension(path).as_deref() {
        Some("ply") => write_ply_into(files, path, mesh),
        _ => write_obj_into(files, path, mesh),
    }
}

/// Fails unless `path` names a mesh file subdiv writes: `.ply` or `.obj`
/// for a surface, `.obj` for curves. Checked before any work.
pub fn check_mesh_path(path: &Path, surface: bool) -> Result<()> {
    match (extension(path).as_deref(), surface) {
        (Some("ply") | Some("obj"), true) | (Some("obj"), false) => Ok(()),
        (_, true) => Err(Error::param(
            "mesh",
            crate::error::echo_path(path),
            "the mesh file must end in .ply or .obj",
        )),
        (_, false) => Err(Error::param(
            "mesh",
            crate::error::echo_path(path),
            "curves are exported as .obj",
        )),
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
}

/// The 3D vertices of a curve: a scalar sequence at (x.at(i), f_i, 0), a 2D
/// curve at (x, y, 0), a 3D curve as it is.
pub fn curve_positions(curve: &Curve, x: Axis) -> Result<Vec<[f64; 3]>> {
    (0..curve.len())
        .map(|i| {
            let p = curve.point(i);
            match curve.dim {
                1 => Ok([x.at(i), p[0], 0.0]),
                2 => Ok([p[0], p[1], 0.0]),
                3 => Ok([p[0], p[1], p[2]]),
                d => Err(Error::Shape(format!(
                    "curves exported as OBJ have 1 to 3 components per point, got {d}"
                ))),
            }
        })
        .collect()
}

/// Writes curves as OBJ polylines: one object (`o name`) per curve, its
/// vertices, and one `l` line through them in order (closed when `closed`,
/// e.g. periodic curves). Each curve is `(name, curve, parameter axis for
/// scalar sequences)`.
pub fn write_curves_obj(
    path: &Path,
    curves: &[(String, &Curve, Axis)],
    closed: bool,
) -> Result<()> {
    write_curves_obj_into(&mut Files::Now, path, curves, closed)
}

/// [`write_curves_obj`] into `files`.
pub fn write_curves_obj_into(
    files: &mut Files<'_>,
    path: &Path,
    curves: &[(String, &Curve, Axis)],
    closed: bool,
) -> Result<()> {
    check_mesh_path(path, false)?;
    check_writable(path)?;
    let pts: Vec<Vec<[f64; 3]>> = curves
        .iter()
        .map(|(_, c, x)| curve_positions(c, *x))
        .collect::<Result<_>>()?;
    files.put(path, |w| {
        writeln!(w, "# subdiv curves").map_err(io(path))?;
        let mut base = 1usize;
        for ((name, ..), p) in curves.iter().zip(&pts) {
            let clean: String = name
                .chars()
                .map(|c| if c.is_whitespace() { '_' } else { c })
                .collect();
            writeln!(w, "o {clean}").map_err(io(path))?;
            for v in p {
                writeln!(w, "v {} {} {}", v[0], v[1], v[2]).map_err(io(path))?;
            }
            let mut line: Vec<String> = (base..base + p.len()).map(|k| k.to_string()).collect();
            if closed && p.len() > 2 {
                line.push(base.to_string());
            }
            writeln!(w, "l {}", line.join(" ")).map_err(io(path))?;
            base += p.len();
        }
        Ok(())
    })
}
