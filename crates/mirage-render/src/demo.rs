//! Built-in scenes, with geometry generated in code (no downloads): a hot desert road, a cold
//! sea (with a Fata Morgana variant), a flat 2D backdrop (thesis Fig. 6.6), and over the
//! round Earth a ship hull-down beyond the horizon and a sunset at sea. Each demo is a
//! scene file in `examples/` that names its geometry with `[render] builtin = "…"` and
//! carries point pairs the solver satisfies.

use crate::mesh::Mesh;
use crate::sky::Sky;
use crate::world::Ground;
use mirage_core::scene::{Builtin, Scene};

/// The demos, as `(name, scene text)`.
pub const DEMOS: [(&str, &str); 6] = [
    ("road", include_str!("../../../examples/demo-road.toml")),
    ("sea", include_str!("../../../examples/demo-sea.toml")),
    (
        "fata-morgana",
        include_str!("../../../examples/demo-fata-morgana.toml"),
    ),
    ("flat", include_str!("../../../examples/demo-flat.toml")),
    (
        "hull-down",
        include_str!("../../../examples/demo-hull-down.toml"),
    ),
    ("sunset", include_str!("../../../examples/demo-sunset.toml")),
];

/// The demos' names.
pub fn names() -> impl Iterator<Item = &'static str> {
    DEMOS.iter().map(|d| d.0)
}

/// The demo `name` as a scene (called `<built-in demo-NAME.toml>` in messages); `None` for an
/// unknown name.
pub fn scene(name: &str) -> Option<Scene> {
    let text = DEMOS.iter().find(|d| d.0 == name)?.1;
    let scene = Scene::parse(
        text,
        &format!("<built-in demo-{name}.toml>"),
        std::path::Path::new("."),
    );
    // Every demo parses: the renderer's tests solve and render each one.
    Some(scene.expect("built-in demo scenes are valid"))
}

/// The plate example (`examples/plate-road.toml`): its scene and its photograph, a straight
/// render of the road demo saved as an sRGB JPEG.
pub const PLATE: (&str, &[u8]) = (
    include_str!("../../../examples/plate-road.toml"),
    include_bytes!("../../../examples/plate-road.jpg"),
);

/// The plate example as a scene whose photograph is written into `dir` (where it is read
/// from, as a user's plate would be).
pub fn plate_scene(dir: &std::path::Path) -> Result<Scene, crate::files::FileError> {
    let (text, jpeg) = PLATE;
    crate::files::write_atomic(&dir.join("plate-road.jpg"), jpeg)?;
    let file = "<built-in plate-road.toml>";
    // The example parses: the CLI's tests solve and render it.
    Ok(Scene::parse(text, file, dir).expect("the plate example is valid"))
}

/// One colour's mesh.
fn coloured(rgb: [f32; 3]) -> Mesh {
    Mesh {
        materials: vec![crate::mesh::Material::color(rgb)],
        ..Mesh::default()
    }
}

/// The rectangle `x ± half` by `z0…z1` in the ground plane, in order (a footprint for
/// [`prism`]).
fn rect(x: f32, half: f32, z0: f32, z1: f32) -> [[f32; 2]; 4] {
    [
        [x - half, z0],
        [x + half, z0],
        [x + half, z1],
        [x - half, z1],
    ]
}

/// A prism: the polygon `footprint` (x, z; convex, in order) extruded from `y0` to `y1`,
/// with its caps.
fn prism(footprint: &[[f32; 2]], y0: f32, y1: f32, rgb: [f32; 3]) -> Mesh {
    let mut m = coloured(rgb);
    let n = footprint.len();
    let at = |k: usize, y: f32| [footprint[k % n][0], y, footprint[k % n][1]];
    for k in 0..n {
        m.push([at(k, y0), at(k + 1, y0), at(k + 1, y1)], 0);
        m.push([at(k, y0), at(k + 1, y1), at(k, y1)], 0);
    }
    for k in 1..n - 1 {
        m.push([at(0, y0), at(k, y0), at(k + 1, y0)], 0);
        m.push([at(0, y1), at(k, y1), at(k + 1, y1)], 0);
    }
    m
}

/// A cylinder of `radius` along `x` from `x0` to `x1`, centred on `(y, z)` (a wheel, an
/// axle), with `sides` faces.
fn cylinder_x(x0: f32, x1: f32, y: f32, z: f32, radius: f32, sides: usize, rgb: [f32; 3]) -> Mesh {
    let mut m = coloured(rgb);
    let rim = |k: usize, x: f32| {
        let t = k as f32 / sides as f32 * std::f32::consts::TAU;
        [x, y + radius * t.cos(), z + radius * t.sin()]
    };
    for k in 0..sides {
        m.push([rim(k, x0), rim(k + 1, x0), rim(k + 1, x1)], 0);
        m.push([rim(k, x0), rim(k + 1, x1), rim(k, x1)], 0);
        m.push([[x0, y, z], rim(k + 1, x0), rim(k, x0)], 0);
        m.push([[x1, y, z], rim(k, x1), rim(k + 1, x1)], 0);
    }
    m
}

/// A vertical cylinder (a pole, a mast) of `radius` from `y0` to `y1` at `(x, z)`.
fn pole(x: f32, z: f32, y0: f32, y1: f32, radius: f32, rgb: [f32; 3]) -> Mesh {
    let ring: Vec<[f32; 2]> = (0..8)
        .map(|k| {
            let t = k as f32 / 8.0 * std::f32::consts::TAU;
            [x + radius * t.cos(), z + radius * t.sin()]
        })
        .collect();
    prism(&ring, y0, y1, rgb)
}

/// A bush: an octahedron subdivided twice, pushed out to a lumpy sphere, its base at `y0`.
fn bush(x: f32, z: f32, radius: f32, seed: u32, rgb: [f32; 3]) -> Mesh {
    let mut tris: Vec<[[f32; 3]; 3]> = Vec::new();
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for sx in [-1.0f32, 1.0] {
        for sy in [-1.0f32, 1.0] {
            for sz in [-1.0f32, 1.0] {
                let v = |a: [f32; 3], s: f32| a.map(|c| c * s);
                tris.push([v(axes[0], sx), v(axes[1], sy), v(axes[2], sz)]);
            }
        }
    }
    for _ in 0..2 {
        let mid = |a: [f32; 3], b: [f32; 3]| [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    let mut m = coloured(rgb);
    for t in tris {
        let place = |p: [f32; 3]| {
            let len = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            // A lump per direction, from a hash of it and the seed.
            let h = ((p[0] * 12.9898 + p[1] * 78.233 + p[2] * 37.719 + seed as f32).sin()
                * 43_758.547)
                .fract()
                .abs();
            let r = radius * (0.85 + 0.3 * h) / len;
            [x + p[0] * r, radius * 0.8 + p[1] * r * 0.8, z + p[2] * r]
        };
        m.push(t.map(place), 0);
    }
    m
}

/// A material of colour `rgb` and GGX `roughness` (below 1: glossy), not metallic unless
/// `metallic`.
fn material(rgb: [f32; 3], roughness: f32, metallic: f32) -> crate::mesh::Material {
    crate::mesh::Material {
        roughness,
        metallic,
        ..crate::mesh::Material::color(rgb)
    }
}

/// The solid between two horizontal quadrilaterals (`bottom` at `y0`, `top` at `y1`, their
/// corners `(x, z)` in the same order around): its four sides in material 0, the top in
/// material `top_material` (a roof on glass, a deck on a tier), the bottom in 0.
fn frustum(
    bottom: [[f32; 2]; 4],
    top: [[f32; 2]; 4],
    y0: f32,
    y1: f32,
    materials: Vec<crate::mesh::Material>,
    top_material: u32,
) -> Mesh {
    let mut m = Mesh {
        materials,
        ..Mesh::default()
    };
    let b = |k: usize| [bottom[k % 4][0], y0, bottom[k % 4][1]];
    let t = |k: usize| [top[k % 4][0], y1, top[k % 4][1]];
    for k in 0..4 {
        m.push([b(k), b(k + 1), t(k + 1)], 0);
        m.push([b(k), t(k + 1), t(k)], 0);
    }
    m.push([t(0), t(1), t(2)], top_material);
    m.push([t(0), t(2), t(3)], top_material);
    m.push([b(0), b(2), b(1)], 0);
    m.push([b(0), b(3), b(2)], 0);
    m
}

/// A solid extruded along `z` from `z0` to `z1` from a convex `profile` of `(x, y)` points in
/// order (a car's bevelled body section), with its end caps.
fn extrude_z(profile: &[[f32; 2]], z0: f32, z1: f32, material: crate::mesh::Material) -> Mesh {
    let mut m = Mesh {
        materials: vec![material],
        ..Mesh::default()
    };
    let n = profile.len();
    let at = |k: usize, z: f32| [profile[k % n][0], profile[k % n][1], z];
    for k in 0..n {
        m.push([at(k, z0), at(k + 1, z0), at(k + 1, z1)], 0);
        m.push([at(k, z0), at(k + 1, z1), at(k, z1)], 0);
    }
    for k in 1..n - 1 {
        m.push([at(0, z0), at(k + 1, z0), at(k, z0)], 0);
        m.push([at(0, z1), at(k, z1), at(k + 1, z1)], 0);
    }
    m
}

/// A car seen from behind or ahead, its rear at `z`: a body of bevelled section in glossy
/// paint, a cabin of tinted glass with raked screens under a painted roof, four tyres with
/// metal hubs, tail lights and a dark bumper.
fn car(x: f32, z: f32, rgb: [f32; 3]) -> Mesh {
    let (half, length) = (0.9, 4.5);
    let paint = material(rgb, 0.35, 0.0);
    // The body's section, its edges bevelled 6 cm.
    let (lo, hi, bevel) = (0.32, 1.2, 0.06);
    let section = [
        [x - half + bevel, lo],
        [x + half - bevel, lo],
        [x + half, lo + bevel],
        [x + half, hi - bevel],
        [x + half - bevel, hi],
        [x - half + bevel, hi],
        [x - half, hi - bevel],
        [x - half, lo + bevel],
    ];
    let mut m = extrude_z(&section, z + 0.05, z + length - 0.05, paint.clone());
    // The ends, set back under the bevel: the body does not end in a sharp box edge.
    let inset: Vec<[f32; 2]> = section
        .iter()
        .map(|p| [x + 0.95 * (p[0] - x), lo + 0.04 + 0.93 * (p[1] - lo)])
        .collect();
    m.append(extrude_z(&inset, z, z + length, paint.clone()));
    // The cabin: glass sides and raked screens, a painted roof.
    let glass = material([0.02, 0.025, 0.03], 0.05, 0.0);
    let corners = |w: f32, z0: f32, z1: f32| [[x - w, z0], [x + w, z0], [x + w, z1], [x - w, z1]];
    m.append(frustum(
        corners(0.84, z + 0.9, z + 3.6),
        corners(0.68, z + 1.45, z + 3.1),
        hi,
        1.58,
        vec![glass, paint],
        1,
    ));
    let tyre = material([0.03, 0.03, 0.03], 0.9, 0.0);
    let hub = material([0.6, 0.6, 0.62], 0.3, 1.0);
    for (side, wx0, wx1) in [
        (-1.0, x - half - 0.02, x - half + 0.22),
        (1.0, x + half - 0.22, x + half + 0.02),
    ] {
        for wz in [z + 0.85, z + length - 0.85] {
            let mut t = cylinder_x(wx0, wx1, 0.34, wz, 0.34, 16, [0.03, 0.03, 0.03]);
            t.materials = vec![tyre.clone()];
            m.append(t);
            let face = if side < 0.0 { wx0 - 0.005 } else { wx1 };
            let mut h = cylinder_x(face, face + 0.005, 0.34, wz, 0.2, 12, [0.6; 3]);
            h.materials = vec![hub.clone()];
            m.append(h);
        }
    }
    for lx in [x - half + 0.1, x + half - 0.35] {
        m.append(Mesh::cuboid(
            [lx, 0.85, z - 0.01],
            [lx + 0.25, 0.95, z],
            [0.7, 0.05, 0.04],
        ));
    }
    m.append(Mesh::cuboid(
        [x - half + 0.05, 0.32, z - 0.03],
        [x + half - 0.05, 0.48, z + 0.1],
        [0.04, 0.04, 0.045],
    ));
    m
}

/// A liner with its stern at `z`, `length` long along `+z` and `2·beam` wide, standing on
/// `y_water`: a black hull whose deck line rises toward bow and stern (the sheer), tapering to
/// a stem, a red boot top; three white superstructure tiers stepping back, each with its band
/// of windows, stepping back toward the bow; a raked funnel with a black top; fore and main
/// masts; rails along the deck.
/// `hull_h` is the deck's height amidships, `top_h` the top tier's roof.
#[allow(clippy::too_many_arguments)]
fn ship_hull(
    x: f32,
    y_water: f32,
    z: f32,
    length: f32,
    beam: f32,
    hull_h: f32,
    top_h: f32,
) -> Mesh {
    // Stations along the hull: half-width (a rounded stern, the stem's taper) and deck
    // height (the sheer: a tenth of the depth aft, a fifth forward).
    let stations = 24;
    let station = |k: usize| {
        let t = k as f32 / stations as f32;
        let w = if t < 0.08 {
            beam * (0.8 + 0.2 * (t / 0.08).sqrt())
        } else if t < 0.65 {
            beam
        } else {
            beam * (1.0 - ((t - 0.65) / 0.35).powf(1.6)).max(0.0).sqrt()
        };
        let u = 2.0 * t - 1.0;
        let sheer = if u < 0.0 { 0.1 } else { 0.2 } * hull_h * u * u;
        (z + t * length, w, y_water + hull_h + sheer)
    };
    let loft = |grow: f32, y_low: f32, top: Option<f32>, rgb: [f32; 3]| {
        let mut m = coloured(rgb);
        for k in 0..stations {
            let ((z0, w0, d0), (z1, w1, d1)) = (station(k), station(k + 1));
            let (d0, d1) = top.map_or((d0, d1), |t| (t, t));
            let (w0, w1) = (w0 * grow, w1 * grow);
            for s in [-1.0, 1.0] {
                let p = |w: f32, y: f32, zz: f32| [x + s * w, y, zz];
                let (a, b, c, d) = (
                    p(w0, y_low, z0),
                    p(w1, y_low, z1),
                    p(w1, d1, z1),
                    p(w0, d0, z0),
                );
                if s > 0.0 {
                    m.push([a, b, c], 0);
                    m.push([a, c, d], 0);
                } else {
                    m.push([a, c, b], 0);
                    m.push([a, d, c], 0);
                }
            }
            // Deck and bottom.
            m.push([[x - w0, d0, z0], [x + w0, d0, z0], [x + w1, d1, z1]], 0);
            m.push([[x - w0, d0, z0], [x + w1, d1, z1], [x - w1, d1, z1]], 0);
            m.push(
                [
                    [x - w0, y_low, z0],
                    [x + w1, y_low, z1],
                    [x + w0, y_low, z0],
                ],
                0,
            );
            m.push(
                [
                    [x - w0, y_low, z0],
                    [x - w1, y_low, z1],
                    [x + w1, y_low, z1],
                ],
                0,
            );
        }
        // The transom.
        let (z0, w0, d0) = station(0);
        let d0 = top.unwrap_or(d0);
        m.push(
            [
                [x - w0 * grow, y_low, z0],
                [x + w0 * grow, d0, z0],
                [x + w0 * grow, y_low, z0],
            ],
            0,
        );
        m.push(
            [
                [x - w0 * grow, y_low, z0],
                [x - w0 * grow, d0, z0],
                [x + w0 * grow, d0, z0],
            ],
            0,
        );
        m
    };
    let mut m = loft(1.0, y_water - 1.0, None, [0.09, 0.09, 0.1]);
    m.append(loft(
        1.012,
        y_water - 0.2,
        Some(y_water + 0.15 * hull_h),
        [0.45, 0.07, 0.05],
    ));
    // Rails: a thin band a metre over the deck edge.
    let deck = y_water + hull_h;
    let white = [0.82, 0.82, 0.8];
    for k in 0..stations {
        let ((z0, w0, d0), (z1, w1, d1)) = (station(k), station(k + 1));
        for s in [-1.0f32, 1.0] {
            let mut rail = coloured(white);
            let (a, b) = ([x + s * w0, d0 + 1.0, z0], [x + s * w1, d1 + 1.0, z1]);
            let (c, d) = ([b[0], b[1] - 0.08, b[2]], [a[0], a[1] - 0.08, a[2]]);
            rail.push([a, b, c], 0);
            rail.push([a, c, d], 0);
            m.append(rail);
        }
    }
    // Three tiers, each with a band of windows near its top.
    let tier_h = (top_h - deck) / 3.0;
    let windows = material([0.04, 0.05, 0.07], 0.08, 0.0);
    for tier in 0..3 {
        let t = tier as f32;
        let (y0, y1) = (deck + t * tier_h, deck + (t + 1.0) * tier_h);
        // Their aft faces stand flush with the stern; forward they step back.
        let (half, z0, z1) = ((0.62 - 0.07 * t) * beam, z, z + (0.32 - 0.05 * t) * length);
        m.append(prism(&rect(x, half, z0, z1), y0, y1, white));
        let mut band = prism(
            &rect(x, half + 0.01, z0 - 0.01, z1 + 0.01),
            y0 + 0.45 * tier_h,
            y0 + 0.7 * tier_h,
            [0.04, 0.05, 0.07],
        );
        band.materials = vec![windows.clone()];
        m.append(band);
    }
    // The funnel, raked aft, with a black top.
    let funnel_z = z + 0.2 * length;
    let (fy0, fy1) = (top_h, top_h + 0.7 * (top_h - deck));
    let ellipse = |zc: f32| -> Vec<[f32; 2]> {
        (0..12)
            .map(|k| {
                let a = k as f32 / 12.0 * std::f32::consts::TAU;
                [x + 0.12 * beam * a.cos(), zc + 0.2 * beam * a.sin()]
            })
            .collect()
    };
    m.append(prism(
        &ellipse(funnel_z),
        fy0,
        0.8 * fy1 + 0.2 * fy0,
        [0.6, 0.15, 0.1],
    ));
    m.append(prism(
        &ellipse(funnel_z),
        0.8 * fy1 + 0.2 * fy0,
        fy1,
        [0.05, 0.05, 0.05],
    ));
    // Masts: the foremast over the foredeck, the main over the bridge.
    m.append(pole(
        x,
        z + 0.6 * length,
        deck,
        top_h + 0.9 * (top_h - deck),
        0.03 * beam,
        white,
    ));
    m.append(pole(
        x,
        z + 0.3 * length,
        top_h,
        top_h + 1.1 * (top_h - deck),
        0.02 * beam,
        white,
    ));
    m
}

/// A ship on the flat sea (see [`ship_hull`]).
fn ship(x: f32, z: f32, length: f32, beam: f32, hull_h: f32, top_h: f32) -> Mesh {
    ship_hull(x, 0.0, z, length, beam, hull_h, top_h)
}

/// A ship seen broadside over the round Earth (bow toward `+x`), centred on `x`, its near
/// side at `z`, its waterline on the sphere's surface there.
fn ship_on_sphere(x: f32, z: f32, length: f32, hull_h: f32) -> Mesh {
    let r = mirage_core::earth::EARTH_RADIUS_M;
    let y = -(r - (r * r - (z as f64).powi(2)).sqrt()) as f32;
    let beam = 0.07 * length;
    // Built along +z about the origin, then turned to lie along +x.
    let ship = ship_hull(
        0.0,
        y,
        -0.5 * length,
        length,
        beam,
        hull_h,
        y + 2.2 * hull_h,
    );
    ship.transformed(&mirage_core::scene::MeshRef {
        path: Default::default(),
        translate: [x as f64, 0.0, (z + beam) as f64],
        rotate_y_deg: 90.0,
        scale: [1.0; 3],
        origin: String::new(),
    })
}

/// A flat polygon in the plane `z`, fanned from its first vertex.
fn flat_polygon(z: f32, points: &[[f32; 2]], rgb: [f32; 3]) -> Mesh {
    let mut m = coloured(rgb);
    for i in 1..points.len() - 1 {
        let p = |k: usize| [points[k][0], points[k][1], z];
        m.push([p(0), p(i), p(i + 1)], 0);
    }
    m
}

/// The geometry, ground and sky of a built-in scene.
pub fn builtin(name: Builtin) -> (Mesh, Option<Ground>, Sky) {
    let mut m = Mesh::default();
    match name {
        Builtin::Road => {
            m.append(car(0.0, 600.0, [0.6, 0.05, 0.04]));
            m.append(car(-1.75, 350.0, [0.05, 0.12, 0.5]));
            m.append(car(1.75, 900.0, [0.75, 0.75, 0.72]));
            for k in 1..=30 {
                let z = 50.0 * k as f32;
                for x in [-5.0, 5.0] {
                    m.append(Mesh::cuboid(
                        [x - 0.075, 0.0, z],
                        [x + 0.075, 1.0, z + 0.15],
                        [0.85, 0.85, 0.85],
                    ));
                }
            }
            // Telegraph poles with their cross-arms on the left, desert bushes either side.
            for k in 0..24 {
                let z = 40.0 + 60.0 * k as f32;
                m.append(pole(-9.0, z, 0.0, 7.5, 0.13, [0.32, 0.22, 0.14]));
                m.append(Mesh::cuboid(
                    [-10.0, 6.8, z - 0.06],
                    [-8.0, 6.95, z + 0.06],
                    [0.32, 0.22, 0.14],
                ));
            }
            for k in 0..60u32 {
                let h = |i: u32| ((k * 7 + i) as f32 * 12.9898).sin().abs().fract();
                let side = if k % 2 == 0 { -1.0 } else { 1.0 };
                let x = side * (7.0 + 20.0 * h(1));
                let z = 30.0 + 1400.0 * h(2);
                m.append(bush(x, z, 0.4 + 0.8 * h(3), k, [0.22, 0.27, 0.12]));
            }
            // Low desert hills far beyond the road's end, under a fifth of a degree high
            // from the camera: the rays the hot road turns up pass over them to the sky,
            // so the pool below the cars shows the sky's bright horizon.
            for (centre, radius, height, rgb) in [
                ([-2500.0, 9000.0], 1600.0, 22.0, [0.45, 0.3, 0.18]),
                ([2200.0, 11000.0], 2000.0, 30.0, [0.5, 0.34, 0.2]),
                ([0.0, 13000.0], 2600.0, 38.0, [0.42, 0.3, 0.2]),
            ] {
                m.append(Mesh::mound(centre, radius, height, rgb));
            }
            (m, Some(Ground::Road), Sky::new(35.0, 120.0))
        }
        Builtin::Sea => {
            m.append(ship(0.0, 3000.0, 60.0, 9.0, 5.0, 12.0));
            m.append(Mesh::cuboid(
                [-0.5, 0.0, 1200.0],
                [0.5, 1.5, 1201.0],
                [0.7, 0.08, 0.05],
            ));
            m.append(ship(-160.0, 4000.0, 110.0, 14.0, 6.0, 16.0));
            m.append(Mesh::cuboid(
                [-60.5, 0.0, 1500.0],
                [-59.5, 1.2, 1501.0],
                [0.8, 0.6, 0.05],
            ));
            m.append(Mesh::mound(
                [700.0, 9000.0],
                1400.0,
                90.0,
                [0.2, 0.28, 0.16],
            ));
            (m, Some(Ground::Water), Sky::new(35.0, 160.0))
        }
        Builtin::HullDown => {
            m.append(ship_on_sphere(0.0, 16_000.0, 150.0, 10.0));
            (m, Some(Ground::Water), Sky::new(25.0, 200.0))
        }
        Builtin::Sunset => {
            m.append(ship_on_sphere(-250.0, 30_000.0, 180.0, 12.0));
            (m, Some(Ground::Water), Sky::new(0.0, 0.0))
        }
        Builtin::Flat => {
            let z = 2000.0;
            m.append(flat_polygon(
                z,
                &[[-300.0, 0.0], [-120.0, 90.0], [40.0, 0.0]],
                [0.35, 0.4, 0.5],
            ));
            m.append(flat_polygon(
                z,
                &[[-20.0, 0.0], [140.0, 60.0], [320.0, 0.0]],
                [0.3, 0.36, 0.45],
            ));
            m.append(flat_polygon(
                z - 1.0,
                &[[-60.0, 0.0], [-60.0, 18.0], [-30.0, 18.0], [-30.0, 0.0]],
                [0.7, 0.45, 0.2],
            ));
            m.append(flat_polygon(
                z - 1.0,
                &[[10.0, 0.0], [10.0, 30.0], [30.0, 30.0], [30.0, 0.0]],
                [0.65, 0.2, 0.2],
            ));
            m.append(flat_polygon(
                z - 1.0,
                &[[50.0, 0.0], [50.0, 12.0], [90.0, 12.0], [90.0, 0.0]],
                [0.25, 0.5, 0.3],
            ));
            (
                m,
                Some(Ground::Plain([0.3, 0.42, 0.22])),
                Sky::new(40.0, 180.0),
            )
        }
    }
}
