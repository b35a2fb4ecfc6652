//! Opening and saving scenes, exporting the view, and the recent-files list.

use super::{Editor, Pending, ViewMode};
use crate::state::Session;
use mirage_core::camera::Camera;
use mirage_core::scene::Scene;
use mirage_render::render::Aovs;
use mirage_render::scene_world::world;
use mirage_render::world::World;
use std::path::{Path, PathBuf};
use std::sync::Arc;

impl Editor {
    /// Keeps the recent-files list in `file` (one path per line), merging what it holds.
    pub fn remember_recent_in(&mut self, file: PathBuf) {
        let stored = std::fs::read_to_string(&file).unwrap_or_default();
        for line in stored.lines().filter(|l| !l.trim().is_empty()) {
            let p = PathBuf::from(line);
            if !self.recent.contains(&p) {
                self.recent.push(p);
            }
        }
        self.recent_file = Some(file);
        self.store_recent();
    }

    fn note_recent(&mut self, path: &Path) {
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_path_buf());
        self.recent.truncate(12);
        self.store_recent();
    }

    fn store_recent(&self) {
        if let Some(file) = &self.recent_file {
            let text: String = self
                .recent
                .iter()
                .map(|p| format!("{}\n", p.display()))
                .collect();
            // The list is a convenience: failing to keep it must not disturb editing.
            let _ = file.parent().map(std::fs::create_dir_all);
            let _ = std::fs::write(file, text);
        }
    }

    /// Opens a scene file; a bad file leaves the session as it was and shows the error.
    pub fn open(&mut self, path: PathBuf, discard: bool) {
        if self.session.dirty && !discard {
            self.confirm = Some(Pending::Open(path));
            return;
        }
        let loaded = Scene::load(&path)
            .map_err(|e| e.to_string())
            .and_then(|s| world(&s).map(|w| (s, w)).map_err(|e| e.to_string()));
        match loaded {
            Ok((scene, w)) => {
                self.path_text = path.display().to_string();
                self.note_recent(&path);
                self.replace_scene(scene, w, Some(path));
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Starts a new scene from the current camera, with no pairs and the tolerances an
    /// artist judges by (a quarter pixel: [`crate::state::new_scene`]).
    pub fn new_scene(&mut self, discard: bool) {
        if self.session.dirty && !discard {
            self.confirm = Some(Pending::New);
            return;
        }
        let made = crate::state::new_scene(&self.session.scene.camera)
            .map_err(|e| e.to_string())
            .and_then(|s| world(&s).map(|w| (s, w)).map_err(|e| e.to_string()));
        match made {
            Ok((scene, w)) => {
                self.path_text.clear();
                self.replace_scene(scene, w, None);
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Edits `scene` (drawn as `w`) from now on, read from `path` if it was.
    fn replace_scene(&mut self, scene: Scene, w: World, path: Option<PathBuf>) {
        self.camera = scene.camera;
        self.plate_camera = scene.plate.as_ref().map(|_| scene.camera);
        self.session = Session::new(scene);
        self.session.solve();
        self.world = Arc::new(w);
        self.path = path;
        self.cpu.forget_view();
        self.error = None;
    }

    /// Saves the scene (pairs and current parameters) to `path`, atomically.
    pub fn save(&mut self, path: PathBuf) {
        let text = self.session.saved().to_toml();
        match mirage_render::files::write_atomic(&path, text.as_bytes()) {
            Ok(_) => {
                self.note_recent(&path);
                self.session.dirty = false;
                self.path_text = path.display().to_string();
                self.path = Some(path);
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Renders the current view at the scene camera's full resolution with curved rays (or
    /// straight ones in the Straight mode) to `path` (.png or .exr), with its STMap beside it.
    pub fn export(&mut self, path: PathBuf) {
        use mirage_render::output::{FrameFiles, ImageFormat, write_frame};
        use mirage_render::shot::{Request, Shot, render_frame};
        let s = &self.session.scene;
        let request = Request {
            straight: self.mode == ViewMode::Straight,
            planes: Aovs {
                depth: false,
                stmap: true,
            },
            ..Request::default()
        };
        // The scene as the session has it (at the timeline's frame), seen from the view's
        // camera at the scene camera's size.
        let mut job = match Shot::new(s.clone(), &request) {
            Ok(shot) => shot.frame(None),
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        job.camera = Camera {
            width: s.camera.width,
            height: s.camera.height,
            ..self.camera
        };
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let Some(frame) = render_frame(&job, &self.world, &|_, _| {}, &cancel) else {
            return;
        };
        let written = ImageFormat::of(&path, "export")
            .and_then(|format| write_frame(&frame, &path, FrameFiles::plain(format), None));
        if let Err(e) = written.map(drop) {
            self.error = Some(e.to_string());
        }
    }
}
