//! [`GpuContext`]: the adapter, the device, the kernels, and the error plumbing.

use super::kernels::Kernels;
use super::schedule::DeviceCaps;
use crate::error::{Error, Result};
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
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    kernels: Kernels,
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
async fn pick_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter> {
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
                    return Err(Error::Gpu(format!("{what}: {kind}: {e}")));
                }
            }
            Ok(())
        }
    }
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
    pub async fn new_async() -> Result<GpuContext> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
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
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("subdiv device"),
                required_features: wgpu::Features::empty(),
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
            *lock(&l) = Some(format!("{reason:?}: {msg}"));
        });
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let u = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            lock(&u).push(e.to_string());
        }));
        let scopes = Scopes::push(&device);
        let kernels = Kernels::new(&device);
        scopes.pop("compiling the kernels").await?;
        let limits = device.limits();
        Ok(GpuContext {
            inner: Arc::new(Inner {
                _instance: instance,
                adapter,
                device,
                queue,
                info,
                limits,
                kernels,
                lost,
                uncaptured,
            }),
        })
    }

    /// Blocking [`GpuContext::new_async`].
    pub fn new() -> Result<GpuContext> {
        pollster::block_on(Self::new_async())
    }

    /// One context per process, opened on first use. Later calls return the
    /// same device (or the same error, without retrying).
    pub fn shared() -> Result<GpuContext> {
        static SHARED: OnceLock<std::result::Result<GpuContext, String>> = OnceLock::new();
        SHARED
            .get_or_init(|| Self::new().map_err(|e| e.to_string()))
            .clone()
            .map_err(Error::NoAdapter)
    }

    /// The adapter's name, backend, driver.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.inner.info
    }

    /// The adapter.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.inner.adapter
    }

    /// The device's limits (those of the adapter).
    pub fn limits(&self) -> &wgpu::Limits {
        &self.inner.limits
    }

    /// The limits a job is planned against.
    pub fn caps(&self) -> DeviceCaps {
        DeviceCaps::from_limits(&self.inner.limits)
    }

    /// The wgpu device (for callers that draw from [`super::GpuBuffer`]s).
    pub fn device(&self) -> &wgpu::Device {
        &self.inner.device
    }

    /// The device's queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.inner.queue
    }

    pub(crate) fn kernels(&self) -> &Kernels {
        &self.inner.kernels
    }

    /// [`Error::Gpu`] if the device was lost or raised errors outside any scope.
    pub(crate) fn health(&self) -> Result<()> {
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

    /// Reads the first `values` f32 of a `MAP_READ` buffer.
    pub(crate) async fn read_f32(&self, buffer: &wgpu::Buffer, values: u64) -> Result<Vec<f32>> {
        let state: MapState = Arc::new(Mutex::new((None, None)));
        let s = state.clone();
        let slice = buffer.slice(0..values * 4);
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
            .map_err(|e| Error::Gpu(format!("mapping a result buffer failed: {e}")))?;
        let data = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading a result buffer failed: {e}")))?;
            bytemuck::pod_collect_to_vec::<u8, f32>(&view)
        };
        buffer.unmap();
        Ok(data)
    }
}
