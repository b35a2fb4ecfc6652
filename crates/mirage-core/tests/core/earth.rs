//! Light over a round Earth: exact geometry in a uniform medium, Bouguer's invariant in a
//! spherically stratified one, and terrestrial and astronomical refraction through the US
//! Standard Atmosphere against independent figures.
#![allow(clippy::unwrap_used)]

use mirage_core::air::{IndexFormula, Light};
use mirage_core::earth::{EARTH_RADIUS_M, Earth};
use mirage_core::field::{IndexField, Model, Standard};
use mirage_core::path::{Bounds, Integrator, TraceSettings, trace};
use nalgebra::Vector3;

const R: f64 = EARTH_RADIUS_M;
const SPHERE: Earth = Earth::Sphere { radius_m: R };

fn settings(s_max_m: f64, reach_m: f64, tolerance: f64, max_step_m: f64) -> TraceSettings {
    TraceSettings {
        integrator: Integrator::DormandPrince {
            tolerance,
            max_step_m,
            max_steps: 1_000_000,
        },
        s_max_m,
        ground: true,
        bounds: Bounds {
            min: [-reach_m, -reach_m, -reach_m],
            max: [reach_m, reach_m, reach_m],
        },
    }
}

/// The standard atmosphere, dry, no mirage terms, over the sphere.
fn standard(formula: IndexFormula, nm: f64, t0: f64) -> (IndexField, Vec<f64>) {
    let mut field = IndexField::new(Model::Standard(Standard {
        light: Light {
            formula,
            wavelength_nm: nm,
            co2_ppm: 450.0,
        },
        ..Default::default()
    }));
    field.earth = SPHERE;
    (field, vec![t0, 101_325.0, 0.0, 0.0, 0.5, 0.0, 100.0, 20.0])
}

#[test]
fn a_horizontal_ray_in_a_uniform_medium_rises_as_the_sphere_falls_away() {
    let mut field = IndexField::new(Model::Gradient);
    field.earth = SPHERE;
    let p = [1.000_29, 0.0];
    let h0 = 2.0;
    let path = trace::<f64>(
        &field,
        &p,
        &Vector3::new(0.0, h0, 0.0),
        &Vector3::new(0.0, 0.0, 1.0),
        &settings(50_000.0, 1e6, 1e-10, 2000.0),
    )
    .unwrap();
    assert!(path.samples.last().unwrap().s_m > 49_000.0);
    for s in &path.samples {
        let a = SPHERE
            .up(&Vector3::new(0.0, h0, 0.0))
            .angle(&SPHERE.up(&s.x));
        let exact = (R + h0) / a.cos() - R;
        let h: f64 = SPHERE.altitude(&s.x);
        assert!(
            (h - exact).abs() < 1e-6,
            "at {} m: {h} against {exact}",
            s.s_m
        );
    }
}

/// `field` with a bump of zero amplitude: the same `n`, but traced in the full 3D state
/// rather than the reduced one of a stratified field.
fn in_full(field: &IndexField, p: &[f64]) -> (IndexField, Vec<f64>) {
    let mut full = field.clone();
    full.bumps.push(mirage_core::field::Bump {
        center: Vector3::new(0.0, -1e5, 0.0),
        radius_m: 1.0,
        amplitude: 0.0,
    });
    (full, p.iter().copied().chain([0.0]).collect())
}

#[test]
fn bougers_invariant_holds_in_a_spherically_stratified_field() {
    // In the full 3D state, where nothing builds the invariant in (the reduced state does).
    let (field, p) = standard(IndexFormula::Ciddor, 550.0, 288.15);
    let (field, p) = in_full(&field, &p);
    for e_deg in [-0.2f64, 0.0, 0.5, 3.0] {
        let e = e_deg.to_radians();
        let path = trace::<f64>(
            &field,
            &p,
            &Vector3::new(0.0, 10.0, 0.0),
            &Vector3::new(0.0, e.sin(), e.cos()),
            &settings(200_000.0, 1e6, 1e-12, 2000.0),
        )
        .unwrap();
        // n·r·sin ψ = |(x − c) × v| with v = n·(unit tangent).
        let invariant =
            |x: &Vector3<f64>, v: &Vector3<f64>| Vector3::new(x.x, x.y + R, x.z).cross(v).norm();
        let first = invariant(&path.samples[0].x, &path.samples[0].v);
        let worst = path
            .samples
            .iter()
            .map(|s| (invariant(&s.x, &s.v) / first - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "elevation {e_deg}°: relative drift {worst:e}");
    }
}

#[test]
fn terrestrial_refraction_bends_a_horizontal_ray_with_k_near_0_17() {
    // A cross-check against atm-refraction 0.6.1 (Edlén at 530 nm, T0 = 288.0 K), to ~1 %.
    let (field, p) = standard(IndexFormula::Edlen, 530.0, 288.0);
    let path = trace::<f64>(
        &field,
        &p,
        &Vector3::new(0.0, 1.7, 0.0),
        &Vector3::new(0.0, 0.0, 1.0),
        &settings(10_500.0, 1e6, 1e-12, 100.0),
    )
    .unwrap();
    for (d, drop) in [
        (1000.0, 0.0134),
        (2000.0, 0.0535),
        (5000.0, 0.334),
        (10_000.0, 1.336),
    ] {
        // The ray's height in the flat frame where it is d out, against the straight line
        // y = 1.7 (its chord through the samples is fine enough at these steps).
        let k = path.samples.partition_point(|s| s.x.z < d);
        let (a, b) = (&path.samples[k - 1], &path.samples[k]);
        let t = (d - a.x.z) / (b.x.z - a.x.z);
        let y = a.x.y + t * (b.x.y - a.x.y);
        let got = 1.7 - y;
        assert!(
            (got / drop - 1.0).abs() < 0.015,
            "{d} m: {got} m below, cross-check {drop} m"
        );
        let k_eff = 2.0 * R * got / (d * d);
        assert!((k_eff - 0.17).abs() < 0.01, "k = {k_eff}");
    }
}

/// Astronomical refraction at zenith distance `z0` from sea level by quadrature of the
/// refraction integral `∫ −(dn/dr)·p / (n·√(n²r² − p²)) dr`, `p = n0·r0·sin z0`, with
/// `r = r0 + u²` taking out the horizon's square-root singularity.
fn refraction_integral(field: &IndexField, p: &[f64], z0: f64) -> f64 {
    let n_at = |r: f64| field.altitude_index::<f64>(p, r - R);
    let (n0, _) = n_at(R);
    let k = n0 * R * z0.sin();
    let u_max = (200_000.0f64).sqrt();
    let steps = 200_000;
    let f = |u: f64| {
        let r = R + u * u;
        let (n, dn) = n_at(r);
        let q = (n * r).powi(2) - k * k;
        if q <= 0.0 {
            // r = r0 at the horizon: the limit of 2u/√q, by its expansion.
            let d = 2.0 * n0 * R * (n0 + dn * R);
            return -dn * k / n0 * 2.0 / d.sqrt();
        }
        -dn * k / (n * q.sqrt()) * 2.0 * u
    };
    let h = u_max / steps as f64;
    (0..=steps)
        .map(|i| {
            let w = if i == 0 || i == steps {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(i as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0
}

#[test]
fn astronomical_refraction_matches_the_refraction_integral() {
    let (field, p) = standard(IndexFormula::Ciddor, 550.0, 288.15);
    for z0_deg in [90.0f64, 80.0, 45.0] {
        let z0 = z0_deg.to_radians();
        let e = std::f64::consts::FRAC_PI_2 - z0;
        let d = Vector3::new(0.0, e.sin(), e.cos());
        let path = trace::<f64>(
            &field,
            &p,
            &Vector3::new(0.0, 0.0, 0.0),
            &d,
            &settings(2_000_000.0, 3e6, 1e-11, 50_000.0),
        )
        .unwrap();
        let last = path.samples.last().unwrap();
        let bend = last.tangent().angle(&d);
        let integral = refraction_integral(&field, &p, z0);
        eprintln!(
            "z0 {z0_deg}°: traced {:.2}′, integral {:.2}′, {} steps",
            bend.to_degrees() * 60.0,
            integral.to_degrees() * 60.0,
            path.samples.len()
        );
        assert!(
            SPHERE.altitude(&last.x) > 150_000.0,
            "the ray left the atmosphere"
        );
        assert!(
            (bend / integral - 1.0).abs() < 0.005,
            "{bend} against {integral}"
        );
    }
    // The horizon: Pulkovo's 32′58″ at 15 °C, 1013.25 hPa, dry, within 2 %.
    let horizon = refraction_integral(&field, &p, std::f64::consts::FRAC_PI_2).to_degrees() * 60.0;
    assert!(
        (horizon / (32.0 + 58.0 / 60.0) - 1.0).abs() < 0.02,
        "{horizon}′"
    );
}

#[test]
fn the_reduced_spherical_state_traces_the_full_states_path() {
    let (field, p) = standard(IndexFormula::Ciddor, 550.0, 288.15);
    let (full, pf) = in_full(&field, &p);
    // Down to the ground, and up and away, from on and off the axis.
    for (origin, e_deg, azimuth) in [
        (Vector3::new(0.0, 1.7, 0.0), -0.05f64, 0.0f64),
        (Vector3::new(300.0, 40.0, -200.0), 0.3, 0.7),
        (Vector3::new(0.0, 5.0, 0.0), 8.0, 2.0),
    ] {
        let (e, a) = (e_deg.to_radians(), azimuth);
        let d = Vector3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos());
        let set = settings(60_000.0, 1e6, 1e-12, 500.0);
        let reduced = trace::<f64>(&field, &p, &origin, &d, &set).unwrap();
        let traced = trace::<f64>(&full, &pf, &origin, &d, &set).unwrap();
        assert_eq!(reduced.stop, traced.stop, "{origin:?} {e_deg}°");
        let (a, b) = (
            reduced.samples.last().unwrap(),
            traced.samples.last().unwrap(),
        );
        let apart = (a.x - b.x).norm();
        assert!(
            apart < 1e-4 && (a.s_m - b.s_m).abs() < 1e-3,
            "{origin:?} {e_deg}°: ends {apart} m apart after {} and {} m",
            a.s_m,
            b.s_m
        );
    }
}
