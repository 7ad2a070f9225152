//! CPU-only: every shader in `shaders/` parses and validates with naga, at its
//! default arity and specialised through naga's override pass with the
//! host's own override values ([`Spec::constants`], what the pipelines pass
//! to wgpu), each override checked to have taken effect; parameter blocks
//! and constants match their Rust twins.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::path::PathBuf;
use subdiv::gpu::{
    FillParams, Kernel, Spec, Stencil1Params, Stencil2Params, FILL_STORES, FILL_WGSL, MAX_PHASES,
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
        // `main`, and `main_tiled` (workgroup tiles).
        let names: Vec<&str> = m.entry_points.iter().map(|e| e.name.as_str()).collect();
        let want: &[&str] = &["main", "main_tiled"];
        assert_eq!(names, want, "{name}: entry points");
        for ep in &m.entry_points {
            assert_eq!(ep.stage, naga::ShaderStage::Compute, "{name}");
            assert_eq!(
                ep.workgroup_size,
                [WORKGROUP_SIZE, 1, 1],
                "{name} {}: workgroup size",
                ep.name
            );
        }
        assert_eq!(
            const_u32(&m, "TILE_VALUES"),
            subdiv::gpu::TILE_VALUES,
            "{name}: TILE_VALUES"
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
fn fill_kernel_matches_its_rust_twins() {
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

/// A spread of the specialisations the pipelines build: arities 2, 3, 5, 16
/// and 17 (phase groups in 2D, and in 1D past 16), several tap windows
/// (unequal in 2D), D = 1..=4, border and interior, vec4 moves on and off,
/// one term or several (summed or not), and the 2D kernel's interior
/// through workgroup tiles (`main_tiled`) wherever the window fits; every
/// third spec with its taps as pipeline constants.
fn specs() -> Vec<Spec> {
    let mut v = Vec::new();
    for (i, arity) in [2u32, 3, 5, 16, 17].into_iter().enumerate() {
        for border in [true, false] {
            for (j, n_t) in [1u32, 3, 7].into_iter().enumerate() {
                let dim = 1 + ((i + j) % 4) as u32;
                for vec in [false, true] {
                    // Low-rank terms: plain, summed (row pass), split (column pass).
                    let (terms, sum) = [(1, false), (3, true), (2, false)][(i + j) % 3];
                    let plain = Spec {
                        kernel: Kernel::Stencil1,
                        arity,
                        n_t: [n_t, 1],
                        dim,
                        border,
                        vec,
                        terms,
                        sum,
                        tiled: false,
                        cells: 1,
                    };
                    v.push(plain);
                    // Tiled: as many cells as the tile holds (what the schedule picks).
                    let read_terms = if sum { terms } else { 1 };
                    let rows = subdiv::gpu::TILE_VALUES / 4 / (WORKGROUP_SIZE * read_terms);
                    if !border && rows > n_t {
                        v.push(Spec {
                            tiled: true,
                            cells: rows - (n_t - 1),
                            ..plain
                        });
                    }
                }
                let plain = Spec {
                    kernel: Kernel::Stencil2,
                    arity,
                    n_t: [n_t, 1 + (n_t + 1) % 5],
                    dim: 5 - dim,
                    border,
                    vec: false,
                    terms: 1,
                    sum: false,
                    tiled: false,
                    cells: 1,
                };
                v.push(plain);
                let window = n_t * (subdiv::gpu::WORKGROUP_SIZE + plain.n_t[1] - 1) * plain.dim;
                if !border && window <= subdiv::gpu::TILE_VALUES {
                    v.push(Spec {
                        tiled: true,
                        ..plain
                    });
                }
            }
        }
    }
    v
}

/// The value of the constant `name` (a specialised override) in `m`, as an f64.
fn constant_value(m: &naga::Module, name: &str) -> Option<f64> {
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))?;
    Some(match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => f64::from(v),
        naga::Expression::Literal(naga::Literal::I32(v)) => f64::from(v),
        naga::Expression::Literal(naga::Literal::F32(v)) => f64::from(v),
        naga::Expression::Literal(naga::Literal::Bool(b)) => f64::from(u8::from(b)),
        ref e => panic!("constant {name} is not a literal: {e:?}"),
    })
}

/// The pipelines specialise the kernels with [`Spec::constants`] as wgpu's
/// pipeline-overridable constants. Run the same values through naga's own
/// override pass (what wgpu does before handing a module to a backend) and
/// validate the result; then check that every override the host sets exists
/// in the shader, that every override with a literal default is set by the
/// host, and that each came out as a constant with the host's value — an
/// unapplied or misspelt override fails here. `NP`, derived from `ARITY`,
/// must follow it.
#[test]
fn specialised_kernels_validate_with_every_override_applied() {
    let mut checked = 0;
    for spec in specs() {
        let k = spec.kernel;
        let what = format!("{} {spec:?}", k.file());
        let module = validate(k.file(), k.source());
        let info = Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .expect("validated above");
        let constants = spec.constants();
        let set: Vec<&str> = constants.iter().map(|(n, _)| *n).collect();
        for (_, o) in module.overrides.iter() {
            let name = o.name.as_deref().unwrap_or("<unnamed>");
            // Derived overrides (NP = min(ARITY, …)) follow the others; one
            // with a plain literal default must be set by the host, or
            // every pipeline silently runs at that default.
            let derived = o.init.is_some_and(|e| {
                !matches!(module.global_expressions[e], naga::Expression::Literal(_))
            });
            assert!(
                set.contains(&name) || derived,
                "{what}: the host never sets override {name}"
            );
        }
        let mut pc = naga::back::PipelineConstants::default();
        for (n, v) in &constants {
            pc.insert((*n).to_string(), *v);
        }
        let (special, _) = naga::back::pipeline_constants::process_overrides(
            &module,
            &info,
            Some((naga::ShaderStage::Compute, spec.entry_point())),
            &pc,
        )
        .unwrap_or_else(|e| panic!("{what}: specialising: {e}"));
        // naga keeps the overrides' declarations; every use must be a constant now.
        assert!(
            !special
                .global_expressions
                .iter()
                .any(|(_, e)| matches!(e, naga::Expression::Override(_))),
            "{what}: overrides left unspecialised"
        );
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&special)
            .unwrap_or_else(|e| panic!("{what}: specialised module invalid: {e:?}"));
        // What each override must be, from the spec's fields (not from
        // `constants()`, so a value passed under the wrong name shows).
        let b = |x: bool| f64::from(u8::from(x));
        let mut want = vec![
            ("ARITY", f64::from(spec.arity)),
            ("DIM", f64::from(spec.dim)),
            ("BORDER", b(spec.border)),
        ];
        match k {
            Kernel::Stencil1 => {
                want.push(("N_T", f64::from(spec.n_t[0])));
                want.push(("VEC", b(spec.vec)));
                want.push(("TERMS", f64::from(spec.terms)));
                want.push(("SUM", b(spec.sum)));
                want.push(("CELLS", f64::from(spec.cells)));
            }
            Kernel::Stencil2 => {
                want.push(("N_T_R", f64::from(spec.n_t[0])));
                want.push(("N_T_C", f64::from(spec.n_t[1])));
            }
        }
        assert_eq!(constants.len(), want.len(), "{what}: {constants:?}");
        for (n, v) in want {
            // main_tiled runs interior cells only (it never reads BORDER);
            // only main_tiled reads CELLS.
            let unused = (spec.tiled && n == "BORDER") || (!spec.tiled && n == "CELLS");
            if unused && constant_value(&special, n).is_none() {
                continue;
            }
            assert_eq!(
                constant_value(&special, n),
                Some(v),
                "{what}: override {n} did not come out as {v} (not set, set under another \
                 name, or unused by the entry point)"
            );
        }
        let phases = match k {
            Kernel::Stencil1 => spec.arity,
            Kernel::Stencil2 => spec.arity * spec.arity,
        };
        assert_eq!(
            constant_value(&special, "NP"),
            Some(f64::from(phases.min(MAX_PHASES))),
            "{what}: NP"
        );
        checked += 1;
    }
    assert!(checked >= 60, "only {checked} specialisations checked");
}

/// The check above can fail: a spec whose override name the shader lacks,
/// or whose value is left out, is refused by the same override pass.
#[test]
fn a_misnamed_or_missing_override_is_refused() {
    let k = Kernel::Stencil1;
    let module = validate(k.file(), k.source());
    let info = Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .unwrap();
    let mut pc = naga::back::PipelineConstants::default();
    pc.insert("ARITYY".to_string(), 3.0);
    let e = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, "main")),
        &pc,
    );
    assert!(e.is_err(), "a misspelt override was accepted");
    // No values at all: the defaults apply, and ARITY comes out as 2, not 3,
    // so the value check of the test above would see it.
    let (special, _) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, "main")),
        &naga::back::PipelineConstants::default(),
    )
    .unwrap();
    assert_eq!(constant_value(&special, "ARITY"), Some(2.0));
}
