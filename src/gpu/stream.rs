//! Streaming a GPU refinement to `.npy`: the tiles of a tiled job
//! ([`GpuContext::run_grid_tiled`], [`GpuContext::run_curve_tiled`]) — for
//! grids as full-width bands of output rows — appended to the file as each
//! comes back, so neither the GPU nor the host ever holds the whole output.

use super::context::GpuContext;
use super::exec::RunOptions;
use super::refine::{curve_groups, grid_groups, last_only_group, narrow};
use crate::boundary::Boundary;
use crate::data::{Curve, Grid};
use crate::error::Result;
use crate::io::npy_stream::{npy_shape, NpyFloat, NpyStream};
use crate::plan::{plan_curve_within, plan_grid_within, MAX_STREAMED_VALUES};
use crate::scheme::Scheme;
use crate::stream::Precision;
use std::path::Path;

impl GpuContext {
    /// Refines `curve` by `levels` levels of `scheme` on the GPU and streams
    /// the last level to the `.npy` file `path` (shape `(points,)` for
    /// D = 1, else `(points, D)`) in `precision`, tile by tile, each tile
    /// within the device's limits, [`RunOptions::max_tile_values`] and
    /// [`RunOptions::memory_budget`]. Atomic like
    /// [`GpuContext::refine_grid_to_npy`]. Returns the output's points.
    #[allow(clippy::too_many_arguments)]
    pub fn refine_curve_to_npy(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
        precision: Precision,
    ) -> Result<usize> {
        let (points, _) = self
            .refine_curve_to_npy_counted(curve, scheme, levels, boundary, opts, path, precision)?;
        Ok(points)
    }

    /// [`GpuContext::refine_curve_to_npy`] that also returns how many tiles
    /// were streamed, so a caller can see that the job was cut.
    #[allow(clippy::too_many_arguments)]
    pub fn refine_curve_to_npy_counted(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
        precision: Precision,
    ) -> Result<(usize, usize)> {
        match precision {
            Precision::F32 => self.curve_to_npy::<f32>(curve, scheme, levels, boundary, opts, path),
            Precision::F64 => self.curve_to_npy::<f64>(curve, scheme, levels, boundary, opts, path),
        }
    }

    fn curve_to_npy<T: NpyFloat>(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
    ) -> Result<(usize, usize)> {
        let plan = plan_curve_within(
            curve.len(),
            curve.dim,
            scheme,
            levels,
            boundary,
            MAX_STREAMED_VALUES,
        )?;
        let input = narrow(&curve.data, curve.dim, |p| format!("point {p}"))?;
        let groups = curve_groups(&plan, last_only_group(levels, opts.fuse));
        let n_out = plan.output_len(curve.len());
        let shape = npy_shape(&[n_out], curve.dim);
        let mut file = NpyStream::<T>::create(path, &shape)?;
        let mut chunk = Vec::new();
        let tiles = self.run_curve_tiles(&plan, &groups, &input, opts, &mut |_, v| {
            chunk.clear();
            chunk.extend(v.iter().map(|&x| T::from_f64(f64::from(x))));
            file.push(&chunk)
        })?;
        file.finish()?;
        Ok((n_out, tiles))
    }

    /// Refines `grid` by `levels` levels of `scheme` on the GPU and streams
    /// the last level to the `.npy` file `path` (shape `(rows, cols)` for
    /// D = 1, else `(rows, cols, D)`) in `precision`, band by band. Each band
    /// is a tile of full rows whose GPU buffers fit the device's limits,
    /// [`RunOptions::max_tile_values`] and [`RunOptions::memory_budget`];
    /// the host holds the f32 input and one band. Atomic: on any error
    /// nothing is left at `path`. Returns the output's `(rows, cols)`.
    #[allow(clippy::too_many_arguments)]
    pub fn refine_grid_to_npy(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
        precision: Precision,
    ) -> Result<(usize, usize)> {
        let (shape, _) =
            self.refine_grid_to_npy_counted(grid, scheme, levels, boundary, opts, path, precision)?;
        Ok(shape)
    }

    /// [`GpuContext::refine_grid_to_npy`] that also returns how many bands
    /// were streamed, so a caller can see that the job was cut.
    #[allow(clippy::too_many_arguments)]
    pub fn refine_grid_to_npy_counted(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
        precision: Precision,
    ) -> Result<((usize, usize), usize)> {
        match precision {
            Precision::F32 => self.to_npy::<f32>(grid, scheme, levels, boundary, opts, path),
            Precision::F64 => self.to_npy::<f64>(grid, scheme, levels, boundary, opts, path),
        }
    }

    fn to_npy<T: NpyFloat>(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        path: &Path,
    ) -> Result<((usize, usize), usize)> {
        let plan = plan_grid_within(
            grid.rows,
            grid.cols,
            grid.dim,
            scheme,
            levels,
            boundary,
            MAX_STREAMED_VALUES,
        )?;
        let cols = grid.cols;
        let input = narrow(&grid.data, grid.dim, |p| {
            format!("row {}, column {}", p / cols, p % cols)
        })?;
        let groups = grid_groups(&plan, opts.separable, last_only_group(levels, opts.fuse));
        let (rows_out, cols_out) = plan.output_shape(grid.rows, grid.cols);
        let shape = npy_shape(&[rows_out, cols_out], grid.dim);
        let mut file = NpyStream::<T>::create(path, &shape)?;
        let mut band = Vec::new();
        let tiles = self.run_grid_tiles(
            &plan,
            &groups,
            &input,
            (grid.rows, grid.cols),
            opts,
            true,
            &mut |_, _, v| {
                band.clear();
                band.extend(v.iter().map(|&x| T::from_f64(f64::from(x))));
                file.push(&band)
            },
        )?;
        file.finish()?;
        Ok(((rows_out, cols_out), tiles))
    }
}
