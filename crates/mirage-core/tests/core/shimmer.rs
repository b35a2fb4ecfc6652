//! The renderer's first-order shimmer against light traced through the full field.
#![allow(clippy::unwrap_used)]

use mirage_core::field::{IndexField, Model, Turbulence};
use mirage_core::path::{Bounds, Integrator, TraceSettings, trace};
use nalgebra::Vector3;

fn settings(length: f64) -> TraceSettings {
    TraceSettings {
        integrator: Integrator::DormandPrince {
            tolerance: 1e-12,
            max_step_m: 0.05,
            max_steps: 1_000_000,
        },
        s_max_m: length,
        ground: false,
        bounds: Bounds {
            min: [-1e4; 3],
            max: [1e4; 3],
        },
    }
}

#[test]
fn first_order_displacements_match_rays_traced_through_the_shimmer() {
    // A uniform mean field (the gradient model with no gradient) and a horizontal ray 0.6 m
    // up, 150 m through shimmer of 1 m eddies fading over 1 m.
    let mean = IndexField::new(Model::Gradient);
    let p = [1.000_29, 0.0];
    let o = Vector3::new(0.0, 0.6, 0.0);
    let d = Vector3::new(0.0, 0.0, 1.0);
    let length = 150.0;
    let straight: Vec<Vector3<f64>> = (0..=150).map(|k| o + d * k as f64).collect();
    let mut worst = 0.0f64;
    let mut typical = 0.0f64;
    for (seed, time_s) in [(1, 0.0), (2, 0.3), (3, 1.1)] {
        let mut turbulence = Turbulence::new(3e-6, 1.0, [1.5, 0.0, 0.3], 1.0, seed);
        turbulence.time_s = time_s;
        let mut full = mean.clone();
        full.turbulence = Some(turbulence.clone());
        let path = trace::<f64>(&full, &p, &o, &d, &settings(length)).unwrap();
        let end = path.samples.last().unwrap().x;
        let exact = end - (o + d * length);
        let first = turbulence
            .bend(&mean.earth, &straight, 6000, 1e9)
            .at(length);
        // Across the ray (the traced end is 150 m of arc along the bent path).
        let across = |v: Vector3<f64>| v - d * v.dot(&d);
        let (e, f) = (across(exact), across(first));
        eprintln!("seed {seed}: traced {e:?}, first order {f:?}");
        worst = worst.max((e - f).norm() / e.norm());
        typical = typical.max(e.norm());
    }
    // Millimetres of shimmer at 150 m, first order within 3 % of the traced bend.
    assert!(typical > 1e-3, "{typical}");
    assert!(worst < 0.03, "{worst}");
}
