//! `mirage edit` in a real window: started under Xvfb (with Mesa's software Vulkan driver),
//! screenshotted, and checked to show a drawn editor. `scripts/test.sh` installs Xvfb, xwd,
//! ImageMagick and Mesa.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn screenshot(display: &str, png: &std::path::Path) -> Option<image::RgbImage> {
    let shot = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "xwd -root -silent -display {display} | /usr/bin/convert xwd:- png:{}",
            png.display()
        ))
        .status()
        .ok()?;
    if !shot.success() {
        return None;
    }
    Some(image::open(png).ok()?.to_rgb8())
}

#[test]
fn mirage_edit_opens_a_window_under_xvfb() {
    let display = format!(":{}", 90 + std::process::id() % 400);
    let xvfb = Command::new("Xvfb")
        .args([
            display.as_str(),
            "-screen",
            "0",
            "1400x860x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb runs (scripts/test.sh installs it)");
    let _xvfb = Killed(xvfb);
    std::thread::sleep(Duration::from_millis(800));
    let runtime = tempfile::tempdir().unwrap_or_else(|e| panic!("temp dir: {e}"));
    let editor = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["edit", "builtin:road"])
        .env("DISPLAY", &display)
        .env("XDG_RUNTIME_DIR", runtime.path())
        .env("XDG_CONFIG_HOME", runtime.path())
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut editor = Killed(editor);
    let png = runtime.path().join("shot.png");
    let started = Instant::now();
    let mut colours = 0;
    while started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(1000));
        if let Ok(Some(status)) = editor.0.try_wait() {
            let mut err = String::new();
            if let Some(mut e) = editor.0.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            panic!("mirage edit exited early ({status}): {err}");
        }
        if let Some(img) = screenshot(&display, &png) {
            let distinct: std::collections::HashSet<[u8; 3]> =
                img.pixels().step_by(7).map(|p| p.0).collect();
            colours = distinct.len();
            // The editor's panels, text and the rendered road scene: many colours.
            if colours > 200 {
                return;
            }
        }
    }
    panic!("no editor window appeared within a minute ({colours} distinct colours on screen)");
}
