//! The wall view inside egui: the `render` crate draws into a texture that egui shows.

use render::{Camera, Frame, Models, OFFSCREEN_FORMAT, RenderError, Renderer};

/// A [`Renderer`] drawing into a texture registered with egui's wgpu renderer.
pub struct GpuView {
    renderer: Renderer,
    target: Option<(wgpu::Texture, wgpu::TextureView, [u32; 2], egui::TextureId)>,
}

use render::wgpu;

impl std::fmt::Debug for GpuView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuView").finish_non_exhaustive()
    }
}

impl GpuView {
    /// A view on eframe's device.
    ///
    /// # Errors
    /// The renderer's setup error.
    pub fn new(state: &egui_wgpu::RenderState, models: &Models) -> Result<Self, RenderError> {
        Ok(Self {
            renderer: Renderer::new(&state.device, OFFSCREEN_FORMAT, models)?,
            target: None,
        })
    }

    /// Draws `frame` into the texture (resized to `size` pixels) and returns it for egui.
    pub fn paint(
        &mut self,
        state: &egui_wgpu::RenderState,
        frame: &Frame,
        camera: &Camera,
        size: [u32; 2],
    ) -> egui::TextureId {
        let size = [
            size[0].clamp(1, render::MAX_SIDE),
            size[1].clamp(1, render::MAX_SIDE),
        ];
        let device = &state.device;
        if self.target.as_ref().is_none_or(|t| t.2 != size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("sandbox view"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: OFFSCREEN_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[wgpu::TextureFormat::Rgba8Unorm],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            // egui blends in gamma space: it gets the sRGB bytes as they are.
            let shown = texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(wgpu::TextureFormat::Rgba8Unorm),
                ..wgpu::TextureViewDescriptor::default()
            });
            let mut egui_renderer = state.renderer.write();
            let id = match self.target.take() {
                Some((_, _, _, id)) => {
                    egui_renderer.update_egui_texture_from_wgpu_texture(
                        device,
                        &shown,
                        wgpu::FilterMode::Linear,
                        id,
                    );
                    id
                }
                None => {
                    egui_renderer.register_native_texture(device, &shown, wgpu::FilterMode::Linear)
                }
            };
            self.target = Some((texture, view, size, id));
        }
        let Some((_, view, _, id)) = &self.target else {
            return egui::TextureId::default();
        };
        self.renderer
            .prepare(device, &state.queue, frame, camera, size);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sandbox view"),
        });
        self.renderer.render(device, &mut encoder, view, size);
        state.queue.submit([encoder.finish()]);
        *id
    }
}
