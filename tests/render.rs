//! The `render` test binary (`harness = false`: `support::harness`, its
//! tests on the render device): the `subdiv render` flags and jobs, render
//! errors, picture limits, and the surface renderer's golden images and
//! properties. The render code that needs no GPU is tested in `cpu`. Each
//! module is one former test file and lists its tests in `tests()`.

mod support;

mod render {
    pub mod render_cli;
    pub mod render_errors;
    pub mod render_limits;
    pub mod render_surface;
}

use render::*;

fn main() -> std::process::ExitCode {
    support::harness::main(
        [
            render_cli::tests(),
            render_errors::tests(),
            render_limits::tests(),
            render_surface::tests(),
        ]
        .into_iter()
        .flatten()
        .collect(),
    )
}
