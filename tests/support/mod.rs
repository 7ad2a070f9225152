//! The helpers of the test binaries, one copy each; every binary declares
//! `mod support;` and uses what it needs (`use crate::support::common;`).
//! Each helper module allows dead code: no binary uses all of it. (A root
//! choosing its helpers, `mod support { pub mod seeds; }`, would compile,
//! but rustfmt resolves the files of such an inline module wrongly when a
//! directory `tests/<binary>/` sits beside the root.)

pub mod bench_support;
pub mod cli_support;
pub mod common;
pub mod cpu_door;
pub mod fast_support;
pub mod gpu_common;
pub mod harness;
pub mod render_util;
pub mod seeds;
pub mod via_door;
