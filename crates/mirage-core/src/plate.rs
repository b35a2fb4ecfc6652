//! Plates: a photograph as the scene (`[plate]`).
//!
//! The camera that took the photograph is the scene's camera, given as `[camera]` or from
//! the row of the horizon, the camera's height and its field of view. What the light meets is
//! a *proxy* of the photographed world, as a compositor's camera projection builds one: the
//! ground, a backdrop standing where the ground ends (a vertical cylinder of radius
//! `backdrop_m` about the camera's vertical, so it is equally far at every azimuth) and
//! optional cards, vertical rectangles facing the camera at a distance, for the things that
//! stand up from the ground. The renderer textures all of them by projecting the plate back
//! through the camera; here is their geometry, which also places the pairs given in pixels.

use crate::camera::Camera;
use crate::earth::Earth;
use nalgebra::Vector3;
use std::path::PathBuf;

/// A photograph and its proxy.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    /// Resolved against the scene file's folder; for a sequence, the file of `frame`.
    pub image: PathBuf,
    /// An image sequence's name with `#`s for the frame number (`plate.####.exr`, zero-padded
    /// to as many digits), resolved as `image`; `None` for a still.
    pub sequence: Option<PathBuf>,
    /// The frame `image` is (`[plate] frame`, default the sequence's first), which `solve`
    /// and `edit` see; 0 for a still.
    pub frame: i64,
    /// The image's size in pixels (the camera's).
    pub width: u32,
    pub height: u32,
    /// Horizontal distance of the backdrop from the camera's vertical, m.
    pub backdrop_m: f64,
    pub cards: Vec<Card>,
    /// Where the camera came from the horizon row and the camera height (which the editor
    /// changes); `None` where `[camera]` gave it.
    pub horizon: Option<Horizon>,
    /// Where the image is named, `FILE:LINE:COLUMN: `plate.image``, for load errors.
    pub origin: String,
}

impl Plate {
    /// The image of frame `frame`: the sequence's file for it, or the still.
    pub fn image_at(&self, frame: i64) -> PathBuf {
        match &self.sequence {
            Some(pattern) => frame_file(pattern, frame),
            None => self.image.clone(),
        }
    }
}

/// The run of `#`s in a file name (its start and length), which stands for a frame number.
fn hashes(name: &str) -> Option<(usize, usize)> {
    let start = name.find('#')?;
    let len = name[start..].chars().take_while(|&c| c == '#').count();
    Some((start, len))
}

/// Whether `path`'s file name has a run of `#`s: an image sequence.
pub fn is_sequence(path: &std::path::Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .and_then(hashes)
        .is_some()
}

/// The file of frame `frame` in the sequence `pattern`: its `#`s replaced by the number
/// zero-padded to as many digits (more where it needs more; a minus sign before it).
pub fn frame_file(pattern: &std::path::Path, frame: i64) -> PathBuf {
    let name = pattern.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let Some((start, len)) = hashes(name) else {
        return pattern.to_path_buf();
    };
    let number = if frame < 0 {
        format!("-{:0len$}", -frame)
    } else {
        format!("{frame:0len$}")
    };
    pattern.with_file_name(format!(
        "{}{number}{}",
        &name[..start],
        &name[start + len..]
    ))
}

/// The frames of sequence `pattern` found on disk, in order: the files in its folder whose
/// names are its prefix, a number of at least as many digits, and its suffix.
pub fn sequence_frames(pattern: &std::path::Path) -> Vec<i64> {
    let name = pattern.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let Some((start, len)) = hashes(name) else {
        return Vec::new();
    };
    let (prefix, suffix) = (&name[..start], &name[start + len..]);
    let dir = match pattern.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut frames: Vec<i64> = entries
        .filter_map(|e| {
            let n = e.ok()?.file_name().into_string().ok()?;
            let digits = n.strip_prefix(prefix)?.strip_suffix(suffix)?;
            let d = digits.strip_prefix('-').unwrap_or(digits);
            if d.len() < len || !d.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            digits.parse().ok()
        })
        .collect();
    frames.sort_unstable();
    frames
}

/// A camera given by where the horizon is in the photograph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Horizon {
    /// The image row (from the top, pixel corners; may be fractional) where the horizon is.
    pub horizon_px: f64,
    /// The camera's height above the ground, m.
    pub camera_height_m: f64,
    /// The vertical field of view, degrees.
    pub fov_y_deg: f64,
}

/// A vertical card standing in for an object: the plate's pixel rectangle projected onto a
/// plane facing the camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Card {
    pub name: Option<String>,
    /// `[left, top, right, bottom]`, pixels.
    pub rect_px: [f64; 4],
    /// Distance from the camera along the card's normal (the horizontal through the
    /// rectangle's centre), m; `None`: where the middle of the rectangle's bottom edge meets
    /// the ground, so that the card stands on it.
    pub distance_m: Option<f64>,
}

/// What a line of sight through the plate meets first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProxySurface {
    Ground,
    Backdrop,
    /// The card of this index.
    Card(usize),
}

/// The default backdrop distance over a plane, m: far enough for a road's mirage to form
/// in front of it, near enough that hills behind it still shift with the rays.
pub const DEFAULT_BACKDROP_M: f64 = 1000.0;

impl Horizon {
    /// The camera at `(0, camera_height_m, 0)` looking along `+z`, pitched so that the
    /// straight line of sight to the horizon (level over a plane, dipped by
    /// [`Earth::dip`] over a sphere) passes through the centre of row `horizon_px`.
    pub fn camera(&self, width: u32, height: u32, earth: &Earth) -> Camera {
        let mut camera = Camera {
            position: [0.0, self.camera_height_m, 0.0],
            look_at: [0.0, self.camera_height_m, 1.0],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: self.fov_y_deg,
            width,
            height,
            shift: [0.0, 0.0],
            pixel_aspect: 1.0,
        };
        // Row py of the centre column looks at elevation pitch − atan((py − cy)/f).
        let below_centre = (self.horizon_px - 0.5 * height as f64) / camera.focal_px();
        let pitch = below_centre.atan() - earth.dip(self.camera_height_m);
        camera.look_at = [
            0.0,
            self.camera_height_m + 1000.0 * pitch.sin(),
            1000.0 * pitch.cos(),
        ];
        camera
    }
}

impl Card {
    /// The card's unit horizontal normal: the azimuth of its rectangle's centre.
    fn normal(&self, camera: &Camera) -> Option<Vector3<f64>> {
        let [l, t, r, b] = self.rect_px;
        let centre = camera.direction(0.5 * (l + r), 0.5 * (t + b));
        Vector3::new(centre.x, 0.0, centre.z).try_normalize(1e-9)
    }

    /// The card's distance along its normal: given, or where the middle of its bottom edge's
    /// line of sight meets the ground (so that the card's plane passes through that point);
    /// `None` where that line never does.
    pub fn distance(&self, camera: &Camera, earth: &Earth) -> Option<f64> {
        if let Some(d) = self.distance_m {
            return Some(d);
        }
        let [l, _, r, b] = self.rect_px;
        let dir = camera.direction(0.5 * (l + r), b);
        let hit = earth.ray_to_ground(&camera.position(), &dir)?;
        Some((dir * hit).dot(&self.normal(camera)?))
    }

    /// Where the unit line of sight `dir` meets the card's plane, whether or not inside its
    /// rectangle: the distance along it.
    fn hit(&self, camera: &Camera, earth: &Earth, dir: &Vector3<f64>) -> Option<f64> {
        let along = dir.dot(&self.normal(camera)?);
        if along <= 1e-9 {
            return None;
        }
        Some(self.distance(camera, earth)? / along)
    }

    /// The card's corners in the world: the rectangle's corners projected onto its plane,
    /// top-left, top-right, bottom-right, bottom-left; the bottom edge lowered by `extend_m`
    /// (the renderer sinks cards into the ground so that no gap shows under them).
    pub fn corners(
        &self,
        camera: &Camera,
        earth: &Earth,
        extend_m: f64,
    ) -> Option<[Vector3<f64>; 4]> {
        let [l, t, r, b] = self.rect_px;
        let o = camera.position();
        let at = |x: f64, y: f64| {
            let dir = camera.direction(x, y);
            Some(o + dir * self.hit(camera, earth, &dir)?)
        };
        let down = Vector3::new(0.0, extend_m, 0.0);
        Some([at(l, t)?, at(r, t)?, at(r, b)? - down, at(l, b)? - down])
    }
}

impl Plate {
    /// The first proxy surface on the straight line of sight through image point `px` of
    /// `camera`, and the point there.
    pub fn place(
        &self,
        camera: &Camera,
        earth: &Earth,
        ground: bool,
        px: [f64; 2],
    ) -> Option<(Vector3<f64>, ProxySurface)> {
        let o = camera.position();
        let dir = camera.direction(px[0], px[1]);
        let mut best: Option<(f64, ProxySurface)> = None;
        let mut offer = |t: f64, what: ProxySurface| {
            if t > 0.0 && best.is_none_or(|(b, _)| t < b) {
                best = Some((t, what));
            }
        };
        for (i, card) in self.cards.iter().enumerate() {
            let [l, t, r, b] = card.rect_px;
            if (l..=r).contains(&px[0])
                && (t..=b).contains(&px[1])
                && let Some(d) = card.hit(camera, earth, &dir)
            {
                offer(d, ProxySurface::Card(i));
            }
        }
        if ground && let Some(t) = earth.ray_to_ground(&o, &dir) {
            offer(t, ProxySurface::Ground);
        }
        let horizontal = dir.xz().norm();
        if horizontal > 1e-9 {
            offer(self.backdrop_m / horizontal, ProxySurface::Backdrop);
        }
        best.map(|(t, what)| (o + dir * t, what))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::EARTH_RADIUS_M;

    fn plate(cards: Vec<Card>) -> Plate {
        Plate {
            image: PathBuf::from("p.png"),
            sequence: None,
            frame: 0,
            width: 640,
            height: 360,
            backdrop_m: 800.0,
            cards,
            horizon: None,
            origin: String::new(),
        }
    }

    #[test]
    fn sequence_frames_are_numbered_as_their_hashes() {
        let p = std::path::Path::new("shots/plate.####.exr");
        assert_eq!(frame_file(p, 7), PathBuf::from("shots/plate.0007.exr"));
        assert_eq!(frame_file(p, 12345), PathBuf::from("shots/plate.12345.exr"));
        assert_eq!(frame_file(p, -3), PathBuf::from("shots/plate.-0003.exr"));
        assert!(is_sequence(p) && !is_sequence(std::path::Path::new("#dir/plate.exr")));
        let dir = tempfile::tempdir().unwrap();
        for n in [
            "p.0003.png",
            "p.0001.png",
            "p.01.png",
            "p.0002.jpg",
            "q.0004.png",
            "p.00x5.png",
        ] {
            std::fs::write(dir.path().join(n), b"").unwrap();
        }
        assert_eq!(sequence_frames(&dir.path().join("p.####.png")), vec![1, 3]);
    }

    #[test]
    fn the_horizon_row_looks_level_over_a_plane_and_dipped_over_a_sphere() {
        let h = Horizon {
            horizon_px: 150.0,
            camera_height_m: 1.6,
            fov_y_deg: 20.0,
        };
        let flat = h.camera(640, 360, &Earth::Flat);
        assert!(flat.direction(320.0, 150.0).y.abs() < 1e-12);
        assert!(flat.direction(320.0, 151.0).y < 0.0);
        let sphere = Earth::Sphere {
            radius_m: EARTH_RADIUS_M,
        };
        let cam = h.camera(640, 360, &sphere);
        let e = cam.direction(320.0, 150.0).y.asin();
        let dip = (EARTH_RADIUS_M / (EARTH_RADIUS_M + 1.6)).acos();
        assert!((e + dip).abs() < 1e-12 && dip > 7e-4);
        // That line of sight grazes the sphere.
        let d = cam.direction(320.0, 150.0);
        let t = sphere.ray_to_ground(
            &cam.position(),
            &(d - Vector3::new(0.0, 1e-9, 0.0)).normalize(),
        );
        assert!(t.is_some_and(|t| (t - (2.0 * EARTH_RADIUS_M * 1.6).sqrt()).abs() < 60.0));
    }

    #[test]
    fn pixels_land_on_the_ground_the_backdrop_or_a_card_as_the_camera_sees_them() {
        let h = Horizon {
            horizon_px: 180.0,
            camera_height_m: 2.0,
            fov_y_deg: 10.0,
        };
        let cam = h.camera(640, 360, &Earth::Flat);
        let p = plate(vec![Card {
            name: None,
            rect_px: [400.0, 150.0, 450.0, 190.0],
            distance_m: None,
        }]);
        // A row below the horizon: the ground at h / tan(angle below it).
        let angle = (20.5 / cam.focal_px()).atan();
        let (x, what) = p.place(&cam, &Earth::Flat, true, [100.0, 200.5]).unwrap();
        assert_eq!(what, ProxySurface::Ground);
        assert!(x.y.abs() < 1e-9);
        let forward = 2.0 / angle.tan();
        assert!(
            (x.z - forward).abs() < 1e-6 * forward,
            "{} vs {forward}",
            x.z
        );
        // Above the horizon: the backdrop.
        let (x, what) = p.place(&cam, &Earth::Flat, true, [100.0, 100.0]).unwrap();
        assert_eq!(what, ProxySurface::Backdrop);
        assert!((x.xz().norm() - 800.0).abs() < 1e-9);
        // The card stands on the ground where its bottom edge's sight meets it.
        let d = p.cards[0].distance(&cam, &Earth::Flat).unwrap();
        assert!((d - 2.0 / (10.5 / cam.focal_px()).atan().tan()).abs() < 0.05 * d);
        let (x, what) = p.place(&cam, &Earth::Flat, true, [425.0, 170.0]).unwrap();
        assert_eq!(what, ProxySurface::Card(0));
        let [px, py] = cam.project(&x).unwrap();
        assert!((px - 425.0).abs() < 1e-9 && (py - 170.0).abs() < 1e-9);
        let (foot, _) = p.place(&cam, &Earth::Flat, true, [425.0, 190.0]).unwrap();
        assert!(
            foot.y.abs() < 1e-9,
            "the bottom edge stands on the ground: {foot:?}"
        );
        let corners = p.cards[0].corners(&cam, &Earth::Flat, 0.0).unwrap();
        let [qx, qy] = cam.project(&corners[0]).unwrap();
        assert!((qx - 400.0).abs() < 1e-9 && (qy - 150.0).abs() < 1e-9);
    }
}
