//! [`GpuContext`]: the adapter, the device, the kernels, and the error plumbing.

use super::caps::{DeviceCaps, GpuInfo, TAP_BLOCK_VEC4, WORKGROUP_SIZE};
use super::kernels::Kernels;
use super::options::ContextOptions;
use crate::error::{Error, Result};
use crate::limits::MAX_OUTPUT_VALUES;
use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex, OnceLock};
use std::task::{Context, Poll, Waker};

/// An open GPU device with the subdivision kernels ready to run.
///
/// Cheap to clone (the device is shared). The adapter is chosen by wgpu's
/// usual environment variables: `WGPU_BACKEND` (e.g. `vulkan`, `gl`),
/// `WGPU_ADAPTER_NAME` (a case-insensitive substring of the adapter's name)
/// and `WGPU_POWER_PREF` (`low`/`high`). The device is opened with the
/// adapter's own limits, so jobs may use buffers as large as it allows.
#[derive(Clone)]
pub struct GpuContext {
    inner: Arc<Inner>,
}

struct Inner {
    // Kept alive for the device's sake.
    _instance: wgpu::Instance,
    _adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    kernels: Kernels,
    // The device shares memory with the host and buffers may be mapped
    // whatever their other usages (MAPPABLE_PRIMARY_BUFFERS).
    unified: bool,
    // TIMESTAMP_QUERY is on and the queue's clock ticks ([`super::timing`]).
    timestamps: bool,
    lost: Arc<Mutex<Option<String>>>,
    uncaptured: Arc<Mutex<Vec<String>>>,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.inner.info.name)
            .field("backend", &self.inner.info.backend)
            .finish_non_exhaustive()
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The adapter named by `WGPU_ADAPTER_NAME`, or wgpu's choice.
///
/// wgpu's own `initialize_adapter_from_env` panics when the name matches
/// nothing; this returns [`Error::NoAdapter`] listing what exists instead.
pub(crate) async fn pick_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter> {
    if let Ok(want) = std::env::var("WGPU_ADAPTER_NAME") {
        let want_lc = want.to_lowercase();
        let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        let names: Vec<String> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} ({:?})", i.name, i.backend)
            })
            .collect();
        return adapters
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&want_lc))
            .ok_or_else(|| {
                Error::NoAdapter(format!(
                    "WGPU_ADAPTER_NAME={want} matches none of the adapters: {}",
                    if names.is_empty() {
                        "none found".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            });
    }
    instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env()
                .unwrap_or(wgpu::PowerPreference::HighPerformance),
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        })
        .await
        .map_err(|e| Error::NoAdapter(e.to_string()))
}

/// Error scopes around a batch of GPU calls: out-of-memory, validation and
/// internal errors become [`Error::Gpu`] instead of wgpu's default panic.
pub(crate) struct Scopes {
    guards: Vec<wgpu::ErrorScopeGuard>,
}

impl Scopes {
    pub(crate) fn push(device: &wgpu::Device) -> Scopes {
        Scopes {
            guards: [
                wgpu::ErrorFilter::Internal,
                wgpu::ErrorFilter::OutOfMemory,
                wgpu::ErrorFilter::Validation,
            ]
            .into_iter()
            .map(|f| device.push_error_scope(f))
            .collect(),
        }
    }

    /// Pops the scopes (innermost first, synchronously) and returns a future
    /// of the first error they caught, tagged with `what`.
    pub(crate) fn pop(self, what: &str) -> impl Future<Output = Result<()>> + Send + 'static {
        let futures: Vec<_> = self.guards.into_iter().rev().map(|g| g.pop()).collect();
        let what = what.to_string();
        async move {
            for f in futures {
                if let Some(e) = f.await {
                    let kind = match e {
                        wgpu::Error::OutOfMemory { .. } => "out of GPU memory",
                        wgpu::Error::Validation { .. } => "wgpu validation error",
                        wgpu::Error::Internal { .. } => "internal GPU error",
                    };
                    return Err(Error::Gpu(format!("{what}: {kind}: {}", describe(&e))));
                }
            }
            Ok(())
        }
    }
}

/// A wgpu error with its chain of causes, on one line.
fn describe(e: &wgpu::Error) -> String {
    let mut parts = vec![e.to_string()];
    let mut src = std::error::Error::source(e);
    while let Some(s) = src {
        let t = s.to_string();
        if !parts.iter().any(|p| p.contains(t.as_str())) {
            parts.push(t);
        }
        src = s.source();
    }
    parts
        .join(": ")
        .replace('\n', " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The outcome of a mapping (once wgpu calls back) and who to wake for it.
type MapState = Arc<
    Mutex<(
        Option<std::result::Result<(), wgpu::BufferAsyncError>>,
        Option<Waker>,
    )>,
>;

/// A buffer mapping in flight: resolves when wgpu calls back.
struct MapFuture {
    state: MapState,
}

impl Future for MapFuture {
    type Output = std::result::Result<(), wgpu::BufferAsyncError>;
    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let mut s = lock(&self.state);
        match s.0.take() {
            Some(r) => Poll::Ready(r),
            None => {
                s.1 = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}

impl GpuContext {
    /// Opens the adapter chosen by the environment (see the type's docs) and a device on it.
    ///
    /// Without `WGPU_BACKEND`, the native APIs (Vulkan, Metal, DX12) are tried
    /// first and OpenGL only when they offer no adapter: probing GL on a
    /// headless machine is slow and prints display-server warnings.
    pub(super) async fn new_async(opts: ContextOptions) -> Result<GpuContext> {
        if std::env::var("WGPU_BACKEND").is_ok_and(|b| !b.trim().is_empty()) {
            return Self::open(None, opts).await;
        }
        match Self::open(Some(wgpu::Backends::PRIMARY), opts).await {
            Err(Error::NoAdapter(_)) => Self::open(Some(wgpu::Backends::all()), opts).await,
            r => r,
        }
    }

    async fn open(backends: Option<wgpu::Backends>, opts: ContextOptions) -> Result<GpuContext> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if let Some(b) = backends {
            desc.backends = b;
        }
        let instance = wgpu::Instance::new(desc);
        let adapter = pick_adapter(&instance).await?;
        let info = adapter.get_info();
        let down = adapter.get_downlevel_capabilities();
        if !down.flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            return Err(Error::NoAdapter(format!(
                "adapter {} ({:?}) has no compute shaders",
                info.name, info.backend
            )));
        }
        let wanted = adapter.limits();
        if wanted.max_storage_buffers_per_shader_stage < 3 {
            return Err(Error::NoAdapter(format!(
                "adapter {} allows {} storage buffers per shader stage; the kernels need 3",
                info.name, wanted.max_storage_buffers_per_shader_stage
            )));
        }
        let tap_block = u64::from(TAP_BLOCK_VEC4) * 16;
        if wanted.max_uniform_buffer_binding_size < tap_block {
            return Err(Error::NoAdapter(format!(
                "adapter {} binds at most {} bytes of uniforms; the kernels' tap block needs {tap_block}",
                info.name, wanted.max_uniform_buffer_binding_size
            )));
        }
        if wanted.max_compute_invocations_per_workgroup < WORKGROUP_SIZE
            || wanted.max_compute_workgroup_size_x < WORKGROUP_SIZE
        {
            return Err(Error::NoAdapter(format!(
                "adapter {} runs at most {} invocations per workgroup; the kernels need {}",
                info.name,
                wanted
                    .max_compute_invocations_per_workgroup
                    .min(wanted.max_compute_workgroup_size_x),
                WORKGROUP_SIZE
            )));
        }
        // Where the GPU shares the host's memory (lavapipe, integrated GPUs),
        // results are mapped straight out of the buffers the kernels wrote,
        // without a copy into a readback buffer; on a discrete GPU that
        // would read across the bus, so it is not asked for there.
        let shared_memory = matches!(
            info.device_type,
            wgpu::DeviceType::Cpu | wgpu::DeviceType::IntegratedGpu
        );
        let unified = shared_memory
            && adapter
                .features()
                .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("subdiv device"),
                required_features: opts.features(adapter.features())
                    | if unified {
                        wgpu::Features::MAPPABLE_PRIMARY_BUFFERS
                    } else {
                        wgpu::Features::empty()
                    },
                // The adapter's own limits: the big buffers need its maxima, not WebGPU's defaults.
                required_limits: wanted,
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| Error::NoAdapter(format!("cannot open a device on {}: {e}", info.name)))?;
        let lost = Arc::new(Mutex::new(None));
        let l = lost.clone();
        device.set_device_lost_callback(move |reason, msg| {
            *lock(&l) = Some(if msg.is_empty() {
                format!("{reason:?}")
            } else {
                format!("{reason:?}: {msg}")
            });
        });
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let u = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            lock(&u).push(describe(&e));
        }));
        let scopes = Scopes::push(&device);
        let kernels = Kernels::new(&device);
        scopes.pop("compiling the kernels").await?;
        let limits = device.limits();
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY)
            && queue.get_timestamp_period() > 0.0;
        Ok(GpuContext {
            inner: Arc::new(Inner {
                _instance: instance,
                _adapter: adapter,
                device,
                queue,
                info,
                limits,
                kernels,
                unified,
                timestamps,
                lost,
                uncaptured,
            }),
        })
    }

    /// Opens the adapter chosen by the environment (see the type's docs) and a
    /// device on it. Without `WGPU_BACKEND`, the native APIs (Vulkan, Metal,
    /// DX12) are tried first and OpenGL only when they offer no adapter.
    ///
    /// Timestamp queries are asked for unless [`super::TIMESTAMPS_ENV`] turns
    /// them off ([`ContextOptions::from_env`]).
    pub fn new() -> Result<GpuContext> {
        Self::with_options(ContextOptions::from_env())
    }

    /// [`GpuContext::new`] with explicit options (the environment's
    /// [`super::TIMESTAMPS_ENV`] is not read).
    pub fn with_options(opts: ContextOptions) -> Result<GpuContext> {
        pollster::block_on(Self::new_async(opts))
    }

    /// Whether kernels are timed by the device's timestamp queries: the
    /// adapter offers [`wgpu::Features::TIMESTAMP_QUERY`], the context
    /// asked for it ([`ContextOptions::timestamps`]) and the queue's
    /// timestamp period is positive.
    pub(crate) fn timestamps(&self) -> bool {
        self.inner.timestamps
    }

    /// One context per process, opened on first use. Later calls return the
    /// same device (or the same error, without retrying).
    pub fn shared() -> Result<GpuContext> {
        static SHARED: OnceLock<std::result::Result<GpuContext, String>> = OnceLock::new();
        SHARED
            .get_or_init(|| {
                Self::new().map_err(|e| match e {
                    Error::NoAdapter(why) => why,
                    e => e.to_string(),
                })
            })
            .clone()
            .map_err(Error::NoAdapter)
    }

    /// The adapter's name, backend, driver.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.inner.info
    }

    /// Whether the adapter is a software one, a CPU device such as lavapipe
    /// or llvmpipe ([`wgpu::DeviceType::Cpu`]): the door's `auto` backend
    /// then refines on the fast CPU backend instead.
    pub fn is_software(&self) -> bool {
        self.inner.info.device_type == wgpu::DeviceType::Cpu
    }

    /// The limits a job is planned against.
    pub fn caps(&self) -> DeviceCaps {
        DeviceCaps::from_limits(&self.inner.limits)
    }

    /// Whether the device shares memory with the host, so results are
    /// mapped straight out of the buffers the kernels wrote (no copy into a
    /// readback buffer); see [`super::StagedRun::set_direct_map`].
    pub(crate) fn unified_memory(&self) -> bool {
        self.inner.unified
    }

    /// The wgpu device (for callers that draw from [`super::GpuBuffer`]s).
    pub fn device(&self) -> &wgpu::Device {
        &self.inner.device
    }

    /// The device's queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.inner.queue
    }

    /// The adapter and the limits that bound a job.
    pub fn info(&self) -> GpuInfo {
        let i = self.adapter_info();
        let caps = self.caps();
        let driver = match (i.driver.is_empty(), i.driver_info.is_empty()) {
            (false, false) => format!("{} {}", i.driver, i.driver_info),
            (false, true) => i.driver.clone(),
            (true, false) => i.driver_info.clone(),
            (true, true) => "unknown".into(),
        };
        GpuInfo {
            name: i.name.clone(),
            backend: format!("{:?}", i.backend),
            device_type: format!("{:?}", i.device_type),
            driver,
            max_storage_binding: caps.max_storage_binding,
            max_buffer: caps.max_buffer,
            max_workgroups_per_dim: caps.max_workgroups_per_dim,
            max_level_values: caps.max_values().min(MAX_OUTPUT_VALUES as u64),
            kernel_timer: self.kernel_timer().into(),
        }
    }

    pub(crate) fn kernels(&self) -> &Kernels {
        &self.inner.kernels
    }

    /// [`Error::Gpu`] if the device was lost or raised errors outside any scope.
    pub(crate) fn health(&self) -> Result<()> {
        // Device-lost callbacks run inside poll; a non-blocking one flushes them.
        let _ = self.inner.device.poll(wgpu::PollType::Poll);
        if let Some(why) = lock(&self.inner.lost).clone() {
            return Err(Error::Gpu(format!(
                "the GPU device was lost ({why}); open a new context or use --backend cpu"
            )));
        }
        let errs = std::mem::take(&mut *lock(&self.inner.uncaptured));
        if let Some(e) = errs.first() {
            return Err(Error::Gpu(format!("uncaptured wgpu error: {e}")));
        }
        Ok(())
    }

    /// Waits for all submitted work (callbacks included) to finish.
    pub(crate) fn wait(&self) -> Result<()> {
        self.inner
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the GPU failed: {e}")))?;
        self.health()
    }

    /// Maps `slice` for reading and waits until the mapping is done. The
    /// callback may run in another thread's poll of the shared device (tests
    /// and the benches share one context), so the wait for the device is
    /// followed by a wait for the callback itself.
    pub(crate) async fn map_read(&self, slice: &wgpu::BufferSlice<'_>, what: &str) -> Result<()> {
        let state: MapState = Arc::new(Mutex::new((None, None)));
        let s = state.clone();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let mut g = lock(&s);
            g.0 = Some(r);
            if let Some(w) = g.1.take() {
                w.wake();
            }
        });
        // Native backends run callbacks only inside poll.
        self.wait()?;
        MapFuture { state }
            .await
            .map_err(|e| Error::Gpu(format!("mapping {what} failed: {e}")))
    }

    /// Reads the first `values` f32 of a `MAP_READ` buffer.
    pub(crate) async fn read_f32(&self, buffer: &wgpu::Buffer, values: u64) -> Result<Vec<f32>> {
        self.read_f32_with(buffer, values, |v| Ok(v.to_vec())).await
    }

    /// Maps the first `values` f32 of `buffer` and hands them to `f`, so
    /// callers copy straight out of the mapping (no intermediate vector).
    pub(crate) async fn read_f32_with<T>(
        &self,
        buffer: &wgpu::Buffer,
        values: u64,
        f: impl FnOnce(&[f32]) -> Result<T>,
    ) -> Result<T> {
        let slice = buffer.slice(0..values * 4);
        self.map_read(&slice, "a result buffer").await?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading a result buffer failed: {e}")))?;
            match bytemuck::try_cast_slice::<u8, f32>(&view) {
                Ok(v) => f(v),
                Err(_) => f(&bytemuck::pod_collect_to_vec::<u8, f32>(&view)),
            }
        };
        buffer.unmap();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx_or_skip() -> Option<GpuContext> {
        // The application's first step (see ensure_runtime_dir): without it
        // Mesa prints an error line on every start.
        ensure_runtime_dir();
        match GpuContext::shared() {
            Ok(c) => Some(c),
            Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
                panic!("CI=true but no GPU adapter opened: {e}")
            }
            Err(e) => {
                eprintln!("\n######## SKIP: no GPU adapter ({e}); GPU unit test NOT run.\n");
                None
            }
        }
    }

    /// A buffer with no usage is invalid with any feature: a validation
    /// error (MAP_READ | STORAGE would be valid where the context asked for
    /// MAPPABLE_PRIMARY_BUFFERS).
    fn bad_buffer(device: &wgpu::Device) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("deliberately invalid buffer"),
            size: 16,
            usage: wgpu::BufferUsages::empty(),
            mapped_at_creation: false,
        })
    }

    #[test]
    fn scoped_validation_errors_become_typed_errors() {
        let Some(ctx) = ctx_or_skip() else { return };
        let scopes = Scopes::push(ctx.device());
        let _b = bad_buffer(ctx.device());
        match pollster::block_on(scopes.pop("making a bad buffer")) {
            Err(Error::Gpu(m)) => assert!(m.contains("validation"), "{m}"),
            other => panic!("expected Error::Gpu, got {other:?}"),
        }
        ctx.health()
            .expect("a scoped error leaves the context healthy");
    }

    #[test]
    fn unscoped_errors_are_reported_not_panicked() {
        let Some(ctx) = ctx_or_skip() else { return };
        // A private context: the error must not leak into other tests' runs.
        let ctx = GpuContext::new().unwrap_or(ctx);
        let _b = bad_buffer(ctx.device());
        match ctx.health() {
            Err(Error::Gpu(m)) => assert!(m.contains("uncaptured"), "{m}"),
            other => panic!("expected Error::Gpu, got {other:?}"),
        }
        ctx.health().expect("reported once");
    }
}

#[cfg(test)]
mod send_tests {
    use super::*;
    use crate::gpu::{RunOptions, Schedule};

    fn send_sync<T: Send + Sync>() {}
    fn send<T: Send>(_: &T) {}

    /// The async API can run on multi-threaded executors (compiles or fails; never runs).
    #[allow(dead_code)]
    fn futures_are_send(ctx: &GpuContext, s: &Schedule, o: &RunOptions) {
        send_sync::<GpuContext>();
        send_sync::<crate::gpu::GpuBuffer>();
        send(&ctx.run_async(s, &[], o));
        send(&GpuContext::new_async(ContextOptions::default()));
    }
}

/// Gives the process a valid `XDG_RUNTIME_DIR`, once: a step for the
/// application to take before the first wgpu instance, ideally first thing
/// in `main`, before it starts any thread (it sets an environment variable).
///
/// Without one, Mesa's drivers (lavapipe, llvmpipe) print "error:
/// XDG_RUNTIME_DIR is invalid or not set" on stderr from every instance,
/// which breaks the rule that a successful run prints no `error:` line.
/// The library never calls it (nor sets any environment variable) itself:
/// the `subdiv` binary calls it first in `main`, the Python module when it
/// is imported, and the GPU test harness before its tests start.
///
/// An existing value is kept when it is an absolute path to a directory
/// (the XDG spec asks for one owned by this user with mode 0700, but one
/// the user set is kept as their choice); otherwise the variable is set to
/// `$TMPDIR/subdiv-runtime-<uid>`, a private 0700 directory created if
/// needed (and refused if someone else owns it or it is a link), or to a
/// fresh private temporary directory. Does nothing off Unix.
pub fn ensure_runtime_dir() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        #[cfg(unix)]
        if let Some(dir) = runtime_dir_to_set() {
            // Once, by the application, before its first instance (and, as
            // documented, before it starts threads that read the environment).
            std::env::set_var("XDG_RUNTIME_DIR", dir);
        }
    });
}

/// True when `dir` is a directory (not a link) owned by this user, mode 0700.
#[cfg(unix)]
fn private_dir(dir: &std::path::Path) -> bool {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    std::fs::symlink_metadata(dir)
        .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o777 == 0o700)
}

/// The directory to set `XDG_RUNTIME_DIR` to, or `None` to keep it.
#[cfg(unix)]
fn runtime_dir_to_set() -> Option<std::path::PathBuf> {
    use std::os::unix::fs::DirBuilderExt;
    if let Some(cur) = std::env::var_os("XDG_RUNTIME_DIR") {
        let cur = std::path::PathBuf::from(cur);
        if cur.is_absolute() && std::fs::metadata(&cur).is_ok_and(|m| m.is_dir()) {
            // A directory we cannot vouch for (e.g. root's /run/user/0 seen by
            // another user) is still the user's choice when it exists.
            return None;
        }
    }
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    let dir = std::env::temp_dir().join(format!("subdiv-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    if private_dir(&dir) {
        return Some(dir);
    }
    // Taken by someone else, or not private: a fresh one, kept for the process.
    tempfile::Builder::new()
        .prefix("subdiv-runtime-")
        .tempdir()
        .ok()
        .map(|d| d.keep())
}
