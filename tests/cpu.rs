//! The `cpu` test binary: the library on the CPU, no device needed — the
//! f64 reference against the papers' formulas, properties and the golden
//! vectors; the fast CPU backend, fusion, blocks and streams against the
//! reference; the bench runner's checks; the GPU schedule run by its CPU
//! emulator; the shaders and their prelude validated by naga; the render
//! code that needs no GPU (camera, figure layout, meshes, plots); and the
//! fuzz inputs replayed. Each module is one former test file.

mod support;

mod cpu {
    mod algebra;
    mod auto_rule;
    mod bench;
    mod blocks;
    mod fast_cpu;
    mod fuse;
    mod fuse_rank1;
    mod fuse_reflect;
    mod fuzz_seeds;
    mod golden;
    mod gpu_shaders;
    mod options;
    mod properties;
    mod render_camera;
    mod render_layout;
    mod render_mesh;
    mod render_plot;
    mod schedule_emulate;
    mod shader_prelude;
    mod stream;
}
