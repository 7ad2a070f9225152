//! The crate's size limits: how large an input and an output may be, checked
//! before any work (by the readers, [`crate::plan::Plan::new`] and the
//! reference) and named in the errors that refuse a job.

/// The most values (points × components) a refinement may produce at its last
/// level: 2^29, i.e. 4 GiB as f64 (2 GiB as f32). Larger jobs are refused with
/// [`crate::Error::TooLarge`] before any work is done.
pub const MAX_OUTPUT_VALUES: u128 = 1 << 29;

/// The most values a refinement streamed to disk may produce
/// ([`crate::plan::Plan::new`] of a job whose output is a stream): 2^38, so 2 TiB of the
/// float64 `.npy` that `subdiv refine` streams (1 TiB as f32). The
/// streamed paths hold one band or tile at a time, so only the file grows.
pub const MAX_STREAMED_VALUES: u128 = 1 << 38;

/// The most values (points × components) an input may hold: 2^29, the
/// in-memory output limit ([`MAX_OUTPUT_VALUES`]), 4 GiB as f64.
pub const MAX_INPUT_VALUES: usize = 1 << 29;
