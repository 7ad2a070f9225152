//! CPU-only: the shader prelude (`#import` resolver, `src/gpu/prelude.rs`)
//! and the shared WGSL modules (`shaders/shared/`). Every assembled shader
//! validates with naga (all validation flags), the generated constants equal
//! their Rust twins, the shared modules on disk are the ones embedded and
//! each is used, and no block of code is repeated across `shaders/`.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use subdiv::boundary::Extension;
use subdiv::gpu::prelude::{assemble, constants, SHARED};
use subdiv::gpu::{
    Kernel, Stencil1Params, Stencil2Params, MAX_PHASES, TAP_BLOCK_VEC4, WORKGROUP_SIZE,
};

fn shaders() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

fn wgsl_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("shader directory")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .collect();
    v.sort();
    v
}

fn validate(name: &str, src: &str) -> naga::Module {
    let src = assemble(src).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        !src.lines().any(|l| l.trim_start().starts_with("#import")),
        "{name}: an import was left"
    );
    let m = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("{name}: parse error\n{}", e.emit_to_string(&src)));
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&m)
        .unwrap_or_else(|e| panic!("{name}: validation error\n{}", e.emit_to_string(&src)));
    m
}

fn const_u32(m: &naga::Module, name: &str) -> u32 {
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name}"));
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("{name} is not a u32 literal: {e:?}"),
    }
}

fn struct_size(m: &naga::Module, name: &str) -> u32 {
    m.types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => Some(*span),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no struct {name}"))
}

#[test]
fn every_assembled_shader_validates() {
    let files = wgsl_files(&shaders());
    assert!(files.len() >= 7, "{files:?}");
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let src = std::fs::read_to_string(&f).unwrap();
        let m = validate(&name, &src);
        assert!(!m.entry_points.is_empty(), "{name}: no entry point");
    }
}

#[test]
fn the_kernels_compile_what_is_on_disk_assembled() {
    for k in [Kernel::Stencil1, Kernel::Stencil2] {
        let disk = std::fs::read_to_string(shaders().join(k.file())).unwrap();
        assert_eq!(k.source(), disk, "{}: stale embedded source", k.file());
        assert_eq!(k.wgsl(), assemble(&disk).unwrap(), "{}", k.file());
        for module in ["constants", "boundary", "taps", "dispatch"] {
            assert!(
                k.source().contains(&format!("#import {module}")),
                "{} must import {module}",
                k.file()
            );
        }
    }
}

#[test]
fn generated_constants_and_structs_match_their_rust_twins() {
    for k in [Kernel::Stencil1, Kernel::Stencil2] {
        let m = validate(k.file(), k.source());
        assert_eq!(const_u32(&m, "WG"), WORKGROUP_SIZE);
        assert_eq!(const_u32(&m, "TAP_BLOCK"), TAP_BLOCK_VEC4);
        assert_eq!(const_u32(&m, "MAX_PHASES"), MAX_PHASES);
        for e in Extension::ALL {
            assert_eq!(const_u32(&m, e.wgsl_name()), e.code(), "{}", e.wgsl_name());
        }
        assert_eq!(m.entry_points[0].workgroup_size, [WORKGROUP_SIZE, 1, 1]);
        let want = match k {
            Kernel::Stencil1 => std::mem::size_of::<Stencil1Params>(),
            Kernel::Stencil2 => std::mem::size_of::<Stencil2Params>(),
        };
        assert_eq!(struct_size(&m, "Params") as usize, want, "{}", k.file());
    }
    // The codes are distinct, so a kernel cannot confuse two rules.
    let mut codes: Vec<u32> = Extension::ALL.iter().map(|e| e.code()).collect();
    codes.dedup();
    assert_eq!(codes.len(), Extension::ALL.len());
    // Nothing else defines them: the constants come only from the prelude.
    for f in wgsl_files(&shaders())
        .iter()
        .chain(&wgsl_files(&shaders().join("shared")))
    {
        let src = std::fs::read_to_string(f).unwrap();
        for name in ["WG", "TAP_BLOCK", "MAX_PHASES", "EXT_WRAP"] {
            let decl = format!("const {name}: u32 = ");
            let is_render = f
                .file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("render_");
            // The render shaders have their own, unrelated workgroup size.
            if !(is_render && name == "WG") {
                assert!(!src.contains(&decl), "{f:?} declares {name} itself");
            }
        }
    }
    assert!(constants().contains("const EXT_MIRROR: u32 = 2u;"));
}

#[test]
fn shared_modules_are_the_files_and_all_are_used() {
    let on_disk = wgsl_files(&shaders().join("shared"));
    assert_eq!(on_disk.len(), SHARED.len(), "{on_disk:?}");
    let users: Vec<String> = wgsl_files(&shaders())
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap())
        .collect();
    for (name, text) in SHARED {
        let disk = std::fs::read_to_string(shaders().join("shared").join(format!("{name}.wgsl")))
            .unwrap_or_else(|_| panic!("shaders/shared/{name}.wgsl"));
        assert_eq!(*text, disk, "{name}: stale embedded module");
        let import = format!("#import {name}");
        assert!(
            users.iter().any(|u| u.contains(&import)),
            "shaders/shared/{name}.wgsl is imported by nothing"
        );
    }
}

#[test]
fn imports_resolve_once_and_unknown_ones_fail() {
    let twice = "#import boundary\n#import boundary\nfn f() {}\n";
    let once = assemble(twice).unwrap();
    assert_eq!(once.matches("fn mirror(").count(), 1, "{once}");
    assert!(assemble("#import no_such_module\n")
        .unwrap_err()
        .contains("no_such_module"));
    // Nested: boundary uses the EXT_* codes, which only `constants` defines.
    let src = "#import constants\n#import boundary\n@compute @workgroup_size(1) fn main() { _ = land(0, 2, 0, EXT_MIRROR); }\n";
    validate("nested", src);
}

/// Lines that carry code: no blanks, comments, lone braces or the entry
/// point's attribute boilerplate (`@compute …`, `@builtin(…) …`, `) {`).
fn code_lines(src: &str) -> Vec<String> {
    src.lines()
        .map(|l| l.split("//").next().unwrap().trim().to_string())
        .filter(|l| {
            !l.is_empty()
                && !l.starts_with('@')
                && !matches!(
                    l.as_str(),
                    "}" | "{" | "};" | "} else {" | ") {" | "fn main("
                )
        })
        .collect()
}

#[test]
fn no_block_is_repeated_across_shaders() {
    const RUN: usize = 6;
    let mut files = wgsl_files(&shaders());
    files.extend(wgsl_files(&shaders().join("shared")));
    let mut seen: HashMap<Vec<String>, String> = HashMap::new();
    for f in &files {
        let name = f.strip_prefix(shaders()).unwrap().display().to_string();
        let lines = code_lines(&std::fs::read_to_string(f).unwrap());
        let mut mine: HashMap<Vec<String>, usize> = HashMap::new();
        for (k, w) in lines.windows(RUN).enumerate() {
            let w = w.to_vec();
            if let Some(other) = seen.get(&w) {
                panic!(
                    "{name} repeats a {RUN}-line block of {other}:\n{}",
                    w.join("\n")
                );
            }
            if let Some(&j) = mine.get(&w) {
                if k >= j + RUN {
                    panic!(
                        "{name} repeats a {RUN}-line block of itself:\n{}",
                        w.join("\n")
                    );
                }
            }
            mine.entry(w).or_insert(k);
        }
        for w in mine.into_keys() {
            seen.insert(w, name.clone());
        }
    }
}
