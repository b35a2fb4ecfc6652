//! Paths through constant-index layers, traced exactly.

use super::{Integrator, LightPath, PathSample, Stop, TraceError, TraceSettings};
use crate::field::IndexField;
use crate::real::{Real, cst3, re3};
use nalgebra::Vector3;

/// Exact tracing through constant-index layers: straight segments, Snell refraction
/// (the part of `v` along the interface is kept, `n1·sin ψ1 = n2·sin ψ2` from its normal) or
/// total internal reflection (the part along the normal flips) at each interface. The
/// interfaces are level surfaces of the field's [`Earth`]: planes, or shells about the
/// sphere's centre, where the kept part makes Bouguer's `n·ρ·sin ψ` constant.
pub(super) fn trace_layered<T: Real>(
    field: &IndexField,
    p: &[T],
    origin: &Vector3<f64>,
    d: &Vector3<f64>,
    interfaces: &[f64],
    settings: &TraceSettings,
) -> Result<LightPath<T>, TraceError> {
    let earth = field.earth;
    let mut layer = interfaces.partition_point(|&b| b <= earth.altitude(origin));
    let mut x: Vector3<T> = cst3(origin);
    let mut n = field.index(p, &x);
    let mut v = cst3::<T>(d) * n;
    let mut s = 0.0;
    let mut samples = vec![PathSample { s_m: 0.0, x, v, n }];
    let max_steps = match settings.integrator {
        Integrator::Rk4 { max_steps, .. } | Integrator::DormandPrince { max_steps, .. } => {
            max_steps
        }
    };
    for _ in 0..max_steps {
        let dir = v / n;
        let (xr, dr) = (re3(&x), re3(&dir));
        // Candidate ends of this straight run, as (distance, what happens there, the layer
        // entered); the distance to a level surface in `T`, so the parameters' derivatives
        // follow where the run ends.
        let mut best = (T::cst(settings.s_max_m - s), Stop::Length, None::<usize>);
        let mut consider = |t: Option<T>, what: Stop, to: Option<usize>| {
            if let Some(t) = t
                && t.val() < best.0.val()
            {
                best = (t, what, to);
            }
        };
        if layer < interfaces.len() {
            let t = earth.ray_to_level(&x, &dir, interfaces[layer], true);
            consider(t, Stop::StepLimit, Some(layer + 1));
        }
        if layer > 0 {
            let t = earth.ray_to_level(&x, &dir, interfaces[layer - 1], false);
            consider(t, Stop::StepLimit, Some(layer - 1));
        }
        if settings.ground {
            consider(earth.ray_to_level(&x, &dir, 0.0, false), Stop::Ground, None);
        }
        for i in 0..3 {
            if dr[i] != 0.0 {
                let wall = if dr[i] > 0.0 {
                    settings.bounds.max[i]
                } else {
                    settings.bounds.min[i]
                };
                let t = (wall - xr[i]) / dr[i];
                consider((t >= 0.0).then(|| T::cst(t)), Stop::Bounds, None);
            }
        }
        let (t, what, to) = best;
        x += dir * t;
        s += t.val();
        match to {
            Some(next) => {
                let n2 = p[next];
                let up = earth.up(&x);
                let along = v.dot(&up);
                let kept = v - up * along;
                let vh2 = kept.dot(&kept);
                if vh2.val() < (n2 * n2).val() {
                    let normal = (n2 * n2 - vh2).sqrt();
                    v = kept + up * if along.val() > 0.0 { normal } else { -normal };
                    n = n2;
                    layer = next;
                } else {
                    v = kept - up * along;
                }
                samples.push(PathSample { s_m: s, x, v, n });
            }
            None => {
                samples.push(PathSample { s_m: s, x, v, n });
                return Ok(LightPath {
                    samples,
                    stop: what,
                    smooth: false,
                });
            }
        }
        if !x.iter().all(|c| c.val().is_finite()) {
            return Err(TraceError::NonFinite { s_m: s });
        }
    }
    Ok(LightPath {
        samples,
        stop: Stop::StepLimit,
        smooth: false,
    })
}
