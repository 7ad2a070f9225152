//! CPU-only: every shader in `shaders/` parses and validates with naga, at its
//! default arity and specialised as the host specialises it, and its
//! parameter block and constants match their Rust twins.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::path::PathBuf;
use subdiv::gpu::{
    FillParams, Kernel, Stencil1Params, Stencil2Params, FILL_STORES, FILL_WGSL, MAX_PHASES,
    TAP_BLOCK_VEC4, WORKGROUP_SIZE,
};

fn shader_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

/// Validates `src` as the host assembles it (`#import`s resolved).
fn validate(name: &str, src: &str) -> naga::Module {
    let src = &subdiv::gpu::prelude::assemble(src).unwrap_or_else(|e| panic!("{name}: {e}"));
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: WGSL parse error:\n{}", e.emit_to_string(src)));
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: naga validation error:\n{}", e.emit_to_string(src)));
    module
}

fn const_u32(m: &naga::Module, name: &str) -> u32 {
    let c = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name}"))
        .1;
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("const {name} is not a u32 literal: {e:?}"),
    }
}

/// Byte size of the WGSL struct `name`.
fn struct_size(m: &naga::Module, name: &str) -> u32 {
    m.types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => Some(*span),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no struct {name}"))
}

/// Every `.wgsl` file in `shaders/`, validated as the host assembles it: the
/// stencil kernels (with their Rust twins' constants checked) and the render
/// shaders, each with its `#import`s from `shaders/shared/` resolved.
#[test]
fn every_shader_file_validates() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(shader_dir())
        .expect("shaders/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .collect();
    files.sort();
    let mut stencils = 0;
    for f in &files {
        let src = std::fs::read_to_string(f).expect("readable shader");
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let m = validate(&name, &src);
        if !name.starts_with("stencil") {
            assert!(!m.entry_points.is_empty(), "{name}: no entry point");
            continue;
        }
        stencils += 1;
        assert_eq!(m.entry_points.len(), 1, "{name}: one entry point");
        let ep = &m.entry_points[0];
        assert_eq!(ep.stage, naga::ShaderStage::Compute, "{name}");
        assert_eq!(
            ep.workgroup_size,
            [WORKGROUP_SIZE, 1, 1],
            "{name}: workgroup size"
        );
        assert_eq!(const_u32(&m, "WG"), WORKGROUP_SIZE, "{name}: WG");
        assert_eq!(
            const_u32(&m, "TAP_BLOCK"),
            TAP_BLOCK_VEC4,
            "{name}: TAP_BLOCK"
        );
        assert_eq!(
            const_u32(&m, "MAX_PHASES"),
            MAX_PHASES,
            "{name}: MAX_PHASES"
        );
        assert!(
            m.overrides
                .iter()
                .any(|(_, o)| o.name.as_deref() == Some("ARITY")),
            "{name}: override ARITY"
        );
    }
    assert!(stencils >= 2, "expected the 1D and 2D kernels in {files:?}");
    assert!(
        files.len() >= 7,
        "expected the render shaders too, found {files:?}"
    );
}

#[test]
fn kernels_are_the_files_on_disk() {
    for k in [Kernel::Stencil1, Kernel::Stencil2] {
        let on_disk = std::fs::read_to_string(shader_dir().join(k.file())).expect("shader file");
        assert_eq!(on_disk, k.source(), "{} embedded source is stale", k.file());
    }
}

#[test]
fn fill_kernel_matches_its_rust_twins() {
    let on_disk = std::fs::read_to_string(shader_dir().join("fill.wgsl")).expect("fill.wgsl");
    assert_eq!(on_disk, FILL_WGSL, "fill.wgsl embedded source is stale");
    let m = validate("fill.wgsl", FILL_WGSL);
    assert_eq!(
        struct_size(&m, "Params") as usize,
        std::mem::size_of::<FillParams>()
    );
    assert_eq!(const_u32(&m, "WG"), WORKGROUP_SIZE);
    assert_eq!(const_u32(&m, "STORES"), FILL_STORES);
}

#[test]
fn params_match_their_rust_twins() {
    let m1 = validate("stencil1d.wgsl", Kernel::Stencil1.source());
    assert_eq!(
        struct_size(&m1, "Params") as usize,
        std::mem::size_of::<Stencil1Params>()
    );
    let m2 = validate("stencil2d.wgsl", Kernel::Stencil2.source());
    assert_eq!(
        struct_size(&m2, "Params") as usize,
        std::mem::size_of::<Stencil2Params>()
    );
    assert_eq!(
        Kernel::Stencil1.params_size() as usize,
        std::mem::size_of::<Stencil1Params>()
    );
    assert_eq!(
        Kernel::Stencil2.params_size() as usize,
        std::mem::size_of::<Stencil2Params>()
    );
}

/// The pipelines replace the overrides by constants; validate those forms too
/// (arities 2, 3, 5, 16 and 17 — phase groups in 2D, and in 1D past 16 —,
/// several window sizes, border and interior).
#[test]
fn specialised_arities_validate() {
    for k in [Kernel::Stencil1, Kernel::Stencil2] {
        let decl = "override ARITY: u32 = 2u;";
        assert!(
            k.source().contains(decl),
            "{}: ARITY declaration changed",
            k.file()
        );
        let border = "override BORDER: bool = true;";
        assert!(
            k.source().contains(border),
            "{}: BORDER declaration changed",
            k.file()
        );
        for r in [2u32, 3, 5, 16, 17] {
            for b in [true, false] {
                for n_t in [1u32, 3, 7] {
                    let src = k
                        .source()
                        .replace(decl, &format!("const ARITY: u32 = {r}u;"))
                        .replace(border, &format!("const BORDER: bool = {b};"))
                        .replace(
                            "override N_T: u32 = 4u;",
                            &format!("const N_T: u32 = {n_t}u;"),
                        )
                        .replace(
                            "override N_T_R: u32 = 4u;",
                            &format!("const N_T_R: u32 = {n_t}u;"),
                        );
                    validate(
                        &format!("{} with ARITY = {r}, BORDER = {b}, N_T = {n_t}", k.file()),
                        &src,
                    );
                }
            }
        }
    }
}
