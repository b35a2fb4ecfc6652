//! Triangle meshes with base colours and textures, from glTF 2.0 (`gltf`) and Wavefront OBJ
//! (`tobj`), or generated in code for the built-in scenes.

use crate::view::srgb_to_linear;
use mirage_core::scene::MeshRef;
use std::path::Path;

/// Linear-RGB texture, sampled bilinearly with wrapping.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<[f32; 3]>,
}

impl Texture {
    /// Bilinear sample at `uv` (origin top-left, as glTF and OBJ-after-flip use).
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 3] {
        let x = uv[0].rem_euclid(1.0) * self.width as f32 - 0.5;
        let y = uv[1].rem_euclid(1.0) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |i: f32, j: f32| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).rem_euclid(self.height as i64) as usize;
            self.texels[j * self.width + i]
        };
        let (a, b, c, d) = (
            at(x0, y0),
            at(x0 + 1.0, y0),
            at(x0, y0 + 1.0),
            at(x0 + 1.0, y0 + 1.0),
        );
        [0, 1, 2].map(|k| {
            (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
        })
    }

    fn from_rgb8(width: usize, height: usize, bytes: &[u8], channels: usize) -> Texture {
        Texture::decoded(width, height, bytes, channels, srgb_to_linear)
    }

    /// A texture of data, not colour (a normal map): bytes scaled to `[0, 1]`, no sRGB curve.
    fn from_data8(width: usize, height: usize, bytes: &[u8], channels: usize) -> Texture {
        Texture::decoded(width, height, bytes, channels, |v| v as f32 / 255.0)
    }

    fn decoded(
        width: usize,
        height: usize,
        bytes: &[u8],
        channels: usize,
        value: fn(u8) -> f32,
    ) -> Texture {
        let texels = bytes
            .chunks(channels)
            .map(|p| [0, 1, 2].map(|k| value(p[k.min(channels - 1)])))
            .collect();
        Texture {
            width,
            height,
            texels,
        }
    }
}

/// A surface's look: linear base colour, times the texture where there is one, and glTF's
/// metallic–roughness parameters. A `roughness` of 1 (the generated meshes', OBJ's) is
/// matte: diffuse only; below it the surface has a GGX highlight of the sun and reflects
/// the sky ([`crate::world::World::surface_color`], with [`crate::materials::ggx`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub base_color: [f32; 3],
    pub texture: Option<Texture>,
    pub metallic: f32,
    pub roughness: f32,
    /// A tangent-space normal map (linear RGB = 0.5·(n + 1)), where the material has one.
    pub normal_map: Option<Texture>,
}

impl Material {
    pub fn color(rgb: [f32; 3]) -> Material {
        Material {
            base_color: rgb,
            texture: None,
            metallic: 0.0,
            roughness: 1.0,
            normal_map: None,
        }
    }
}

/// Triangles in world space, each with a material and optional texture coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub triangles: Vec<[[f32; 3]; 3]>,
    pub uvs: Vec<Option<[[f32; 2]; 3]>>,
    pub material_of: Vec<u32>,
    pub materials: Vec<Material>,
}

/// A file the scene names — a mesh or an environment map — that could not be used.
#[derive(Debug, thiserror::Error)]
#[error("{origin}: {}: {message}", path.display())]
pub struct MeshError {
    pub origin: String,
    pub path: std::path::PathBuf,
    pub message: String,
}

/// Why a mesh file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file cannot be opened: its absolute path (relative paths are resolved against the
    /// scene file's folder) and the system's reason.
    #[error("cannot open {}: {reason}", resolved.display())]
    Open {
        resolved: std::path::PathBuf,
        reason: std::io::Error,
    },
    #[error("unsupported mesh format; use .gltf, .glb or .obj")]
    Format,
    /// A `.glb` without the binary glTF header, or a `.gltf` that is not JSON.
    #[error("not a glTF 2.0 {0}")]
    NotGltf(&'static str),
    /// A glTF file that is one but does not decode.
    #[error("glTF 2.0: {0}")]
    Gltf(String),
    /// A line of an OBJ file that is not what its keyword needs.
    #[error("line {line}: {message}")]
    ObjLine { line: usize, message: String },
    #[error("OBJ: {0}")]
    Obj(String),
    #[error("the file holds no triangles")]
    Empty,
    #[error("a vertex is not finite")]
    NotFinite,
}

impl Mesh {
    /// Appends `other`, keeping its materials.
    pub fn append(&mut self, other: Mesh) {
        let offset = self.materials.len() as u32;
        self.triangles.extend(other.triangles);
        self.uvs.extend(other.uvs);
        self.material_of
            .extend(other.material_of.iter().map(|m| m + offset));
        self.materials.extend(other.materials);
    }

    /// An axis-aligned box `[min, max]` of one colour (all six faces).
    pub fn cuboid(min: [f32; 3], max: [f32; 3], rgb: [f32; 3]) -> Mesh {
        let c = |i: usize| {
            [
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            ]
        };
        let quads = [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ];
        let mut m = Mesh {
            materials: vec![Material::color(rgb)],
            ..Mesh::default()
        };
        for q in quads {
            m.push([c(q[0]), c(q[1]), c(q[2])], 0);
            m.push([c(q[0]), c(q[2]), c(q[3])], 0);
        }
        m
    }

    /// A mound of one colour on the ground (a distant hill; open below): a cone of `radius`
    /// around `center` (x, z) and `height`, 96 facets around (fine enough that they do not
    /// read as stripes of light and shade) in 6 rings up its side (so no triangle is a sliver
    /// kilometres long, whose box would hold the whole plain in the BVH).
    pub fn mound(center: [f32; 2], radius: f32, height: f32, rgb: [f32; 3]) -> Mesh {
        let mut m = Mesh {
            materials: vec![Material::color(rgb)],
            ..Mesh::default()
        };
        let (sides, rings) = (96, 6);
        let at = |k: usize, ring: usize| {
            let t = k as f32 / sides as f32 * std::f32::consts::TAU;
            let f = ring as f32 / rings as f32;
            let r = radius * (1.0 - f);
            [center[0] + r * t.cos(), height * f, center[1] + r * t.sin()]
        };
        for ring in 0..rings {
            for k in 0..sides {
                m.push([at(k, ring), at(k + 1, ring), at(k + 1, ring + 1)], 0);
                if ring + 1 < rings {
                    m.push([at(k, ring), at(k + 1, ring + 1), at(k, ring + 1)], 0);
                }
            }
        }
        m
    }

    /// A triangle with material `material`, no texture coordinates.
    pub fn push(&mut self, tri: [[f32; 3]; 3], material: u32) {
        self.triangles.push(tri);
        self.uvs.push(None);
        self.material_of.push(material);
    }

    /// Scales, then turns about `y`, then translates.
    pub fn transformed(mut self, r: &MeshRef) -> Mesh {
        let (s, c) = (
            r.rotate_y_deg.to_radians().sin() as f32,
            r.rotate_y_deg.to_radians().cos() as f32,
        );
        let sc = r.scale.map(|x| x as f32);
        let t = r.translate.map(|x| x as f32);
        for tri in &mut self.triangles {
            for p in tri.iter_mut() {
                let (x, y, z) = (p[0] * sc[0], p[1] * sc[1], p[2] * sc[2]);
                *p = [c * x + s * z + t[0], y + t[1], -s * x + c * z + t[2]];
            }
        }
        self
    }

    /// Loads the mesh a scene names, by extension: `.gltf`/`.glb` or `.obj`.
    pub fn load(r: &MeshRef) -> Result<Mesh, MeshError> {
        Mesh::read(&r.path)
            .map(|m| m.transformed(r))
            .map_err(|e| MeshError {
                origin: r.origin.clone(),
                path: r.path.clone(),
                message: e.to_string(),
            })
    }

    /// Reads a mesh file by its extension: `.gltf`/`.glb` or `.obj`.
    pub fn read(path: &Path) -> Result<Mesh, LoadError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("gltf" | "glb" | "obj")) {
            return Err(LoadError::Format);
        }
        let bytes = std::fs::read(path).map_err(|reason| LoadError::Open {
            resolved: std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
            reason,
        })?;
        let mesh = match ext.as_deref() {
            Some("glb") if !bytes.starts_with(b"glTF") => {
                return Err(LoadError::NotGltf(
                    "binary file: a .glb begins with the bytes `glTF`",
                ));
            }
            Some("gltf") if bytes.trim_ascii_start().first() != Some(&b'{') => {
                return Err(LoadError::NotGltf("JSON file: a .gltf is a JSON object"));
            }
            Some("obj") => {
                check_obj(&String::from_utf8_lossy(&bytes))?;
                load_obj(path, &bytes)?
            }
            _ => load_gltf(path)?,
        };
        if mesh.triangles.is_empty() {
            return Err(LoadError::Empty);
        }
        if mesh
            .triangles
            .iter()
            .flatten()
            .flatten()
            .any(|c| !c.is_finite())
        {
            return Err(LoadError::NotFinite);
        }
        Ok(mesh)
    }
}

/// The first file a glTF names beside itself (a buffer's `.bin`, an image) that is not
/// there: `gltf::import` reports only the system's "No such file".
fn missing_beside(path: &Path) -> Option<std::path::PathBuf> {
    let g = gltf::Gltf::open(path).ok()?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let buffers = g.buffers().filter_map(|b| match b.source() {
        gltf::buffer::Source::Uri(uri) => Some(uri.to_string()),
        gltf::buffer::Source::Bin => None,
    });
    let images = g.images().filter_map(|i| match i.source() {
        gltf::image::Source::Uri { uri, .. } => Some(uri.to_string()),
        gltf::image::Source::View { .. } => None,
    });
    buffers
        .chain(images)
        .filter(|uri| !uri.starts_with("data:"))
        .map(|uri| dir.join(uri.replace("%20", " ")))
        .find(|f| !f.is_file())
}

fn load_gltf(path: &Path) -> Result<Mesh, LoadError> {
    if let Some(missing) = missing_beside(path) {
        return Err(LoadError::Gltf(format!(
            "the file it names beside it, {}, is missing",
            missing.display()
        )));
    }
    let (doc, buffers, images) = gltf::import(path).map_err(|e| LoadError::Gltf(e.to_string()))?;
    let mut mesh = Mesh::default();
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let image = |index: usize, decode: fn(usize, usize, &[u8], usize) -> Texture| {
            let img = images.get(index)?;
            let channels = match img.format {
                gltf::image::Format::R8G8B8 => 3,
                gltf::image::Format::R8G8B8A8 => 4,
                _ => return None,
            };
            Some(decode(
                img.width as usize,
                img.height as usize,
                &img.pixels,
                channels,
            ))
        };
        mesh.materials.push(Material {
            base_color: [f[0], f[1], f[2]],
            texture: pbr
                .base_color_texture()
                .and_then(|t| image(t.texture().source().index(), Texture::from_rgb8)),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            normal_map: m
                .normal_texture()
                .and_then(|t| image(t.texture().source().index(), Texture::from_data8)),
        });
    }
    let default_material = mesh.materials.len() as u32;
    mesh.materials.push(Material::color([0.8, 0.8, 0.8]));
    for node in doc.nodes() {
        let Some(m) = node.mesh() else { continue };
        let world = glam::Mat4::from_cols_array_2d(&node.transform().matrix());
        for prim in m.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<[f32; 3]> = reader
                .read_positions()
                .ok_or_else(|| LoadError::Gltf("a primitive has no positions".into()))?
                .map(|p| world.transform_point3(p.into()).into())
                .collect();
            let uvs: Option<Vec<[f32; 2]>> =
                reader.read_tex_coords(0).map(|t| t.into_f32().collect());
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            let material = prim
                .material()
                .index()
                .map_or(default_material, |i| i as u32);
            for t in indices.chunks_exact(3) {
                let v = |k: usize| {
                    positions
                        .get(t[k] as usize)
                        .copied()
                        .ok_or_else(|| LoadError::Gltf(format!("index {} is out of range", t[k])))
                };
                mesh.triangles.push([v(0)?, v(1)?, v(2)?]);
                mesh.uvs.push(uvs.as_ref().and_then(|uv| {
                    Some([
                        *uv.get(t[0] as usize)?,
                        *uv.get(t[1] as usize)?,
                        *uv.get(t[2] as usize)?,
                    ])
                }));
                mesh.material_of.push(material);
            }
        }
    }
    Ok(mesh)
}

/// Checks what tobj passes over or reports without a line: every `v`, `vt` and `vn` has its
/// numbers, and every face at least three corners whose indices name vertices already given
/// (OBJ indices count from 1; negative ones back from the last).
fn check_obj(text: &str) -> Result<(), LoadError> {
    let (mut v, mut vt, mut vn) = (0usize, 0usize, 0usize);
    for (i, line) in text.lines().enumerate() {
        let fail = |message: String| LoadError::ObjLine {
            line: i + 1,
            message,
        };
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let numbers = |need: usize, what: &str| {
            let ok = rest.len() >= need
                && rest[..need]
                    .iter()
                    .all(|w| w.parse::<f64>().is_ok_and(f64::is_finite));
            if ok {
                Ok(())
            } else {
                Err(fail(format!(
                    "`{key}` needs {need} finite numbers ({what}), found `{}`",
                    rest.join(" ")
                )))
            }
        };
        match key {
            "v" => {
                numbers(3, "x y z")?;
                v += 1;
            }
            "vt" => {
                numbers(1, "u [v]")?;
                vt += 1;
            }
            "vn" => {
                numbers(3, "x y z")?;
                vn += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(fail(format!(
                        "a face needs at least 3 corners, found {}",
                        rest.len()
                    )));
                }
                for corner in &rest {
                    let kinds = [(v, "vertex"), (vt, "texture coordinate"), (vn, "normal")];
                    for (k, (index, (count, what))) in corner.split('/').zip(kinds).enumerate() {
                        if index.is_empty() && k > 0 {
                            continue;
                        }
                        let n: i64 = index.parse().map_err(|_| {
                            fail(format!("face corner `{corner}`: `{index}` is not an index"))
                        })?;
                        let resolved = if n < 0 { count as i64 + n + 1 } else { n };
                        if n == 0 || resolved < 1 || resolved > count as i64 {
                            return Err(fail(format!(
                                "face corner `{corner}`: {what} {n} does not exist ({count} given above)"
                            )));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// The OBJ at `path` from its bytes, already read (its `.mtl` libraries beside it).
fn load_obj(path: &Path, bytes: &[u8]) -> Result<Mesh, LoadError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let (models, materials) =
        tobj::load_obj_buf(&mut std::io::BufReader::new(bytes), &options, |mtl| {
            tobj::load_mtl(dir.join(mtl))
        })
        .map_err(|e| LoadError::Obj(e.to_string()))?;
    let mut mesh = Mesh::default();
    for m in materials.unwrap_or_default() {
        let base = m.diffuse.unwrap_or([0.8, 0.8, 0.8]);
        let texture = m.diffuse_texture.as_ref().and_then(|t| {
            let img = image::open(dir.join(t)).ok()?.to_rgb8();
            Some(Texture::from_rgb8(
                img.width() as usize,
                img.height() as usize,
                img.as_raw(),
                3,
            ))
        });
        mesh.materials.push(Material {
            texture,
            ..Material::color(base)
        });
    }
    let default_material = mesh.materials.len() as u32;
    mesh.materials.push(Material::color([0.8, 0.8, 0.8]));
    for model in models {
        let m = &model.mesh;
        let p = |i: u32| {
            let i = i as usize * 3;
            [m.positions[i], m.positions[i + 1], m.positions[i + 2]]
        };
        let material = m.material_id.map_or(default_material, |i| i as u32);
        for t in m.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize * 3 + 2 >= m.positions.len()) {
                return Err(LoadError::Obj("a face index is out of range".into()));
            }
            mesh.triangles.push([p(t[0]), p(t[1]), p(t[2])]);
            // OBJ texture coordinates start at the bottom; flip to the top-left origin.
            let uv = |i: u32| {
                Some([
                    *m.texcoords.get(2 * i as usize)?,
                    1.0 - *m.texcoords.get(2 * i as usize + 1)?,
                ])
            };
            mesh.uvs
                .push((|| Some([uv(t[0])?, uv(t[1])?, uv(t[2])?]))());
            mesh.material_of.push(material);
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh_ref(path: &Path) -> MeshRef {
        MeshRef {
            path: path.to_path_buf(),
            translate: [10.0, 0.0, 0.0],
            rotate_y_deg: 90.0,
            scale: [2.0; 3],
            origin: "scene.toml:3:1: `meshes[0].path`".into(),
        }
    }

    #[test]
    fn obj_with_material_loads_and_transforms() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.mtl"), "newmtl red\nKd 1.0 0.0 0.0\n").unwrap();
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n";
        std::fs::write(dir.path().join("q.obj"), obj).unwrap();
        let mesh = Mesh::load(&mesh_ref(&dir.path().join("q.obj"))).unwrap();
        assert_eq!(mesh.triangles.len(), 2, "the quad is triangulated");
        assert_eq!(
            mesh.materials[mesh.material_of[0] as usize].base_color,
            [1.0, 0.0, 0.0]
        );
        // (1, 0, 0) scaled by 2 and turned 90° about y lands at (0, 0, -2), then moves by +10 x.
        let moved = mesh.triangles[0][1];
        assert!(
            (moved[0] - 10.0).abs() < 1e-5 && (moved[2] + 2.0).abs() < 1e-5,
            "{moved:?}"
        );
    }

    #[test]
    fn obj_textures_are_sampled_through_texture_coordinates() {
        let dir = tempfile::tempdir().unwrap();
        // 2×2 texture: red, green / blue, white (top row first).
        let px = [[255u8, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]];
        let bytes: Vec<u8> = px.iter().flatten().copied().collect();
        image::save_buffer(
            dir.path().join("t.png"),
            &bytes,
            2,
            2,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl tex\nKd 1 1 1\nmap_Kd t.png\n",
        )
        .unwrap();
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl tex\nf 1/1 2/2 3/3 4/4\n";
        std::fs::write(dir.path().join("q.obj"), obj).unwrap();
        let r = MeshRef {
            translate: [0.0; 3],
            rotate_y_deg: 0.0,
            scale: [1.0; 3],
            ..mesh_ref(&dir.path().join("q.obj"))
        };
        let world = crate::world::World::new(
            Mesh::load(&r).unwrap(),
            None,
            crate::sky::Sky::new(40.0, 0.0),
        );
        // OBJ's v = 0 is the bottom edge: the quad's bottom-left quarter shows the bottom-left
        // texel (blue), its top-right quarter the top-right one (green).
        let at = |x: f64, y: f64| {
            let t = (0..2).find(|&t| {
                let hit = world.intersect_segment(
                    &nalgebra::Vector3::new(x, y, 1.0),
                    &nalgebra::Vector3::new(x, y, -1.0),
                );
                hit.is_some_and(|h| h.triangle == t)
            });
            world.albedo(t.unwrap(), &nalgebra::Vector3::new(x, y, 0.0))
        };
        let close = |a: [f32; 3], b: [f32; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-3);
        assert!(
            close(at(0.25, 0.25), [0.0, 0.0, 1.0]),
            "{:?}",
            at(0.25, 0.25)
        );
        assert!(
            close(at(0.75, 0.75), [0.0, 1.0, 0.0]),
            "{:?}",
            at(0.75, 0.75)
        );
        assert!(
            close(at(0.75, 0.25), [1.0, 1.0, 1.0]),
            "{:?}",
            at(0.75, 0.25)
        );
    }

    #[test]
    fn gltf_with_embedded_buffer_loads() {
        let dir = tempfile::tempdir().unwrap();
        // One triangle: positions (3 × vec3 f32) in a base64 buffer, red material.
        let floats: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
        let b64 = base64_encode(&bytes);
        let gltf = format!(
            r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"material":0}}]}}],
            "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[1,0,0,1]}}}}],
            "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{b64}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}]}}"#
        );
        std::fs::write(dir.path().join("t.gltf"), gltf).unwrap();
        let mesh = Mesh::load(&MeshRef {
            translate: [0.0; 3],
            rotate_y_deg: 0.0,
            scale: [1.0; 3],
            ..mesh_ref(&dir.path().join("t.gltf"))
        })
        .unwrap();
        assert_eq!(
            mesh.triangles,
            vec![[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]
        );
        assert_eq!(
            mesh.materials[mesh.material_of[0] as usize].base_color,
            [1.0, 0.0, 0.0]
        );
    }

    #[test]
    fn bad_meshes_are_errors_naming_the_scene_field() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            ("missing.obj", None),
            ("bad.glb", Some("not a glb")),
            ("x.stl", Some("solid")),
            ("empty.obj", Some("# nothing\n")),
        ];
        for (name, content) in cases {
            let p = dir.path().join(name);
            if let Some(c) = content {
                std::fs::write(&p, c).unwrap();
            }
            let e = Mesh::load(&mesh_ref(&p)).unwrap_err().to_string();
            assert!(
                e.starts_with("scene.toml:3:1: `meshes[0].path`") && e.contains(name),
                "{e}"
            );
        }
    }

    fn base64_encode(bytes: &[u8]) -> String {
        const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (c[0] as u32) << 16
                | (*c.get(1).unwrap_or(&0) as u32) << 8
                | *c.get(2).unwrap_or(&0) as u32;
            for k in 0..4 {
                if k <= c.len() {
                    out.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }
}
