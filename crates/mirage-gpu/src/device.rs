//! A GPU without a window: the adapter wgpu picks (a real GPU, or Mesa's lavapipe), and
//! reading results back.

/// Why there is no GPU to work on, or a result did not come back.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter (a software one: apt-get install mesa-vulkan-drivers): {0}")]
    NoAdapter(String),
    #[error("the GPU adapter refused a device: {0}")]
    Device(String),
    #[error("the GPU did not hand back its result: {0}")]
    Readback(String),
    #[error("the scene's geometry or textures exceed the GPU's buffer limits")]
    WorldTooLarge,
    /// A scene the GPU renderer does not draw as the CPU does ([`crate::supports`]).
    #[error(transparent)]
    Unsupported(#[from] crate::Unsupported),
    #[error(transparent)]
    March(#[from] crate::march::MarchError),
}

/// A device and its queue, with what the adapter is (cloning shares them).
#[derive(Clone, Debug)]
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: wgpu::AdapterInfo,
}

impl Gpu {
    /// The default adapter's device, blocking until it is ready.
    pub fn new() -> Result<Gpu, GpuError> {
        // Vulkan, Metal or DX12 (GL only when WGPU_BACKEND asks: probing it wakes the window
        // system, which a render node has not got).
        let instance = wgpu::Instance::new(
            wgpu::InstanceDescriptor {
                backends: wgpu::Backends::PRIMARY,
                ..wgpu::InstanceDescriptor::new_without_display_handle()
            }
            .with_env(),
        );
        let adapter =
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
                .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
                .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Gpu {
            device,
            queue,
            adapter: adapter.get_info(),
        })
    }

    /// One line naming the adapter: name, kind, backend, driver.
    pub fn describe(&self) -> String {
        let a = &self.adapter;
        format!(
            "{} ({:?}, {:?}, {} {})",
            a.name, a.device_type, a.backend, a.driver, a.driver_info
        )
    }

    /// Waits until the queue's work is done.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Readback(e.to_string()))
    }

    /// The first `size` bytes of `buffer` (which needs `COPY_SRC`).
    pub fn read_buffer(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, GpuError> {
        let staging = self.staging(size);
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.queue.submit([encoder.finish()]);
        self.map(&staging)
    }

    /// The texels of a 2D `texture` (which needs `COPY_SRC`), rows packed.
    pub fn read_texture(&self, texture: &wgpu::Texture) -> Result<Vec<u8>, GpuError> {
        let (w, h) = (texture.width(), texture.height());
        let texel = texture.format().block_copy_size(None).unwrap_or(4);
        let row = (w * texel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = self.staging(row as u64 * h as u64);
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let padded = self.map(&staging)?;
        Ok((0..h as usize)
            .flat_map(|y| &padded[y * row as usize..y * row as usize + (w * texel) as usize])
            .copied()
            .collect())
    }

    /// The colour of a [`RADIANCE`](crate::RADIANCE) texture (the straight view's,
    /// the march's): per texel, row-major, exposed scene-linear RGB.
    pub fn read_radiance(&self, texture: &wgpu::Texture) -> Result<Vec<[f32; 3]>, GpuError> {
        let bytes = self.read_texture(texture)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|t| {
                let h = |k: usize| half::f16::from_le_bytes([t[2 * k], t[2 * k + 1]]).to_f32();
                [h(0), h(1), h(2)]
            })
            .collect())
    }

    fn staging(&self, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        })
    }

    fn map(&self, staging: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let (tx, rx) = std::sync::mpsc::channel();
        staging
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| drop(tx.send(r)));
        self.wait()?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let bytes = staging
            .slice(..)
            .get_mapped_range()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .to_vec();
        Ok(bytes)
    }
}
