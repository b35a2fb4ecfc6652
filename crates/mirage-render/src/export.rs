//! A scene's whole world as one binary glTF 2.0 (`.glb`) that Blender and other DCCs open:
//! every triangle (one primitive per material, flat normals, metallic–roughness materials),
//! a square patch of the ground under the camera in the ground's mean colour, the camera as
//! a perspective camera, and the sun as a `KHR_lights_punctual` directional light whose
//! intensity is the sun's direct illuminance at the ground (lux) and whose colour is its
//! chromaticity.
//!
//! glTF is y-up, right-handed, in metres, as mirage's world is, so positions go across as
//! they are; a glTF camera looks down its node's −z with +y up.
//!
//! The JSON is written with `serde_json` and the binary chunk by hand (the `gltf` crate
//! reads glTF, it does not write it); the test reads the file back with `gltf`.
//!
//! # References
//! - The Khronos Group, "glTF 2.0 Specification" (GLB container, §4.4; cameras, §3.10) and
//!   "KHR_lights_punctual".

use crate::files::{FileError, write_atomic};
use crate::spectrum::luminance;
use crate::world::{DEFAULT_GROUND_ALBEDO, Ground, World};
use mirage_core::camera::Camera;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};
use std::path::Path;

/// Half the side of the exported ground patch, m.
pub const GROUND_PATCH_M: f64 = 5_000.0;

/// The glTF of `world` seen by `camera`, as the bytes of a `.glb`.
pub fn glb(world: &World, camera: &Camera) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let mut accessors = Vec::new();
    let mut views = Vec::new();
    let mut primitives = Vec::new();
    // One primitive per material: its triangles' corners with the face normal.
    let mut push = |positions: &[[f32; 3]], normals: &[[f32; 3]], material: usize| {
        let mut view = |data: &[[f32; 3]]| {
            let offset = bin.len();
            for v in data {
                for c in v {
                    bin.extend_from_slice(&c.to_le_bytes());
                }
            }
            views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len() * 12}));
            views.len() - 1
        };
        let (p, n) = (view(positions), view(normals));
        let (lo, hi) = bounds(positions);
        accessors.push(
            json!({"bufferView": p, "componentType": 5126, "count": positions.len(),
            "type": "VEC3", "min": lo, "max": hi}),
        );
        accessors.push(
            json!({"bufferView": n, "componentType": 5126, "count": normals.len(),
            "type": "VEC3"}),
        );
        primitives.push(json!({"attributes": {"POSITION": accessors.len() - 2,
            "NORMAL": accessors.len() - 1}, "material": material}));
    };
    let mesh = &world.mesh;
    let mut materials: Vec<Value> = mesh
        .materials
        .iter()
        .map(|m| {
            let c = m.base_color;
            json!({"pbrMetallicRoughness": {"baseColorFactor": [c[0], c[1], c[2], 1.0],
                "metallicFactor": m.metallic, "roughnessFactor": m.roughness.min(1.0)},
                "doubleSided": true})
        })
        .collect();
    for (k, _) in mesh.materials.iter().enumerate() {
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        for (t, m) in mesh.triangles.iter().zip(&mesh.material_of) {
            if *m as usize != k {
                continue;
            }
            let v = t.map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64));
            let n = (v[1] - v[0])
                .cross(&(v[2] - v[0]))
                .try_normalize(0.0)
                .unwrap_or_else(Vector3::y);
            positions.extend_from_slice(t);
            normals.extend(std::iter::repeat_n([n.x as f32, n.y as f32, n.z as f32], 3));
        }
        if !positions.is_empty() {
            push(&positions, &normals, k);
        }
    }
    if let Some(ground) = world.ground {
        let c = camera.position();
        let r = GROUND_PATCH_M;
        let corner = |dx: f64, dz: f64| [(c.x + dx) as f32, 0.0, (c.z + dz) as f32];
        let (a, b, cc, d) = (corner(-r, -r), corner(r, -r), corner(r, r), corner(-r, r));
        let albedo = ground.mean_albedo();
        let (metallic, roughness) = if ground == Ground::Water {
            (0.0, 0.05)
        } else {
            (0.0, 1.0)
        };
        materials.push(json!({"name": "ground", "pbrMetallicRoughness": {
            "baseColorFactor": [albedo[0], albedo[1], albedo[2], 1.0],
            "metallicFactor": metallic, "roughnessFactor": roughness}, "doubleSided": true}));
        push(
            &[a, d, cc, a, cc, b],
            &[[0.0, 1.0, 0.0]; 6],
            materials.len() - 1,
        );
    } else if materials.is_empty() {
        let g = DEFAULT_GROUND_ALBEDO;
        materials
            .push(json!({"pbrMetallicRoughness": {"baseColorFactor": [g[0], g[1], g[2], 1.0]}}));
    }
    // The camera node: its rotation takes −z to the view and +y to the camera's up.
    let (forward, right, up) = camera.basis();
    // Shepperd's method, exact for any rotation: nalgebra's iterative `from_matrix` starts
    // from the identity and stays there for a half turn (a camera looking up along +z).
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[right, up, -forward]),
    ));
    let q = rotation.coords;
    let p = camera.position();
    // glTF's aspect is the picture's (wide pixels widen it); it has no lens shift.
    let aspect = camera.width as f64 * camera.pixel_aspect / camera.height as f64;
    // The sun: a directional light shines down its node's −z.
    let sun = world.sky.sun;
    let toward = UnitQuaternion::rotation_between(&-Vector3::z(), &-sun).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let s = toward.coords;
    let e = world.light.sun_irradiance;
    let lux = luminance(e);
    let colour = if lux > 0.0 {
        let m = e.iter().copied().fold(0.0f32, f32::max).max(1e-9);
        e.map(|c| c / m)
    } else {
        [1.0; 3]
    };
    let mut nodes = vec![
        json!({"name": "world", "mesh": 0}),
        json!({"name": "camera", "camera": 0, "translation": [p.x, p.y, p.z],
            "rotation": [q.x, q.y, q.z, q.w]}),
    ];
    let mut extensions = json!({});
    let mut used = Vec::new();
    if !world.environment {
        // The air's densities ride on the sun (Blender's importer makes a node's extras its
        // object's custom properties): a DCC's sky of the same densities is the same air.
        let air = world.sky.air;
        nodes.push(json!({"name": "sun", "rotation": [s.x, s.y, s.z, s.w],
            "extensions": {"KHR_lights_punctual": {"light": 0}},
            "extras": {"air_density": air.air, "aerosol_density": air.aerosol,
                "ozone_density": air.ozone}}));
        extensions = json!({"KHR_lights_punctual": {"lights": [{"name": "sun",
            "type": "directional", "color": colour, "intensity": lux}]}});
        used.push("KHR_lights_punctual");
    }
    let scene_nodes: Vec<usize> = (0..nodes.len()).collect();
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": concat!("mirage ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": scene_nodes}],
        "nodes": nodes,
        "meshes": [{"name": "world", "primitives": primitives}],
        "materials": materials,
        "cameras": [{"type": "perspective", "perspective": {
            "yfov": camera.fov_y_deg.to_radians(), "aspectRatio": aspect,
            "znear": 0.05, "zfar": 1.0e7}}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors,
    });
    if !used.is_empty() {
        doc["extensions"] = extensions;
        doc["extensionsUsed"] = json!(used);
    }
    container(&doc.to_string(), bin)
}

/// The GLB container: header, the JSON chunk (padded with spaces) and the binary chunk
/// (padded with zeros), each 4-byte aligned.
fn container(json: &str, mut bin: Vec<u8>) -> Vec<u8> {
    let mut text = json.as_bytes().to_vec();
    text.resize(text.len().div_ceil(4) * 4, b' ');
    bin.resize(bin.len().div_ceil(4) * 4, 0);
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// The componentwise bounds of `points` (glTF requires them on positions).
fn bounds(points: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    points
        .iter()
        .fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
            (
                std::array::from_fn(|k| lo[k].min(p[k])),
                std::array::from_fn(|k| hi[k].max(p[k])),
            )
        })
}

/// Writes [`glb`] to `path` (atomically).
pub fn write_glb(path: &Path, world: &World, camera: &Camera) -> Result<(), FileError> {
    write_atomic(path, &glb(world, camera))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::sky::Sky;

    #[test]
    fn the_export_reads_back_with_its_triangles_camera_and_sun() {
        let mut mesh = Mesh::cuboid([-2.0, 0.0, -2.0], [2.0, 4.0, 2.0], [0.5, 0.2, 0.1]);
        mesh.append(Mesh::cuboid(
            [5.0, 0.0, 0.0],
            [6.0, 1.0, 1.0],
            [0.1, 0.5, 0.2],
        ));
        let world = World::new(mesh, Some(Ground::Plain([0.3; 3])), Sky::new(30.0, 45.0));
        let camera = Camera {
            position: [0.0, 2.0, -20.0],
            look_at: [0.0, 1.0, 0.0],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: 30.0,
            width: 1280,
            height: 720,
            shift: [0.0, 0.0],
            pixel_aspect: 1.0,
        };
        let bytes = glb(&world, &camera);
        let (doc, buffers, _) = gltf::import_slice(&bytes).expect("a valid glb");
        // Every triangle, and the ground patch's two.
        let mut triangles = 0;
        for mesh in doc.meshes() {
            for p in mesh.primitives() {
                let reader = p.reader(|b| Some(&buffers[b.index()]));
                triangles += reader.read_positions().expect("positions").count() / 3;
            }
        }
        assert_eq!(triangles, world.mesh.triangles.len() + 2);
        // The camera: its field of view, and its node looking along the view.
        let cam = doc.cameras().next().expect("a camera");
        let gltf::camera::Projection::Perspective(p) = cam.projection() else {
            panic!("perspective")
        };
        assert!((p.yfov() - 30f32.to_radians()).abs() < 1e-6);
        assert!((p.aspect_ratio().unwrap() - 16.0 / 9.0).abs() < 1e-6);
        // Where a node's rotation turns its −z.
        let minus_z = |node: gltf::Node| {
            let (_, r, _) = node.transform().decomposed();
            let [x, y, z, w] = r.map(|c| c as f64);
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)) * -Vector3::z()
        };
        let node = doc
            .nodes()
            .find(|n| n.camera().is_some())
            .expect("the camera's node");
        assert_eq!(node.transform().decomposed().0, [0.0, 2.0, -20.0]);
        let looks = minus_z(node);
        let want = (Vector3::new(0.0, 1.0, 0.0) - Vector3::new(0.0, 2.0, -20.0)).normalize();
        assert!((looks - want).norm() < 1e-5, "{looks:?}");
        // The sun: a directional light shining from the sun's direction, its illuminance
        // the direct sun's.
        let light = doc
            .lights()
            .and_then(|mut l| l.next())
            .expect("KHR_lights_punctual");
        assert!(matches!(
            light.kind(),
            gltf::khr_lights_punctual::Kind::Directional
        ));
        let lux = luminance(world.light.sun_irradiance) as f32;
        assert!((light.intensity() / lux - 1.0).abs() < 1e-5);
        let sun_node = doc
            .nodes()
            .find(|n| n.light().is_some())
            .expect("the sun's node");
        let sun_index = sun_node.index();
        let shines = minus_z(sun_node);
        assert!((shines + world.sky.sun).norm() < 1e-5, "{shines:?}");
        // The air's densities in its extras (the GLB's JSON chunk, §4.4: its length at byte
        // 12, its text from byte 20).
        let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
        let json: serde_json::Value =
            serde_json::from_slice(&bytes[20..20 + len]).expect("the JSON chunk");
        let extras = &json["nodes"][sun_index]["extras"];
        assert_eq!(extras["aerosol_density"], world.sky.air.aerosol);
        assert_eq!(extras["ozone_density"], world.sky.air.ozone);
        // The camera node for views in every direction, half turns from glTF's −z among
        // them: its −z along the view and its +y the camera's up.
        for look_at in [
            [0.0, 502.0, 866.0],
            [0.0, 2.0, 100.0],
            [0.0, -40.0, 10.0],
            [100.0, 2.0, 0.0],
            [-3.0, 2.5, -100.0],
        ] {
            let camera = Camera {
                position: [0.0, 2.0, 0.0],
                look_at,
                ..camera
            };
            let (doc, _, _) = gltf::import_slice(glb(&world, &camera)).expect("a valid glb");
            let node = doc
                .nodes()
                .find(|n| n.camera().is_some())
                .expect("a camera");
            let (f, _, u) = camera.basis();
            let (_, r, _) = node.transform().decomposed();
            let [x, y, z, w] = r.map(|c| c as f64);
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            assert!((q * -Vector3::z() - f).norm() < 1e-5, "{look_at:?}: {q:?}");
            assert!((q * Vector3::y() - u).norm() < 1e-5, "{look_at:?}: {q:?}");
        }
    }
}
