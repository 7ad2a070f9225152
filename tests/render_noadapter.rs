//! With no usable backend, opening the render device fails with the
//! install hint rather than a panic. Alone in its own test binary because it
//! sets WGPU_BACKEND for the whole process.

#[test]
fn no_backend_gives_no_render_adapter_error() {
    // Metal does not exist on Linux, so no adapter can be found.
    std::env::set_var("WGPU_BACKEND", "metal");
    match subdiv::render::open_headless() {
        Err(e @ subdiv::Error::NoRenderAdapter(_)) => {
            assert!(e.to_string().contains("mesa-vulkan-drivers"), "{e}");
        }
        Err(other) => panic!("expected NoRenderAdapter, got {other:?}"),
        Ok(h) if cfg!(target_os = "macos") => drop(h),
        Ok(h) => panic!(
            "an adapter was found with WGPU_BACKEND=metal: {}",
            h.describe()
        ),
    }
}
