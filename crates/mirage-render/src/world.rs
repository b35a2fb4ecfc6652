//! The things light can hit: triangles in a BVH (the `obvhs` crate: a compressed wide BVH8
//! with SIMD traversal whose rays carry `tmin`/`tmax`, which is exactly a segment query), an
//! optional ground plane `y = 0` with a procedural material, and the sky.

use crate::background::{Background, irradiance};
use crate::materials;
use crate::ocean::{self, Ocean};

/// The wind over the water where the scene sets none, m/s.
pub const DEFAULT_WIND_M_S: f64 = 5.0;
use crate::image_io::Rgb;
use crate::mesh::Mesh;
use crate::occluders::{ConvexParts, SHADOW_BIAS_M, Triangles, v3a, v3d};
use crate::sky::{Daylight, Sky, sun_solid_angle};
use crate::spectrum::luminance;
use crate::view::{ViewTransform, ev100_of_luminance, exposure_scale, log_average};
use glam::Vec3A;
use mirage_core::camera::Camera;
use nalgebra::Vector3;
use obvhs::triangle::Triangle;

/// How the ground plane looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ground {
    /// Uniform diffuse colour (linear RGB).
    Plain([f32; 3]),
    /// Desert sand with an asphalt road along `z` (half-width
    /// [`materials::ROAD_HALF_WIDTH_M`]) and a dashed centre line.
    Road,
    /// Calm water: its colour mixed with the reflected sky by Fresnel's law.
    Water,
    /// One pattern over the whole plane, its albedo scaled per channel by the tint.
    Patterned(materials::Pattern, [f32; 3]),
}

impl Ground {
    /// The ground's mean albedo, which the light it bounces up takes.
    pub fn mean_albedo(self) -> [f32; 3] {
        match self {
            Ground::Plain(c) => c,
            Ground::Road => materials::SAND,
            Ground::Water => [0.06; 3],
            Ground::Patterned(p, tint) => {
                let mean = p.mean();
                [0, 1, 2].map(|k| mean[k] * tint[k])
            }
        }
    }

    /// The ground a scene's `[render] ground_material` and `ground_color` ask for.
    pub fn of_choice(choice: mirage_core::scene::GroundChoice) -> Ground {
        use materials::Pattern;
        use mirage_core::scene::GroundMaterial as M;
        let color = choice.color.map(|c| c.map(|x| x as f32));
        let patterned = |p: Pattern| {
            let mean = p.mean();
            let tint = color.map_or([1.0; 3], |c| [0, 1, 2].map(|k| c[k] / mean[k]));
            Ground::Patterned(p, tint)
        };
        match choice.material {
            M::Plain => Ground::Plain(color.unwrap_or(DEFAULT_GROUND_COLOR)),
            M::Asphalt => patterned(Pattern::Asphalt),
            M::Sand => patterned(Pattern::Sand),
            M::Grass => patterned(Pattern::Grass),
            M::Water => Ground::Water,
        }
    }
}

/// The albedo of a ground plane a world was built without (the rays meet `y = 0` all the
/// same): mid grey.
pub const BARE_GROUND_ALBEDO: [f32; 3] = [0.3; 3];

/// The ground of a scene that names none: grey-brown earth.
pub const DEFAULT_GROUND_COLOR: [f32; 3] = [0.35, 0.33, 0.3];

/// How much of the sun's disk and of the sky's light a point sees (shadows and occlusion),
/// each in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    pub sun: f32,
    pub sky: f32,
}

impl Seen {
    /// Nothing in the way.
    pub const ALL: Seen = Seen { sun: 1.0, sky: 1.0 };
}

/// A point where a segment meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the segment's start, metres.
    pub t: f64,
    pub point: Vector3<f64>,
    pub triangle: usize,
}

/// A plate's backdrop: a vertical cylinder about the camera's vertical, seen from inside,
/// met analytically (as a triangle in the BVH its box would hold every other, so that no
/// segment query could skip the tree).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backdrop {
    /// The axis's `x` and `z`, m.
    pub axis: [f64; 2],
    pub radius_m: f64,
    /// Its lowest and highest `y`, m.
    pub bottom_m: f64,
    pub top_m: f64,
}

impl Backdrop {
    /// Where the segment `a → b` leaves the cylinder, as a distance from `a`, if it does
    /// between the bottom and the top.
    pub fn meets(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<f64> {
        let r2 = self.radius_m * self.radius_m;
        let off = |p: &Vector3<f64>| [p.x - self.axis[0], p.z - self.axis[1]];
        let (pa, pb) = (off(a), off(b));
        let outside = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1] >= r2;
        if !outside(pb) || outside(pa) {
            return None;
        }
        // |pa + t·(pb − pa)|² = r² for t in (0, 1]: the root where it leaves.
        let d = [pb[0] - pa[0], pb[1] - pa[1]];
        let qa = d[0] * d[0] + d[1] * d[1];
        let qb = pa[0] * d[0] + pa[1] * d[1];
        let qc = pa[0] * pa[0] + pa[1] * pa[1] - r2;
        let t = (-qb + (qb * qb - qa * qc).max(0.0).sqrt()) / qa;
        let y = a.y + (b.y - a.y) * t;
        (self.bottom_m..=self.top_m)
            .contains(&y)
            .then(|| t * (b - a).norm())
    }
}

/// Geometry, ground and sky.
pub struct World {
    pub mesh: Mesh,
    /// The mesh's triangles in their BVH.
    triangles: Option<Triangles>,
    /// Its convex parts, which rays leaving them need not be traced through.
    parts: ConvexParts,
    pub ground: Option<Ground>,
    pub sky: Sky,
    /// The light of [`World::sky`]: the sun's disk and irradiance, the haze.
    pub light: Daylight,
    /// What rays that leave see besides the sun and moon (the sky tabulated by
    /// [`World::new`], or an environment map).
    pub background: Background,
    /// Whether the background is an environment map, which then lights the scene in place
    /// of the analytic sun and sky (it holds its own sun).
    pub environment: bool,
    /// The cosine-convolved spherical harmonics of the light from every direction but the
    /// sun's disk: the background above the horizon, the ground's bounce below it (an
    /// environment map's own lower half).
    pub sh: [[f32; 3]; 9],
    /// The factor from radiance (nits) to the exposed image ([`crate::view`]): metered from
    /// the illuminance on level ground unless the scene sets its EV.
    pub exposure: f32,
    /// How pictures show the exposed image (`[render] view_transform`; a plate's is the
    /// standard view, so that it comes out as it went in).
    pub view: ViewTransform,
    /// The waves of [`Ground::Water`].
    pub ocean: Ocean,
    /// A plate's photograph, which colours everything in place of the shading
    /// ([`crate::plate`]).
    pub plate: Option<PlateImage>,
    /// A plate's backdrop, met after the triangles.
    pub backdrop: Option<Backdrop>,
    /// The sun disk's mean radiance (zero under an environment map), and the deep water's
    /// colour under the light: constant over a frame, kept rather than recomputed for every
    /// sample.
    sun_mean: [f32; 3],
    deep_water: [f32; 3],
    /// The luminance of level ground (its mean albedo) under the light, for the meter.
    ground_light: f64,
}

/// Directions the default meter samples over the sphere.
const METER_SAMPLES: usize = 512;
/// The grid of a camera's view the meter samples (columns, rows).
pub const METER_GRID: (usize, usize) = (32, 18);

/// The water's own colour under the light (what Fresnel leaves to it).
pub const WATER_ALBEDO: [f32; 3] = [0.01, 0.035, 0.05];
/// The albedo of ground the scene does not shade (the default sky's).
pub const DEFAULT_GROUND_ALBEDO: [f32; 3] = [0.2; 3];

impl World {
    /// A world under the analytic sky (tabulated once, here).
    pub fn new(mesh: Mesh, ground: Option<Ground>, sky: Sky) -> World {
        World::build(mesh, ground, sky, None)
    }

    /// A world under an environment map: its background, its light, no analytic sun.
    pub fn with_environment(
        mesh: Mesh,
        ground: Option<Ground>,
        sky: Sky,
        background: Background,
    ) -> World {
        World::build(mesh, ground, sky, Some(background))
    }

    fn build(
        mesh: Mesh,
        ground: Option<Ground>,
        sky: Sky,
        environment: Option<Background>,
    ) -> World {
        let tris: Vec<Triangle> = mesh
            .triangles
            .iter()
            .map(|t| Triangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
            })
            .collect();
        let triangles = Triangles::new(&tris);
        // An environment map lights the scene without shadow rays.
        let parts = match triangles.as_ref().filter(|_| environment.is_none()) {
            None => ConvexParts::default(),
            Some(t) => ConvexParts::new(
                &tris,
                &t.bvh.total_aabb,
                &sky.light,
                crate::sunlight::SUN_RADIUS_DEG.to_radians(),
                crate::occluders::OCCLUSION_REACH_M,
            ),
        };
        let light = sky.daylight();
        let is_environment = environment.is_some();
        let (background, sh, sun_mean) = match environment {
            Some(map) => {
                let sh = map.irradiance_sh(None);
                (map, sh, [0.0; 3])
            }
            None => {
                let background = Background::of_daylight(&light);
                // The ground below sends back what falls on it from the sun and the sky.
                let sky_only = background.irradiance_sh(Some([0.0; 3]));
                let up = irradiance(&sky_only, &Vector3::y());
                let level = sky.light.y.max(0.0) as f32;
                let albedo = ground.map_or(DEFAULT_GROUND_ALBEDO, Ground::mean_albedo);
                let below = std::array::from_fn(|k| {
                    albedo[k] * (light.sun_irradiance[k] * level + up[k]) / std::f32::consts::PI
                });
                let sh = background.irradiance_sh(Some(below));
                (background, sh, light.sun_mean_radiance())
            }
        };
        let mut world = World {
            mesh,
            triangles,
            parts,
            ground,
            background,
            environment: is_environment,
            sh,
            exposure: 1.0,
            view: ViewTransform::default(),
            ocean: Ocean::new(DEFAULT_WIND_M_S, 0.0),
            plate: None,
            backdrop: None,
            sun_mean,
            deep_water: [0.0; 3],
            ground_light: 0.0,
            light,
            sky,
        };
        world.deep_water = world.lit(WATER_ALBEDO, &Vector3::y());
        world.ground_light = luminance(world.lit(
            ground.map_or(DEFAULT_GROUND_ALBEDO, Ground::mean_albedo),
            &Vector3::y(),
        ));
        // Until a camera meters it: the light of the whole sphere about a level view.
        let all = (0..METER_SAMPLES).map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / METER_SAMPLES as f64;
            let a = k as f64 * 2.399_963;
            let s = (1.0 - z * z).sqrt();
            Vector3::new(s * a.cos(), z, s * a.sin())
        });
        world.exposure = world.meter(all);
        world
    }

    /// The exposure metered over `directions` from the camera ([`crate::view`]): the
    /// log-average luminance of the sky (its sun and moon included) where they look up, of
    /// the level ground under the light where they look down.
    pub fn meter(&self, directions: impl Iterator<Item = Vector3<f64>>) -> f32 {
        let key = log_average(directions.map(|d| match self.ground {
            // Calm water mirrors the sky by Fresnel's law over its own colour.
            Some(Ground::Water) if d.y < 0.0 => {
                let f = ocean::fresnel(-d.y) as f32;
                let sky = self.background_radiance(&Vector3::new(d.x, -d.y, d.z));
                luminance(std::array::from_fn(|k| {
                    sky[k] * f + self.deep_water[k] * (1.0 - f)
                }))
            }
            Some(_) if d.y < 0.0 => self.ground_light,
            _ => luminance(self.radiance(&d)),
        }));
        exposure_scale(ev100_of_luminance(key)) as f32
    }

    /// The exposure metered over the view of `camera` ([`World::meter`] on a grid of its
    /// pixels' directions).
    pub fn meter_view(&self, camera: &Camera) -> f32 {
        let pinhole = camera.pinhole();
        let (w, h) = (camera.width as f64, camera.height as f64);
        self.meter((0..METER_GRID.0 * METER_GRID.1).map(|k| {
            let (i, j) = (k % METER_GRID.0, k / METER_GRID.0);
            pinhole.direction(
                (i as f64 + 0.5) / METER_GRID.0 as f64 * w,
                (j as f64 + 0.5) / METER_GRID.1 as f64 * h,
            )
        }))
    }

    /// The direct sun's irradiance on a surface of normal `n` (zero under an environment
    /// map, whose sun is in its harmonics).
    pub fn sun_on(&self, n: &Vector3<f64>) -> [f32; 3] {
        if self.environment {
            return [0.0; 3];
        }
        let cos = n.dot(&self.sky.light).max(0.0) as f32;
        self.light.sun_irradiance.map(|e| e * cos)
    }

    /// A diffuse surface of colour `albedo` with normal `n` under the whole sky and sun.
    pub fn lit(&self, albedo: [f32; 3], n: &Vector3<f64>) -> [f32; 3] {
        self.lit_seeing(albedo, n, 1.0, 1.0)
    }

    /// A diffuse surface of colour `albedo` with normal `n` that sees `sun` of the sun's
    /// disk and `sky` of the sky's light (shadows and occlusion): `ρ/π · (E_sun + E_sky)`.
    pub fn lit_seeing(&self, albedo: [f32; 3], n: &Vector3<f64>, sun: f32, sky: f32) -> [f32; 3] {
        let e_sky = irradiance(&self.sh, n);
        let e_sun = self.sun_on(n);
        std::array::from_fn(|k| {
            albedo[k] * (e_sun[k] * sun + e_sky[k] * sky) / std::f32::consts::PI
        })
    }

    /// `color` seen `length_m` away along `incoming` (unit), through the haze: the
    /// atmosphere's aerial perspective ([`crate::atmosphere::Haze`]); under an environment
    /// map its transmittance, the map's horizon in that direction filling in.
    pub fn hazed(&self, color: [f32; 3], incoming: &Vector3<f64>, length_m: f64) -> [f32; 3] {
        let cos = incoming.dot(&self.sky.light);
        if !self.environment {
            return self.light.haze.apply(color, length_m, cos);
        }
        let through = self.light.haze.apply([1.0; 3], length_m, cos);
        let clear = self.light.haze.apply([0.0; 3], length_m, cos);
        let horizon = self
            .background
            .radiance(&Vector3::new(incoming.x, 0.0, incoming.z).normalize());
        std::array::from_fn(|k| {
            let t = through[k] - clear[k];
            color[k] * t + horizon[k] * (1.0 - t)
        })
    }

    /// Whether a triangle lies on the `length_m` from `from` along the unit `dir`, the
    /// start lifted off the surface it lies on (normal `n`; the mesh's triangle `source`, if
    /// one) by [`SHADOW_BIAS_M`].
    pub fn occluded(
        &self,
        from: &Vector3<f64>,
        n: &Vector3<f64>,
        source: Option<usize>,
        dir: &Vector3<f64>,
        length_m: f64,
    ) -> bool {
        let start = from + n * SHADOW_BIAS_M;
        let Some(all) = &self.triangles else {
            return false;
        };
        let Some(ray) = all.clipped_ray(&start, dir, length_m) else {
            return false;
        };
        match self.leaving(&start, n, source, dir, &ray) {
            Some(None) => false,
            Some(Some(near)) => near
                .clipped_ray(&start, dir, length_m)
                .is_some_and(|ray| near.any_hit(ray)),
            None => all.any_hit(ray),
        }
    }

    /// Where the ray `ray` from `start` (lifted along `n` off the mesh's triangle `source`)
    /// along the unit `dir` leaves a convex part outward: the part's neighbours, the only
    /// triangles it may meet ([`ConvexParts::leaving`]).
    fn leaving(
        &self,
        start: &Vector3<f64>,
        n: &Vector3<f64>,
        source: Option<usize>,
        dir: &Vector3<f64>,
        ray: &obvhs::ray::Ray,
    ) -> Option<Option<&Triangles>> {
        let end = |t: f32| start + dir * t as f64;
        (self.parts).leaving(source?, n, dir, &end(ray.tmin), &end(ray.tmax))
    }

    /// Whether there are triangles to cast shadows.
    pub fn casts_shadows(&self) -> bool {
        self.triangles.is_some()
    }

    /// The bounding box of the triangles and the backdrop.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let tris = self.triangles.as_ref().map(|t| {
            let b = &t.bvh.total_aabb;
            (b.min.into(), b.max.into())
        });
        let Some(b) = self.backdrop else { return tris };
        let r = b.radius_m;
        let (lo, hi) = (
            [b.axis[0] - r, b.bottom_m, b.axis[1] - r].map(|v| v as f32),
            [b.axis[0] + r, b.top_m, b.axis[1] + r].map(|v| v as f32),
        );
        Some(match tris {
            None => (lo, hi),
            Some((a, c)) => (
                [0, 1, 2].map(|k: usize| a[k].min(lo[k])),
                [0, 1, 2].map(|k: usize| c[k].max(hi[k])),
            ),
        })
    }

    /// The first triangle on the segment `a → b` (both ends included).
    pub fn intersect_segment(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<Hit> {
        let d = b - a;
        let len = d.norm();
        if len == 0.0 {
            return None;
        }
        let dir = d / len;
        let all = self.triangles.as_ref()?;
        let (triangle, t) = all.first_hit(all.clipped_ray(a, &dir, len)?)?;
        Some(Hit {
            t,
            point: a + dir * t,
            triangle,
        })
    }

    /// The radiance toward the unit `dir` from infinity: the sun's or the moon's disk, else
    /// the background.
    pub fn radiance(&self, dir: &Vector3<f64>) -> [f32; 3] {
        let disk = if self.environment {
            // An environment map holds its own sun; the moon still shows where placed.
            self.light.moon_radiance(dir)
        } else {
            self.light.disk_radiance(dir)
        };
        disk.unwrap_or_else(|| self.background.radiance(dir))
    }

    /// The radiance toward `dir` (unit) without the sun's disk, whose mirror image on the
    /// water is its glitter: the moon, else the background.
    pub fn background_radiance(&self, dir: &Vector3<f64>) -> [f32; 3] {
        self.light
            .moon_radiance(dir)
            .unwrap_or_else(|| self.background.radiance(dir))
    }

    /// The mesh's triangle `t` (there are triangles wherever one is named).
    fn triangle(&self, t: usize) -> &Triangle {
        let all = self.triangles.as_ref().expect("a world with triangles");
        &all.ordered[all.slot[t] as usize]
    }

    /// The geometric normal of a triangle, facing against `incoming`.
    pub fn normal(&self, triangle: usize, incoming: &Vector3<f64>) -> Vector3<f64> {
        let n = v3d(self.triangle(triangle).compute_normal());
        if n.dot(incoming) > 0.0 { -n } else { n }
    }

    /// The colour of a triangle at `point` seen along `incoming` (unit): diffuse under the
    /// world's light, and for materials rougher than matte's 1 the metallic–roughness
    /// model: Schlick's Fresnel from `F0 = mix(0.04, base, metallic)`, a GGX highlight
    /// (`α = roughness²`) of the analytic sun, and the sky reflected about the (normal-mapped)
    /// normal, blurred toward the light's irradiance as the roughness grows.
    /// `seen` is how much of the sun and the sky the point sees.
    pub fn surface_color(
        &self,
        triangle: usize,
        point: &Vector3<f64>,
        incoming: &Vector3<f64>,
        seen: Seen,
    ) -> [f32; 3] {
        let material = &self.mesh.materials[self.mesh.material_of[triangle] as usize];
        let albedo = self.albedo(triangle, point);
        let n = self.shading_normal(triangle, point, incoming);
        let lit = |albedo: [f32; 3]| self.lit_seeing(albedo, &n, seen.sun, seen.sky);
        if material.roughness >= 1.0 {
            return lit(albedo);
        }
        let metallic = material.metallic.clamp(0.0, 1.0);
        let alpha = (material.roughness.max(0.03) as f64).powi(2);
        let f0 = albedo.map(|a| 0.04 + (a - 0.04) * metallic);
        let v = -incoming;
        let schlick = |cos: f64| {
            let w = materials::schlick_weight(cos) as f32;
            f0.map(|f| f + (1.0 - f) * w)
        };
        let diffuse = lit(albedo.map(|a| a * (1.0 - metallic)));
        let mut reflected = incoming - n * (2.0 * incoming.dot(&n));
        reflected = reflected.normalize();
        let mirror = self.background_radiance(&reflected);
        let blur = lit([1.0; 3]);
        let r = material.roughness.clamp(0.0, 1.0);
        let fv = schlick(v.dot(&n));
        let mut c = [0, 1, 2].map(|k| diffuse[k] + fv[k] * (mirror[k] * (1.0 - r) + blur[k] * r));
        if !self.environment && n.dot(&self.sky.light) > 0.0 {
            let h = (self.sky.light + v).normalize();
            let d = materials::ggx(h.dot(&n), alpha);
            let fh = schlick(h.dot(&v));
            let sun = self.sun_mean;
            let g = seen.sun * (d * sun_solid_angle() / (4.0 * v.dot(&n).max(0.05))) as f32;
            (0..3).for_each(|k| c[k] += sun[k] * fh[k] * g);
        }
        c
    }

    /// The normal a triangle shades with at `point`, facing `-incoming`: its face normal,
    /// turned by its material's normal map where it has one (tangents from the UVs).
    fn shading_normal(
        &self,
        triangle: usize,
        point: &Vector3<f64>,
        incoming: &Vector3<f64>,
    ) -> Vector3<f64> {
        let n = self.normal(triangle, incoming);
        let material = &self.mesh.materials[self.mesh.material_of[triangle] as usize];
        let (Some(map), Some(uv)) = (&material.normal_map, self.mesh.uvs[triangle]) else {
            return n;
        };
        let t = self.triangle(triangle);
        let (e1, e2) = (v3d(t.v1 - t.v0), v3d(t.v2 - t.v0));
        let (du1, dv1) = ((uv[1][0] - uv[0][0]) as f64, (uv[1][1] - uv[0][1]) as f64);
        let (du2, dv2) = ((uv[2][0] - uv[0][0]) as f64, (uv[2][1] - uv[0][1]) as f64);
        let det = du1 * dv2 - du2 * dv1;
        if det.abs() < 1e-12 {
            return n;
        }
        let tangent = (e1 * dv2 - e2 * dv1) / det;
        // glTF's v runs down the image: its bitangent is the surface's −v direction.
        let bitangent = (e2 * du1 - e1 * du2) / -det;
        let tangent = (tangent - n * tangent.dot(&n))
            .try_normalize(1e-12)
            .unwrap_or_default();
        let bitangent = (bitangent - n * bitangent.dot(&n) - tangent * bitangent.dot(&tangent))
            .try_normalize(1e-12)
            .unwrap_or_default();
        let bary = barycentric(t, &v3a(point));
        let st = [0, 1].map(|k| uv[0][k] * bary[0] + uv[1][k] * bary[1] + uv[2][k] * bary[2]);
        let m = map.sample(st).map(|c| 2.0 * c as f64 - 1.0);
        (tangent * m[0] + bitangent * m[1] + n * m[2])
            .try_normalize(1e-12)
            .unwrap_or(n)
    }

    /// Diffuse colour of a triangle at a point on it.
    pub fn albedo(&self, triangle: usize, point: &Vector3<f64>) -> [f32; 3] {
        let material = &self.mesh.materials[self.mesh.material_of[triangle] as usize];
        let (Some(texture), Some(uv)) = (&material.texture, self.mesh.uvs[triangle]) else {
            return material.base_color;
        };
        let t = self.triangle(triangle);
        let bary = barycentric(t, &v3a(point));
        let st = [0, 1].map(|k| uv[0][k] * bary[0] + uv[1][k] * bary[1] + uv[2][k] * bary[2]);
        let tex = texture.sample(st);
        [0, 1, 2].map(|k| tex[k] * material.base_color[k])
    }

    /// Colour of the ground at `point` seen along `incoming` (unit), by a pixel whose
    /// footprint there is `footprint_m` wide, at time `time_s` (the waves move), seeing
    /// `seen` of the sun and the sky.
    pub fn ground_color(
        &self,
        ground: Ground,
        point: &Vector3<f64>,
        incoming: &Vector3<f64>,
        footprint_m: f64,
        time_s: f64,
        seen: Seen,
    ) -> [f32; 3] {
        let up = Vector3::y();
        match ground {
            Ground::Plain(c) => self.lit_seeing(c, &up, seen.sun, seen.sky),
            Ground::Road | Ground::Patterned(..) => {
                let (c, asphalt) = match ground {
                    Ground::Patterned(p, tint) => {
                        let a = p.albedo(point.x, point.z, footprint_m);
                        (
                            [0, 1, 2].map(|k| a[k] * tint[k]),
                            p == materials::Pattern::Asphalt,
                        )
                    }
                    _ => (
                        materials::road_albedo(point.x, point.z, footprint_m),
                        point.x.abs() < materials::ROAD_HALF_WIDTH_M,
                    ),
                };
                let lit = self.lit_seeing(c, &up, seen.sun, seen.sky);
                if !asphalt || self.environment {
                    return lit;
                }
                // The asphalt's sheen of the analytic sun (a map's sun is in its light).
                let sun = self.sun_mean;
                let s = seen.sun
                    * materials::sheen(incoming, &self.sky.light, sun_solid_angle()) as f32;
                [0, 1, 2].map(|k| lit[k] + sun[k] * s)
            }
            Ground::Water => {
                // The waves longer than the footprint tilt the mirror; the shorter ones
                // spread the sun's glitter ([`crate::ocean`]).
                let (n, variance) = self.ocean.surface(point.x, point.z, time_s, footprint_m);
                let deep = self.deep_water;
                // The mirror of each filtered facet, Fresnel-weighted over the water's own
                // colour, averaged.
                let mut mirror = [0.0f32; 3];
                for m in ocean::filtered_normals(&n, variance) {
                    let cos = (-incoming.dot(&m)).clamp(0.0, 1.0);
                    let fresnel = ocean::fresnel(cos) as f32;
                    let mut reflected = incoming - m * (2.0 * incoming.dot(&m));
                    reflected.y = reflected.y.max(ocean::MIN_REFLECTED_Y);
                    let sky = self.background_radiance(&reflected.normalize());
                    (0..3).for_each(|k| {
                        mirror[k] += 0.25 * (deep[k] * (1.0 - fresnel) + sky[k] * fresnel)
                    });
                }
                let glint = if self.environment {
                    [0.0; 3]
                } else {
                    let g =
                        ocean::glitter(&n, incoming, &self.sky.light, variance, sun_solid_angle())
                            as f32;
                    self.sun_mean.map(|c| c * g * seen.sun)
                };
                [0, 1, 2].map(|k| mirror[k] + glint[k])
            }
        }
    }
}

fn barycentric(t: &Triangle, p: &Vec3A) -> [f32; 3] {
    let (e0, e1, ep) = (t.v1 - t.v0, t.v2 - t.v0, *p - t.v0);
    let (d00, d01, d11, d20, d21) = (e0.dot(e0), e0.dot(e1), e1.dot(e1), ep.dot(e0), ep.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if den == 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    [1.0 - v - w, v, w]
}

/// The photograph and the camera that took it.
pub struct PlateImage {
    pub image: Rgb,
    pub camera: Camera,
}

impl PlateImage {
    /// The plate's colour for what a ray met, looked up `shift` plate pixels back from where
    /// the straight line of sight sees it: a sample `shift` off its pixel's centre reads the
    /// plate at that pixel's centre wherever the view is not bent, so an unbent plate comes
    /// out exactly as it went in (its pixels are already filtered), while a bent one is still
    /// sampled over the stretch of plate its pixel covers.
    /// `target` is the point a ray met, or a far point along the direction it left in.
    pub fn sample(&self, target: &Vector3<f64>, shift: [f64; 2]) -> [f32; 3] {
        match self.camera.project(target) {
            Some([x, y]) => crate::warp::sample_bilinear(
                &self.image,
                (x - shift[0]) as f32,
                (y - shift[1]) as f32,
            ),
            // A ray turned back behind the camera: nothing of the plate shows there.
            None => [0.0; 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::occluders::{OCCLUSION_REACH_M, SHADOW_REACH_M};
    use crate::sunlight::{cosine_sample, disk_sample};

    #[test]
    fn rays_leaving_a_convex_part_meet_what_rays_through_every_triangle_meet() {
        // A hill (one with its winding flipped), a taller one overlapping it and a wall
        // beside them, under a low sun from four sides: from points on the first hill, seen
        // from outside and from within, shadow rays to the sun's disk and sky rays, as
        // `Renderer::seen` casts them, traced through the hill's neighbours alone and
        // through every triangle.
        for flipped in [false, true] {
            let mut mesh = Mesh::mound([0.0, 0.0], 300.0, 60.0, [0.5; 3]);
            if flipped {
                mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
            }
            let first = mesh.triangles.len();
            mesh.append(Mesh::mound([250.0, 100.0], 250.0, 80.0, [0.5; 3]));
            mesh.append(Mesh::cuboid(
                [-60.0, 0.0, -330.0],
                [60.0, 40.0, -310.0],
                [0.5; 3],
            ));
            let (mut rays, mut occluded, mut shortcuts) = (0, 0, 0);
            for azimuth in [0.0, 90.0, 180.0, 270.0] {
                let world = World::new(mesh.clone(), None, Sky::new(12.0, azimuth));
                assert_eq!(world.parts.len(), 2);
                let all = world.triangles.as_ref().unwrap();
                for t in (0..first).step_by(3) {
                    let tri = world.triangle(t);
                    let point = v3d(tri.v0) * 0.2 + v3d(tri.v1) * 0.3 + v3d(tri.v2) * 0.5;
                    let away = point - Vector3::new(0.0, 5.0, 0.0);
                    // Seen from outside (the normal away from the hill's axis), then from
                    // within it.
                    for (inside, incoming) in [(false, -away), (true, away)] {
                        let n = world.normal(t, &incoming);
                        for k in 0..4 {
                            let u = [(k as f64 + 0.5) / 4.0, ((t * 7 + k) % 11) as f64 / 11.0];
                            let sun = disk_sample(&world.sky.light, u);
                            let sky = cosine_sample(&n, u);
                            let lit = n.dot(&world.sky.light) > 0.0;
                            for (dir, reach, cast) in
                                [(sun, SHADOW_REACH_M, lit), (sky, OCCLUSION_REACH_M, true)]
                            {
                                if !cast {
                                    continue;
                                }
                                let shortcut = world.occluded(&point, &n, Some(t), &dir, reach);
                                let every = world.occluded(&point, &n, None, &dir, reach);
                                assert_eq!(shortcut, every, "triangle {t}, azimuth {azimuth}");
                                rays += 1;
                                occluded += every as usize;
                                // Whether the ray went by the part's neighbours: only ever
                                // from outside.
                                let start = point + n * SHADOW_BIAS_M;
                                let by_part =
                                    all.clipped_ray(&start, &dir, reach).is_some_and(|ray| {
                                        world.leaving(&start, &n, Some(t), &dir, &ray).is_some()
                                    });
                                assert!(!(inside && by_part), "triangle {t} from within");
                                shortcuts += by_part as usize;
                            }
                        }
                    }
                }
            }
            // Both answers occur (the taller hill and the wall shade parts of the first;
            // from within, the hill hides most of the sky), and most rays from outside went
            // by the part's neighbours alone.
            assert!(
                rays > 4000 && occluded > 500 && occluded < rays - 500,
                "{occluded} of {rays}"
            );
            assert!(4 * shortcuts > rays, "{shortcuts} of {rays} by the part");
        }
    }
}
