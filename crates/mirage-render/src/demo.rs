//! Built-in scenes, with geometry generated in code (no downloads): a hot desert road, a cold
//! sea (with a Fata Morgana variant), a flat 2D backdrop (thesis Fig. 6.6), and over the
//! round Earth a ship hull-down beyond the horizon and a sunset at sea. Each demo is a
//! scene file in `examples/` that names its geometry with `[render] builtin = "…"` and
//! carries point pairs the solver satisfies.

use crate::mesh::Mesh;
use crate::sky::Sky;
use crate::world::Ground;
use mirage_core::scene::Scene;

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

/// A mound: a cone of `radius` and `height` made of `sides` triangles.
fn mound(center: [f32; 2], radius: f32, height: f32, rgb: [f32; 3]) -> Mesh {
    let mut m = Mesh {
        materials: vec![crate::mesh::Material::color(rgb)],
        ..Mesh::default()
    };
    let sides = 24;
    let top = [center[0], height, center[1]];
    for i in 0..sides {
        let a = |k: usize| {
            let t = k as f32 / sides as f32 * std::f32::consts::TAU;
            [
                center[0] + radius * t.cos(),
                0.0,
                center[1] + radius * t.sin(),
            ]
        };
        m.push([a(i), a(i + 1), top], 0);
    }
    m
}

/// A car: body and cabin boxes, its rear face at `z`.
fn car(x: f32, z: f32, rgb: [f32; 3]) -> Mesh {
    let mut m = Mesh::cuboid([x - 0.9, 0.3, z], [x + 0.9, 1.45, z + 4.5], rgb);
    m.append(Mesh::cuboid(
        [x - 0.8, 1.45, z + 1.0],
        [x + 0.8, 1.95, z + 3.5],
        [0.08, 0.1, 0.12],
    ));
    m
}

/// A ship: hull and superstructure boxes, both with their sterns at `z`.
fn ship(x: f32, z: f32, length: f32, beam: f32, hull_h: f32, top_h: f32) -> Mesh {
    let mut m = Mesh::cuboid(
        [x - beam, 0.0, z],
        [x + beam, hull_h, z + length],
        [0.12, 0.12, 0.13],
    );
    m.append(Mesh::cuboid(
        [x - beam * 0.3, hull_h, z],
        [x + beam * 0.3, top_h, z + length * 0.4],
        [0.8, 0.8, 0.78],
    ));
    m
}

/// A ship seen broadside over the round Earth: hull, superstructure and funnel, centred on
/// `x`, its near side at `z`, its keel on the sphere's surface there.
fn ship_on_sphere(x: f32, z: f32, length: f32, hull_h: f32) -> Mesh {
    let r = mirage_core::earth::EARTH_RADIUS_M;
    let y = -(r - (r * r - (z as f64).powi(2)).sqrt()) as f32;
    let (half, beam) = (0.5 * length, 0.12 * length);
    let mut m = Mesh::cuboid(
        [x - half, y - 2.0, z],
        [x + half, y + hull_h, z + beam],
        [0.1, 0.1, 0.12],
    );
    let deck = y + hull_h;
    m.append(Mesh::cuboid(
        [x - 0.05 * length, deck, z + 0.2 * beam],
        [x + 0.25 * length, deck + 1.2 * hull_h, z + 0.8 * beam],
        [0.85, 0.85, 0.82],
    ));
    m.append(Mesh::cuboid(
        [x + 0.02 * length, deck + 1.2 * hull_h, z + 0.35 * beam],
        [x + 0.1 * length, deck + 2.0 * hull_h, z + 0.65 * beam],
        [0.55, 0.12, 0.08],
    ));
    m
}

/// A flat polygon in the plane `z`, fanned from its first vertex.
fn flat_polygon(z: f32, points: &[[f32; 2]], rgb: [f32; 3]) -> Mesh {
    let mut m = Mesh {
        materials: vec![crate::mesh::Material::color(rgb)],
        ..Mesh::default()
    };
    for i in 1..points.len() - 1 {
        let p = |k: usize| [points[k][0], points[k][1], z];
        m.push([p(0), p(i), p(i + 1)], 0);
    }
    m
}

/// The geometry, ground and sky of a built-in scene (see [`mirage_core::scene::BUILTIN_GEOMETRY`]).
pub fn builtin(name: &str) -> Option<(Mesh, Option<Ground>, Sky)> {
    let mut m = Mesh::default();
    match name {
        "road" => {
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
            m.append(mound([-900.0, 4500.0], 900.0, 70.0, [0.45, 0.3, 0.18]));
            m.append(mound([700.0, 5200.0], 1100.0, 110.0, [0.5, 0.34, 0.2]));
            m.append(mound([0.0, 7000.0], 1500.0, 160.0, [0.42, 0.3, 0.2]));
            Some((m, Some(Ground::Road), Sky::new(50.0, 120.0, 3.0)))
        }
        "sea" => {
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
            m.append(mound([700.0, 9000.0], 1400.0, 90.0, [0.2, 0.28, 0.16]));
            Some((m, Some(Ground::Water), Sky::new(35.0, 160.0, 2.2)))
        }
        "hull-down" => {
            m.append(ship_on_sphere(0.0, 16_000.0, 150.0, 10.0));
            Some((m, Some(Ground::Water), Sky::new(25.0, 200.0, 2.2)))
        }
        "sunset" => {
            m.append(ship_on_sphere(-250.0, 30_000.0, 180.0, 12.0));
            Some((m, Some(Ground::Water), Sky::new(0.0, 0.0, 2.2)))
        }
        "flat" => {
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
            Some((
                m,
                Some(Ground::Plain([0.3, 0.42, 0.22])),
                Sky::new(40.0, 180.0, 2.5),
            ))
        }
        _ => None,
    }
}
