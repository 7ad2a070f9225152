//! What a written file holds, in words: its shape, scheme, boundary and
//! levels (the lines `subdiv refine` and `subdiv demo` print).

/// "53 points × 2" or "1 point × 3".
pub(super) fn curve_text(n: usize, dim: usize) -> String {
    if n == 1 {
        format!("1 point × {dim}")
    } else {
        format!("{n} points × {dim}")
    }
}

/// "49×49 grid", with "× D" for vector grids.
pub(super) fn grid_text(rows: usize, cols: usize, dim: usize) -> String {
    if dim == 1 {
        format!("{rows}×{cols} grid")
    } else {
        format!("{rows}×{cols} grid × {dim}")
    }
}

/// The shape of `d` in words ([`curve_text`], [`grid_text`]).
pub(super) fn shape_text(d: &subdiv::Data) -> String {
    match d {
        subdiv::Data::Curve(c) => curve_text(c.len(), c.dim),
        subdiv::Data::Grid(g) => grid_text(g.rows, g.cols, g.dim),
    }
}

/// What a written file holds: shape, scheme, boundary and level count.
pub(super) fn summary(
    d: &subdiv::Data,
    scheme: &subdiv::Scheme,
    boundary: subdiv::Boundary,
    levels: usize,
) -> String {
    summary_of(&shape_text(d), scheme, boundary, levels)
}

/// [`summary`] for a shape already in words (a streamed output).
pub(super) fn summary_of(
    shape: &str,
    scheme: &subdiv::Scheme,
    boundary: subdiv::Boundary,
    levels: usize,
) -> String {
    format!(
        "{shape}, {}, {boundary}, {levels} level{}",
        scheme.describe(),
        if levels == 1 { "" } else { "s" }
    )
}
