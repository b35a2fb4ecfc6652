//! Every field model on the GPU against the core: `n − 1`, `∇n` and the change of (x, v)
//! over one RK4 step, evaluated by the shaders' own functions (`probe.wgsl` runs the
//! `field.wgsl` and `ray.wgsl` that the march runs) at sample points, on whatever adapter
//! there is (lavapipe in CI). Relative error below 10⁻⁵ in f32 against the core in f64
//! (against 10⁻¹² /m where the gradient is smaller: [`NEGLIGIBLE_GRADIENT`]).
#![allow(clippy::unwrap_used)]

use mirage_core::camera::Camera;
use mirage_core::field::{Apm, Bump, IndexField, Layered, Model, Pressure, Profile};
use mirage_gpu::probe::{ProbePoint, probe};
use mirage_gpu::{Gpu, GpuField};
use nalgebra::Vector3;

const STEP_M: f64 = 2.0;
const TOLERANCE: f64 = 1e-5;

/// The change of (x, v) over one RK4 step of the ray equation (thesis §4.2), in f64.
fn rk4(
    field: &IndexField,
    p: &[f64],
    x: Vector3<f64>,
    v: Vector3<f64>,
    h: f64,
) -> [Vector3<f64>; 2] {
    let rate = |x: Vector3<f64>, v: Vector3<f64>| {
        let (n, g) = field.index_and_gradient(p, &x);
        (v / n, g)
    };
    let (a1, b1) = rate(x, v);
    let (a2, b2) = rate(x + a1 * (h / 2.0), v + b1 * (h / 2.0));
    let (a3, b3) = rate(x + a2 * (h / 2.0), v + b2 * (h / 2.0));
    let (a4, b4) = rate(x + a3 * h, v + b3 * h);
    [
        (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
        (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (h / 6.0),
    ]
}

fn v3(a: [f32; 3]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// A gradient this small bends a ray by under 0.1 mm over 10 km (`|∇n|·L²/2`): below it
/// errors count against it rather than against the core's value (the tail of a hot layer
/// centimetres thin is 10⁻²⁰ /m a metre up, beyond f32's relative precision and any use).
const NEGLIGIBLE_GRADIENT: f64 = 1e-12;

/// |gpu − cpu| / |cpu|, where `|cpu|` is at least `floor`.
fn relative(gpu: Vector3<f64>, cpu: Vector3<f64>, floor: f64) -> f64 {
    (gpu - cpu).norm() / cpu.norm().max(floor)
}

/// Points over the heights `heights` at ranges out to 400 m, with rays a little up or down.
fn points(camera: &Camera, heights: &[f64]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let mut out = Vec::new();
    for (i, &h) in heights.iter().enumerate() {
        for (j, range) in [3.0, 60.0, 400.0].into_iter().enumerate() {
            let azimuth = 0.3 * (j as f64 - 1.0) + 0.05 * i as f64;
            let x = Vector3::new(range * azimuth.sin(), h, range * azimuth.cos());
            let e = 0.01 * (i as f64 - 2.0);
            let d = Vector3::new(e.cos() * azimuth.sin(), e.sin(), e.cos() * azimuth.cos());
            out.push((x - camera.position(), d));
        }
    }
    out
}

/// Probes `field` with `p` on the GPU at points over `heights` and compares with the core.
fn check(gpu: &Gpu, name: &str, field: &IndexField, p: &[f64], heights: &[f64]) {
    let camera = mirage_render::demo::scene("road").unwrap().camera;
    let samples = points(&camera, heights);
    let gpu_field = GpuField::new(field, p).expect("on the GPU");
    // Exactly representable in f32, so the core sees the points the shader sees.
    let probes: Vec<ProbePoint> = samples
        .iter()
        .map(|(x, d)| {
            let n = field.index(p, &(camera.position() + x.map(|c| c as f32 as f64)));
            ProbePoint {
                x: [x.x as f32, x.y as f32, x.z as f32],
                v: [(d.x * n) as f32, (d.y * n) as f32, (d.z * n) as f32],
            }
        })
        .collect();
    let got = probe(gpu, &gpu_field, &camera, false, &probes, STEP_M as f32).unwrap();
    let mut worst = [0.0f64; 4];
    for (q, g) in probes.iter().zip(&got) {
        let x = camera.position() + v3(q.x);
        let v = v3(q.v);
        let (n, grad) = field.index_and_gradient(p, &x);
        let [dx, dv] = rk4(field, p, x, v, STEP_M);
        let errors = [
            ((g.n_minus_1 as f64 - (n - 1.0)) / (n - 1.0)).abs(),
            relative(v3(g.gradient), grad, NEGLIGIBLE_GRADIENT),
            relative(v3(g.dx), dx, f64::MIN_POSITIVE),
            relative(v3(g.dv), dv, NEGLIGIBLE_GRADIENT * STEP_M),
        ];
        for (w, e) in worst.iter_mut().zip(errors) {
            *w = w.max(e);
        }
        assert!(
            errors.iter().all(|e| *e < TOLERANCE),
            "{name} at {x:?}: relative errors n−1 {:.1e}, ∇n {:.1e}, Δx {:.1e}, Δv {:.1e}",
            errors[0],
            errors[1],
            errors[2],
            errors[3]
        );
    }
    eprintln!(
        "{name}: {} points, worst relative error n−1 {:.1e}, ∇n {:.1e}, Δx {:.1e}, Δv {:.1e}",
        probes.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3]
    );
}

const ROAD_HEIGHTS: [f64; 6] = [0.01, 0.05, 0.2, 0.6, 1.5, 4.0];

#[test]
fn the_logistic_model_on_the_gpu_is_the_cores() {
    let gpu = Gpu::new().unwrap();
    let field = IndexField::new(Model::Logistic);
    let road = mirage_render::demo::scene("road")
        .unwrap()
        .solved()
        .unwrap();
    check(&gpu, "logistic, road", &field, &road.params, &ROAD_HEIGHTS);
    // A hot road layer and an inversion above it, every term active.
    let p = [1.5, 0.7, 0.4, 12.0, 80.0, 2.0, 0.5, 2.5e-4];
    check(
        &gpu,
        "logistic, all terms",
        &field,
        &p,
        &[0.1, 0.5, 3.0, 10.0, 12.5, 20.0],
    );
}

#[test]
fn the_apm_model_on_the_gpu_is_the_cores_under_both_pressures() {
    let gpu = Gpu::new().unwrap();
    // Lapse, an inversion at 20 m and a hot spot at the ground.
    let p = [290.0, -0.0065, 6.0, 20.0, 3.0, 12.0, 0.0, 0.4];
    for pressure in [Pressure::Hydrostatic, Pressure::Constant] {
        let field = IndexField::new(Model::Apm(Apm::new(pressure)));
        check(
            &gpu,
            &format!("apm, {pressure:?}"),
            &field,
            &p,
            &[0.02, 0.3, 1.0, 15.0, 20.0, 26.0],
        );
    }
}

#[test]
fn the_gradient_model_on_the_gpu_is_the_cores() {
    let gpu = Gpu::new().unwrap();
    let field = IndexField::new(Model::Gradient);
    for p in [[1.000_293, -4.6e-8], [1.000_31, 2.0e-6]] {
        check(&gpu, &format!("gradient {p:?}"), &field, &p, &ROAD_HEIGHTS);
    }
}

#[test]
fn the_profile_model_on_the_gpu_is_the_cores() {
    let gpu = Gpu::new().unwrap();
    let heights: Vec<f64> = vec![0.0, 0.1, 0.3, 0.7, 1.5, 3.0, 6.0];
    let n = heights
        .iter()
        .map(|h| 1.000_29 - 8e-5 * (-h / 0.4f64).exp())
        .collect();
    let field = IndexField::new(Model::Profile(Profile::from_nodes(heights, n).unwrap()));
    // Inside, between nodes, and beyond both ends (linear extension).
    check(
        &gpu,
        "profile",
        &field,
        &[],
        &[-0.5, 0.05, 0.2, 1.0, 4.0, 9.0],
    );
}

#[test]
fn the_layered_model_on_the_gpu_is_the_cores() {
    let gpu = Gpu::new().unwrap();
    let layers = [
        (0.0, 1.000_21),
        (0.15, 1.000_25),
        (0.8, 1.000_28),
        (3.0, 1.000_29),
    ];
    let field = IndexField::new(Model::Layered(Layered::new(&layers).unwrap()));
    let p: Vec<f64> = layers.iter().map(|l| l.1).collect();
    check(
        &gpu,
        "layered",
        &field,
        &p,
        &[0.05, 0.1, 0.5, 1.0, 2.0, 5.0],
    );
}

#[test]
fn bumps_on_the_gpu_are_the_cores() {
    let gpu = Gpu::new().unwrap();
    let mut field = IndexField::new(Model::Logistic);
    let road = mirage_render::demo::scene("road")
        .unwrap()
        .solved()
        .unwrap();
    let mut p = road.params.clone();
    // Bumps where the sample points pass: near the camera, at 60 m and at 400 m.
    for (c, r, a) in [
        (Vector3::new(0.0, 1.0, 3.0), 2.0, 3e-4),
        (Vector3::new(0.0, 0.5, 60.0), 20.0, -2e-4),
        (Vector3::new(50.0, 2.0, 390.0), 60.0, 1e-4),
    ] {
        field.bumps.push(Bump {
            center: c,
            radius_m: r,
            amplitude: a,
        });
        p.push(a);
    }
    check(&gpu, "logistic with bumps", &field, &p, &ROAD_HEIGHTS);
}

#[test]
fn the_standard_atmosphere_on_the_gpu_is_the_cores() {
    use mirage_core::air::{IndexFormula, Light};
    use mirage_core::field::Standard;
    let gpu = Gpu::new().unwrap();
    // A hot road under an inversion, moist, in both index formulas.
    let p = [295.0, 100_800.0, 0.5, 18.0, 0.25, 6.0, 3.0, 2.0];
    for formula in [IndexFormula::Ciddor, IndexFormula::Edlen] {
        let field = IndexField::new(Model::Standard(Standard {
            light: Light {
                formula,
                ..Light::default()
            },
            ..Default::default()
        }));
        check(
            &gpu,
            &format!("standard, {formula:?}"),
            &field,
            &p,
            &[0.02, 0.15, 0.7, 2.5, 3.2, 6.0],
        );
    }
}

#[test]
fn models_over_the_round_earth_on_the_gpu_are_the_cores() {
    use mirage_core::earth::{EARTH_RADIUS_M, Earth};
    let gpu = Gpu::new().unwrap();
    let sphere = Earth::Sphere {
        radius_m: EARTH_RADIUS_M,
    };
    // A thin hot layer, where the sphere's 1.3 cm fall over 400 m shows in n and ∇n.
    let mut field = IndexField::new(Model::Logistic);
    field.earth = sphere;
    let road = mirage_render::demo::scene("road")
        .unwrap()
        .solved()
        .unwrap();
    check(
        &gpu,
        "logistic over the sphere",
        &field,
        &road.params,
        &ROAD_HEIGHTS,
    );
    let mut standard = IndexField::new(Model::Standard(mirage_core::field::Standard::default()));
    standard.earth = sphere;
    let p = [295.0, 100_800.0, 0.5, 18.0, 0.25, 6.0, 3.0, 2.0];
    check(
        &gpu,
        "standard over the sphere",
        &standard,
        &p,
        &[0.02, 0.15, 0.7, 2.5, 3.2, 6.0],
    );
}

#[test]
fn the_apm_model_through_ciddor_on_the_gpu_is_the_cores() {
    use mirage_core::air::{IndexFormula, Light};
    let gpu = Gpu::new().unwrap();
    let p = [290.0, -0.0065, 6.0, 20.0, 3.0, 12.0, 0.0, 0.4];
    for pressure in [Pressure::Hydrostatic, Pressure::Constant] {
        let mut apm = Apm::new(pressure);
        apm.light = Light {
            formula: IndexFormula::Ciddor,
            ..Light::default()
        };
        let field = IndexField::new(Model::Apm(apm));
        check(
            &gpu,
            &format!("apm through Ciddor, {pressure:?}"),
            &field,
            &p,
            &[0.02, 0.3, 1.0, 15.0, 20.0, 26.0],
        );
    }
}
