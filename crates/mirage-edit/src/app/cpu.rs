//! The viewport's picture by the CPU renderer, off the UI thread: a quarter-resolution
//! preview whenever the view changes, then the full resolution once it rests.

use super::viewport::pixel_size;
use super::{Editor, ViewMode};
use egui::Rect;
use mirage_core::camera::Camera;
use mirage_render::render::{Aovs, Renderer};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};

/// The CPU picture: the texture shown, the view it shows, the view wanted, and the render
/// on its way.
#[derive(Default)]
pub(super) struct CpuView {
    texture: Option<egui::TextureHandle>,
    /// The view (key) the texture shows, and the one the viewport wants.
    rendered: Option<u64>,
    wanted: Option<u64>,
    rendering: Option<InFlight>,
}

/// A render on a worker thread.
struct InFlight {
    /// Where its picture arrives.
    rx: Receiver<Preview>,
    /// The view it renders.
    key: u64,
    /// What cancels it, where it is a full-resolution one.
    cancel: Option<Arc<AtomicBool>>,
}

/// A rendered viewport picture and the view it shows.
struct Preview {
    key: u64,
    size: [usize; 2],
    rgba: Vec<u8>,
}

impl CpuView {
    /// Whether the texture shows the view wanted, with no render in flight.
    pub(super) fn settled(&self) -> bool {
        self.rendering.is_none() && self.wanted.is_some() && self.rendered == self.wanted
    }

    pub(super) fn picture_size(&self) -> Option<[usize; 2]> {
        self.texture.as_ref().map(|t| t.size())
    }

    pub(super) fn texture_id(&self) -> Option<egui::TextureId> {
        self.texture.as_ref().map(|t| t.id())
    }

    /// Marks the texture as showing no view: its world is gone (another scene was opened),
    /// which the view key does not tell.
    pub(super) fn forget_view(&mut self) {
        self.rendered = None;
    }
}

impl Editor {
    /// Keeps the viewport texture current: renders off the UI thread (one render in flight;
    /// when it lands and the view has changed meanwhile, the next starts), so dragging and
    /// solving never wait for the picture.
    pub(super) fn render_view(&mut self, ctx: &egui::Context, rect: Rect) {
        let view = &mut self.cpu;
        if let Some(in_flight) = &view.rendering
            && let Ok(Preview { key, size, rgba }) = in_flight.rx.try_recv()
        {
            let image = egui::ColorImage::from_rgba_unmultiplied(size, &rgba);
            match &mut view.texture {
                Some(t) => t.set(image, egui::TextureOptions::LINEAR),
                None => {
                    view.texture =
                        Some(ctx.load_texture("viewport", image, egui::TextureOptions::LINEAR))
                }
            }
            view.rendered = Some(key);
            view.rendering = None;
        }
        let full = pixel_size(ctx, rect).map(|n| n as usize);
        let quarter = [(full[0] / 4).max(16), (full[1] / 4).max(9)];
        let (key_quarter, key_full) = (self.view_key(quarter), self.view_key(full));
        let view = &mut self.cpu;
        view.wanted = Some(key_full);
        if view.rendered == Some(key_full) {
            return;
        }
        ctx.request_repaint();
        match &view.rendering {
            // A full-resolution picture of a view that has changed since: drop it, so that the
            // new view's preview need not wait.
            Some(InFlight {
                key,
                cancel: Some(cancel),
                ..
            }) if *key != key_full => {
                cancel.store(true, Ordering::Relaxed);
                view.rendering = None;
            }
            Some(_) => return,
            None => {}
        }
        // A quarter-resolution preview first, the full picture once the view rests.
        let (size, key) = if view.rendered == Some(key_quarter) {
            (full, key_full)
        } else {
            (quarter, key_quarter)
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let cam = Camera {
            width: size[0] as u32,
            height: size[1] as u32,
            ..self.camera
        };
        let s = &self.session.scene;
        let mut field = s.field.clone();
        if let Some(t) = &mut field.turbulence {
            t.time_s = self.time_s;
        }
        let (world, params, settings, mode) =
            (self.world.clone(), s.params.clone(), s.settings, self.mode);
        let (tx, rx) = channel();
        let repaint = ctx.clone();
        let stop = cancel.clone();
        std::thread::spawn(move || {
            let frame = |straight| {
                Renderer::new(&world, &field, &params, settings, cam, straight)
                    .render_unless(Aovs::default(), &|_| {}, &stop)
                    .map(|f| f.color)
            };
            let pixels = match mode {
                ViewMode::Straight => frame(true),
                ViewMode::Curved => frame(false),
                ViewMode::Split => frame(true).zip(frame(false)).map(|(a, b)| {
                    a.iter()
                        .zip(&b)
                        .enumerate()
                        .map(|(i, (l, r))| if i % size[0] < size[0] / 2 { *l } else { *r })
                        .collect()
                }),
            };
            let Some(pixels) = pixels else { return };
            let rgba: Vec<u8> = mirage_render::image_io::to_display_rgba8(world.view, &pixels);
            if tx.send(Preview { key, size, rgba }).is_ok() {
                repaint.request_repaint();
            }
        });
        self.cpu.rendering = Some(InFlight {
            rx,
            key,
            cancel: (size == full).then_some(cancel),
        });
    }
}
