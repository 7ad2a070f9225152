//! The renderer's refinements on the f64 reference, through the door
//! ([`crate::refine`]): the papers' figures and a plot's overlays are drawn
//! from the oracle, with the axes the refinement reports.

use crate::backend::{refine, Backend};
use crate::boundary::Boundary;
use crate::data::{Curve, Data, Grid};
use crate::error::{Error, Result};
use crate::job::Job;
use crate::plan::Axis;
use crate::scheme::Scheme;

/// `input` refined by `levels` levels of `scheme` on the reference, and
/// where its points sit (in input indices).
pub(crate) fn reference_curve(
    input: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<(Curve, Axis)> {
    let job = Job::new(input.clone(), scheme.clone(), levels, boundary);
    let r = refine(&job, Backend::Reference)?;
    let axis = r.axes[0];
    match r.into_last()? {
        Data::Curve(c) => Ok((c, axis)),
        Data::Grid(_) => Err(Error::Shape("a curve job gave a grid".into())),
    }
}

/// Every level `1..=levels` of `input` refined on the reference.
pub(crate) fn reference_grid_levels(
    input: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Vec<Grid>> {
    let job = Job::new(input.clone(), scheme.clone(), levels, boundary).every_level();
    refine(&job, Backend::Reference)?
        .into_levels()
        .into_iter()
        .map(|d| match d {
            Data::Grid(g) => Ok(g),
            Data::Curve(_) => Err(Error::Shape("a grid job gave a curve".into())),
        })
        .collect()
}
