//! A headless wgpu device: no window, no surface. Vulkan first (a GPU, or Mesa's lavapipe),
//! then OpenGL ES through EGL (a GPU, or Mesa's llvmpipe).

use crate::RenderError;

/// The device and queue every renderer of this process shares.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// "name (backend, device type)", for logs and benchmarks.
    pub adapter: String,
}

impl Gpu {
    /// Opens the first adapter that works. `WGPU_BACKEND` (e.g. `gl`) narrows the search.
    pub fn headless() -> Result<Gpu, RenderError> {
        let mut tried = Vec::new();
        for backends in [wgpu::Backends::VULKAN, wgpu::Backends::GL] {
            let backends = wgpu::Backends::from_env().map_or(backends, |env| env & backends);
            if backends.is_empty() {
                continue;
            }
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            desc.flags = wgpu::InstanceFlags::empty();
            let instance = wgpu::Instance::new(desc);
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            let adapter = match pollster::block_on(instance.request_adapter(&options)) {
                Ok(a) => a,
                Err(e) => {
                    tried.push(format!("{backends:?}: {e}"));
                    continue;
                }
            };
            let info = adapter.get_info();
            let descriptor = wgpu::DeviceDescriptor {
                label: Some("pivot-render"),
                required_limits: wgpu::Limits::downlevel_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            };
            match pollster::block_on(adapter.request_device(&descriptor)) {
                Ok((device, queue)) => {
                    return Ok(Gpu {
                        device,
                        queue,
                        adapter: format!(
                            "{} ({:?}, {:?})",
                            info.name, info.backend, info.device_type
                        ),
                    })
                }
                Err(e) => tried.push(format!("{} ({:?}): {e}", info.name, info.backend)),
            }
        }
        if tried.is_empty() {
            tried.push("WGPU_BACKEND leaves neither Vulkan nor GL".into());
        }
        Err(RenderError::NoAdapter(tried.join("; ")))
    }
}
