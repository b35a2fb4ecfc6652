//! Camera tracks from other tools, one pose per frame: Nuke's `.chan` files and glTF camera
//! nodes (with their animation).
//!
//! Both tools use mirage's axes (right-handed, `+y` up) and a camera that looks down its own
//! `−z` with `+y` up, so a pose is the camera's rotation applied to those two axes. glTF is
//! read with the `gltf` crate (the renderer's mesh loader uses it too); the `.chan` format is
//! a few columns of numbers, parsed here.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use std::path::Path;

/// Where a camera is and how it is turned at one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub frame: i64,
    pub position: [f64; 3],
    /// The unit view direction.
    pub forward: [f64; 3],
    /// The unit up of the image.
    pub up: [f64; 3],
    /// The vertical field of view, degrees, where the track gives one.
    pub fov_y_deg: Option<f64>,
}

impl Pose {
    /// The pose of a camera turned by `r` (camera to world) at `position`.
    fn of(frame: i64, position: Vector3<f64>, r: &Matrix3<f64>, fov_y_deg: Option<f64>) -> Pose {
        Pose {
            frame,
            position: position.into(),
            forward: (r * -Vector3::z()).normalize().into(),
            up: (r * Vector3::y()).normalize().into(),
            fov_y_deg,
        }
    }
}

/// A problem in a track file: its line (1-based; 0 for the file as a whole) and what is
/// wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackError {
    pub line: usize,
    pub message: String,
}

fn fail(line: usize, message: impl Into<String>) -> TrackError {
    TrackError {
        line,
        message: message.into(),
    }
}

/// The order Euler rotations are applied in: `Zxy` turns about `z` first, then `x`, then `y`,
/// each about the fixed axes (the matrix `R_y · R_x · R_z`), as Nuke's `ZXY` (its default)
/// and Blender's `ZXY` do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RotationOrder {
    Xyz,
    Xzy,
    Yxz,
    Yzx,
    #[default]
    Zxy,
    Zyx,
}

impl RotationOrder {
    /// Every order with its name in scene files.
    pub const ALL: [(RotationOrder, &'static str); 6] = [
        (RotationOrder::Xyz, "XYZ"),
        (RotationOrder::Xzy, "XZY"),
        (RotationOrder::Yxz, "YXZ"),
        (RotationOrder::Yzx, "YZX"),
        (RotationOrder::Zxy, "ZXY"),
        (RotationOrder::Zyx, "ZYX"),
    ];

    /// The rotation of Euler angles `deg` (about x, y, z) in this order.
    pub fn matrix(self, deg: [f64; 3]) -> Matrix3<f64> {
        let axis = |i: usize| {
            let a = deg[i].to_radians();
            let unit = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][i];
            Rotation3::from_axis_angle(&unit, a).into_inner()
        };
        let [first, second, third] = match self {
            RotationOrder::Xyz => [0, 1, 2],
            RotationOrder::Xzy => [0, 2, 1],
            RotationOrder::Yxz => [1, 0, 2],
            RotationOrder::Yzx => [1, 2, 0],
            RotationOrder::Zxy => [2, 0, 1],
            RotationOrder::Zyx => [2, 1, 0],
        };
        axis(third) * axis(second) * axis(first)
    }
}

/// A Nuke `.chan` file: one line per frame, `frame tx ty tz rx ry rz [vertical_fov]`
/// (metres, degrees), frames increasing; blank lines and `#` comments are skipped.
pub fn read_chan(text: &str, order: RotationOrder) -> Result<Vec<Pose>, TrackError> {
    let mut poses: Vec<Pose> = Vec::new();
    let mut columns = None;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let values = line
            .split_whitespace()
            .map(|w| match w.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(fail(n, format!("`{w}` is not a finite number"))),
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if !(values.len() == 7 || values.len() == 8) {
            return Err(fail(
                n,
                format!(
                    "has {} columns; a .chan line is `frame tx ty tz rx ry rz [vertical_fov]`",
                    values.len()
                ),
            ));
        }
        if *columns.get_or_insert(values.len()) != values.len() {
            return Err(fail(
                n,
                "has a different number of columns than the first line",
            ));
        }
        let frame = values[0];
        if frame.fract() != 0.0 || frame.abs() > 1e9 {
            return Err(fail(n, format!("frame {frame} is not a whole number")));
        }
        let frame = frame as i64;
        if let Some(prev) = poses.last()
            && frame <= prev.frame
        {
            return Err(fail(
                n,
                format!("frames must increase; {frame} follows {}", prev.frame),
            ));
        }
        let fov = values.get(7).copied();
        if let Some(f) = fov
            && !(f > 0.0 && f < 180.0)
        {
            return Err(fail(
                n,
                format!("vertical_fov {f} is outside (0, 180) degrees"),
            ));
        }
        let r = order.matrix([values[4], values[5], values[6]]);
        poses.push(Pose::of(
            frame,
            Vector3::new(values[1], values[2], values[3]),
            &r,
            fov,
        ));
    }
    if poses.is_empty() {
        return Err(fail(0, "has no frames"));
    }
    Ok(poses)
}

/// A node's translation, rotation and scale.
#[derive(Clone, Copy, Debug)]
struct Trs {
    t: Vector3<f64>,
    r: UnitQuaternion<f64>,
    s: Vector3<f64>,
}

impl Trs {
    fn matrix(&self) -> nalgebra::Matrix4<f64> {
        nalgebra::Matrix4::new_translation(&self.t)
            * self.r.to_homogeneous()
            * nalgebra::Matrix4::new_nonuniform_scaling(&self.s)
    }
}

/// One animated property of a node, as keyframe times (s) and values (3 or 4 numbers; for
/// cubic splines in-tangent, value, out-tangent per key).
struct Channel {
    node: usize,
    property: gltf::animation::Property,
    interpolation: gltf::animation::Interpolation,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl Channel {
    /// The property's value at `t` seconds, held before the first key and after the last.
    fn sample(&self, t: f64) -> Vec<f64> {
        use gltf::animation::Interpolation;
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value = |k: usize| self.values[if cubic { 3 * k + 1 } else { k }].clone();
        let last = self.times.len() - 1;
        if t <= self.times[0] {
            return value(0);
        }
        if t >= self.times[last] {
            return value(last);
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let u = (t - t0) / dt;
        let rotation = self.property == gltf::animation::Property::Rotation;
        let out = match self.interpolation {
            Interpolation::Step => value(k),
            Interpolation::Linear if rotation => {
                let q = |v: Vec<f64>| {
                    UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[0], v[1], v[2]))
                };
                let q = q(value(k)).slerp(&q(value(k + 1)), u);
                vec![q.i, q.j, q.k, q.w]
            }
            Interpolation::Linear => {
                let (a, b) = (value(k), value(k + 1));
                a.iter().zip(&b).map(|(a, b)| a + u * (b - a)).collect()
            }
            Interpolation::CubicSpline => {
                // glTF's Hermite spline: p(u) = h00 v_k + h10 Δt b_k + h01 v_k+1 + h11 Δt a_k+1.
                let (u2, u3) = (u * u, u * u * u);
                let h = [
                    2.0 * u3 - 3.0 * u2 + 1.0,
                    u3 - 2.0 * u2 + u,
                    -2.0 * u3 + 3.0 * u2,
                    u3 - u2,
                ];
                let (v0, b0) = (&self.values[3 * k + 1], &self.values[3 * k + 2]);
                let (v1, a1) = (&self.values[3 * k + 4], &self.values[3 * k + 3]);
                (0..v0.len())
                    .map(|i| h[0] * v0[i] + h[1] * dt * b0[i] + h[2] * v1[i] + h[3] * dt * a1[i])
                    .collect()
            }
        };
        if rotation {
            let q =
                UnitQuaternion::from_quaternion(Quaternion::new(out[3], out[0], out[1], out[2]));
            return vec![q.i, q.j, q.k, q.w];
        }
        out
    }
}

/// The poses of the glTF camera node called `node` in the file at `path`: one per frame
/// over its animation (frame `f` at `f / fps` seconds; the animation of the node and of
/// every node above it counts), or one pose at frame 0 when nothing above it moves. The
/// field of view is the camera's `yfov`.
pub fn gltf_camera(path: &Path, node: &str, fps: f64) -> Result<Vec<Pose>, TrackError> {
    let file = gltf::Gltf::open(path).map_err(|e| fail(0, format!("cannot read glTF: {e}")))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(&file.document, Some(base), file.blob.clone())
        .map_err(|e| fail(0, format!("cannot read its buffers: {e}")))?;
    let doc = &file.document;
    let cameras: Vec<String> = doc
        .nodes()
        .filter(|n| n.camera().is_some())
        .map(|n| format!("`{}`", n.name().unwrap_or("")))
        .collect();
    let target = doc
        .nodes()
        .find(|n| n.name() == Some(node) && n.camera().is_some())
        .ok_or_else(|| {
            fail(
                0,
                format!(
                    "has no camera node called `{node}`; its camera nodes: {}",
                    if cameras.is_empty() {
                        "none".to_string()
                    } else {
                        cameras.join(", ")
                    }
                ),
            )
        })?;
    let camera = target.camera().ok_or_else(|| fail(0, "has no camera"))?;
    let fov = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => f64::from(p.yfov()).to_degrees(),
        _ => {
            return Err(fail(
                0,
                format!("camera `{node}` is not a perspective camera"),
            ));
        }
    };
    let mut parent = vec![None; doc.nodes().len()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let mut chain = vec![target.index()];
    while let Some(p) = parent[*chain.last().unwrap_or(&0)] {
        chain.push(p);
    }
    let rest: Vec<Trs> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            Trs {
                t: Vector3::from(t.map(f64::from)),
                r: UnitQuaternion::from_quaternion(Quaternion::new(
                    r[3].into(),
                    r[0].into(),
                    r[1].into(),
                    r[2].into(),
                )),
                s: Vector3::from(s.map(f64::from)),
            }
        })
        .collect();
    let mut channels = Vec::new();
    for animation in doc.animations() {
        for ch in animation.channels() {
            let n = ch.target().node().index();
            if !chain.contains(&n) {
                continue;
            }
            let reader = ch.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
            use gltf::animation::util::ReadOutputs;
            let times: Vec<f64> = reader
                .read_inputs()
                .ok_or_else(|| fail(0, "an animation channel has no key times"))?
                .map(f64::from)
                .collect();
            let values: Vec<Vec<f64>> = match reader.read_outputs() {
                Some(ReadOutputs::Translations(v)) => v.map(|x| x.map(f64::from).into()).collect(),
                Some(ReadOutputs::Scales(v)) => v.map(|x| x.map(f64::from).into()).collect(),
                Some(ReadOutputs::Rotations(v)) => {
                    v.into_f32().map(|x| x.map(f64::from).into()).collect()
                }
                _ => continue,
            };
            let interpolation = ch.sampler().interpolation();
            let per_key = if interpolation == gltf::animation::Interpolation::CubicSpline {
                3
            } else {
                1
            };
            if times.is_empty() || values.len() != per_key * times.len() {
                return Err(fail(
                    0,
                    format!(
                        "an animation channel of node {n} has {} key times but {} values",
                        times.len(),
                        values.len()
                    ),
                ));
            }
            if times.windows(2).any(|w| w[1] <= w[0]) || times.iter().any(|t| !t.is_finite()) {
                return Err(fail(
                    0,
                    format!("an animation channel of node {n} has key times that do not increase"),
                ));
            }
            channels.push(Channel {
                node: n,
                property: ch.target().property(),
                interpolation,
                times,
                values,
            });
        }
    }
    let pose_at = |frame: i64| {
        let t = frame as f64 / fps;
        let mut world = nalgebra::Matrix4::identity();
        for &n in chain.iter().rev() {
            let mut trs = rest[n];
            for c in channels.iter().filter(|c| c.node == n) {
                let v = c.sample(t);
                use gltf::animation::Property;
                match c.property {
                    Property::Translation => trs.t = Vector3::new(v[0], v[1], v[2]),
                    Property::Scale => trs.s = Vector3::new(v[0], v[1], v[2]),
                    Property::Rotation => {
                        trs.r =
                            UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[0], v[1], v[2]))
                    }
                    Property::MorphTargetWeights => {}
                }
            }
            world *= trs.matrix();
        }
        let r: Matrix3<f64> = world.fixed_view::<3, 3>(0, 0).into();
        let position = world.fixed_view::<3, 1>(0, 3).into_owned();
        Pose::of(frame, position, &r, Some(fov))
    };
    if channels.is_empty() {
        return Ok(vec![pose_at(0)]);
    }
    let lo = channels
        .iter()
        .map(|c| c.times[0])
        .fold(f64::INFINITY, f64::min);
    let hi = channels
        .iter()
        .map(|c| c.times[c.times.len() - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let (first, last) = ((lo * fps).round() as i64, (hi * fps).round() as i64);
    Ok((first..=last).map(pose_at).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
    }

    /// Poses worked by hand: with no rotation the camera looks down `−z`; a pan of ry = 90°
    /// turns `−z` to `−x`; a tilt of rx = 90° looks straight up with `+z` as the image's up;
    /// in ZXY a roll applied first keeps the view direction of the pan and tilt that follow.
    #[test]
    fn chan_poses_are_the_hand_computed_ones() {
        let text = "# a track\n1 0 1.5 0 0 0 0 30\n\n2 1 2 3 0 90 0 31\n3 0 0 0 90 0 0 32\n4 0 0 0 0 90 90 33\n";
        let p = read_chan(text, RotationOrder::Zxy).unwrap();
        assert_eq!(p.len(), 4);
        assert_eq!((p[0].frame, p[0].fov_y_deg), (1, Some(30.0)));
        assert!(close(p[0].position, [0.0, 1.5, 0.0]));
        assert!(close(p[0].forward, [0.0, 0.0, -1.0]) && close(p[0].up, [0.0, 1.0, 0.0]));
        assert!(close(p[1].position, [1.0, 2.0, 3.0]));
        assert!(close(p[1].forward, [-1.0, 0.0, 0.0]) && close(p[1].up, [0.0, 1.0, 0.0]));
        assert!(close(p[2].forward, [0.0, 1.0, 0.0]) && close(p[2].up, [0.0, 0.0, 1.0]));
        // Roll 90° about z first turns up to −x, which the pan then turns to +z; the view
        // direction is the pan's.
        assert!(close(p[3].forward, [-1.0, 0.0, 0.0]) && close(p[3].up, [0.0, 0.0, 1.0]));
        // The same angles in XYZ: pan after roll differs (z applied last turns the panned
        // view direction −x into −y).
        let q = read_chan("4 0 0 0 0 90 90", RotationOrder::Xyz).unwrap();
        assert!(close(q[0].forward, [0.0, -1.0, 0.0]));
    }

    #[test]
    fn bad_chan_lines_are_named() {
        let order = RotationOrder::Zxy;
        let e = read_chan("1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n", order).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("increase"), "{}", e.message);
        let e = read_chan("1 0 0 0 0 0\n", order).unwrap_err();
        assert!(e.line == 1 && e.message.contains("6 columns"), "{e:?}");
        let e = read_chan("1 0 0 0 0 0 0\n2 0 nan 0 0 0 0\n", order).unwrap_err();
        assert!(e.line == 2 && e.message.contains("`nan`"), "{e:?}");
        let e = read_chan("1 0 0 0 0 0 0 30\n2 0 0 0 0 0 0\n", order).unwrap_err();
        assert!(e.line == 2 && e.message.contains("columns"), "{e:?}");
        assert_eq!(read_chan("# nothing\n", order).unwrap_err().line, 0);
        assert!(
            read_chan("1.5 0 0 0 0 0 0", order)
                .unwrap_err()
                .message
                .contains("whole")
        );
    }

    /// A camera node under a parent 10 m up turned 90° about `y`, its own translation keyed
    /// linearly from 0 to (0, 0, −24) over one second: at 24 fps frame 12 is half-way, local
    /// (0, 0, −12), which the parent turns to (−12, 0, 0) and lifts to (−12, 10, 0); the view
    /// (local −z) is the world's −x.
    #[test]
    fn an_animated_gltf_camera_gives_one_pose_per_frame() {
        let dir = tempfile::tempdir().unwrap();
        let mut bin = Vec::new();
        for v in [0.0f32, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -24.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(dir.path().join("anim.bin"), &bin).unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let gltf = format!(
            r#"{{"asset": {{"version": "2.0"}},
            "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": [
                {{"name": "rig", "translation": [0, 10, 0], "rotation": [0, {s}, 0, {s}], "children": [1]}},
                {{"name": "shot cam", "camera": 0}}],
            "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.5, "znear": 0.1}}}}],
            "buffers": [{{"uri": "anim.bin", "byteLength": 32}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 8}},
                            {{"buffer": 0, "byteOffset": 8, "byteLength": 24}}],
            "accessors": [
                {{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}},
                {{"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"}}],
            "animations": [{{"samplers": [{{"input": 0, "output": 1, "interpolation": "LINEAR"}}],
                            "channels": [{{"sampler": 0, "target": {{"node": 1, "path": "translation"}}}}]}}]}}"#
        );
        let path = dir.path().join("shot.gltf");
        std::fs::write(&path, gltf).unwrap();
        let poses = gltf_camera(&path, "shot cam", 24.0).unwrap();
        assert_eq!(poses.len(), 25);
        assert_eq!((poses[0].frame, poses[24].frame), (0, 24));
        let p = poses[12];
        assert!(close(p.position, [-12.0, 10.0, 0.0]), "{:?}", p.position);
        assert!(close(p.forward, [-1.0, 0.0, 0.0]) && close(p.up, [0.0, 1.0, 0.0]));
        assert!((p.fov_y_deg.unwrap() - 0.5f64.to_degrees()).abs() < 1e-9);
        let e = gltf_camera(&path, "rig", 24.0).unwrap_err();
        assert!(e.message.contains("`shot cam`"), "{}", e.message);
    }
}
