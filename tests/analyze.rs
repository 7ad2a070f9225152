//! The `analyze` test binary: `subdiv analyze` (smoothness and shape
//! analysis) against independently known values, the bundled papers'
//! claims, exactness and determinism, and the empirical shape check. Each
//! module is one former test file.

mod support;

mod analyze {
    #[allow(clippy::module_inception)] // the former tests/analyze.rs, named as it was
    mod analyze;
    mod analyze_claims;
    mod analyze_exact;
    mod analyze_hostile;
    mod analyze_settled;
    mod analyze_shape;
}
