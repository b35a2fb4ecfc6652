//! The integrators: a classical RK4 or a Dormand–Prince 5(4) step of a [`System`], and the
//! loop that steps it until the path stops.

use super::systems::{System, finite};
use super::{Integrator, LightPath, PathSample, Stop, TraceError, TraceSettings};
use super::{bisect, event, event_fraction};
use crate::earth::Earth;
use crate::real::{Real, re3};
use nalgebra::{SVector, Vector3};

/// Dormand–Prince 5(4) tableau (the system is autonomous, so the nodes `c_i` are not needed).
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus fourth-order weights: the error estimate.
const DP_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// `k·c`: a plain factor scales the derivatives without the products a dual one would add.
#[inline]
fn scaled<T: Real, const N: usize>(k: &SVector<T, N>, c: f64) -> SVector<T, N> {
    k.map(|x| x * c)
}

/// One step of the chosen scheme from `y` (with rate `k1` there): the new state, the error
/// norm relative to the tolerance (zero for RK4), and the rate and index at the new state
/// (Dormand–Prince has them from its last stage; RK4 computes them for the next step).
fn step<T: Real, const N: usize>(
    system: &impl System<T, N>,
    y: &SVector<T, N>,
    k1: &SVector<T, N>,
    h: f64,
    integrator: &Integrator,
) -> (SVector<T, N>, f64, SVector<T, N>, T) {
    match *integrator {
        Integrator::Rk4 { .. } => {
            let k2 = system.rate(&(y + scaled(k1, h / 2.0))).0;
            let k3 = system.rate(&(y + scaled(&k2, h / 2.0))).0;
            let k4 = system.rate(&(y + scaled(&k3, h))).0;
            let y1 = y + scaled(&(k1 + scaled(&k2, 2.0) + scaled(&k3, 2.0) + k4), h / 6.0);
            let (k_next, n) = system.rate(&y1);
            (y1, 0.0, k_next, n)
        }
        Integrator::DormandPrince { tolerance, .. } => {
            let mut k: [SVector<T, N>; 7] = [*k1; 7];
            for i in 1..7 {
                let mut yi = *y;
                for (j, kj) in k.iter().enumerate().take(i) {
                    if DP_A[i][j] != 0.0 {
                        yi += scaled(kj, h * DP_A[i][j]);
                    }
                }
                if i == 6 {
                    // FSAL: the seventh stage is the fifth-order solution itself.
                    let n;
                    (k[6], n) = system.rate(&yi);
                    let err = (0..N)
                        .map(|c| {
                            let e: f64 = (0..7).map(|j| DP_E[j] * k[j][c].val()).sum::<f64>() * h;
                            e.abs() / (tolerance * (1.0 + yi[c].val().abs()))
                        })
                        .fold(0.0, f64::max);
                    return (yi, err, k[6], n);
                }
                k[i] = system.rate(&yi).0;
            }
            unreachable!("the loop returns at its seventh stage")
        }
    }
}

/// Integrates `system` from `y` (where the index is `n0`) until the path stops, or has
/// passed `target` ([`trace_toward`]).
pub(super) fn integrate<T: Real, const N: usize>(
    system: &impl System<T, N>,
    mut y: SVector<T, N>,
    n0: T,
    settings: &TraceSettings,
    earth: &Earth,
    target: Option<&Vector3<f64>>,
) -> Result<LightPath<T>, TraceError> {
    let mut s = 0.0;
    let mut samples = Vec::with_capacity(64);
    samples.push(system.sample(0.0, &y, n0));
    // The target where the system bounds the distance to it, and the squared distance to
    // it of the nearest sample so far.
    let aim = target.and_then(|t| Some((t, system.aim(t)?)));
    let near = |x: &PathSample<T>| {
        aim.as_ref()
            .map_or(f64::INFINITY, |(t, _)| (re3(&x.x) - *t).norm_squared())
    };
    let mut nearest = near(&samples[0]);
    let (mut h, max_step, max_steps) = match settings.integrator {
        Integrator::Rk4 { step_m, max_steps } => (step_m, step_m, max_steps),
        Integrator::DormandPrince {
            max_step_m,
            max_steps,
            ..
        } => (max_step_m.min(1.0), max_step_m, max_steps),
    };
    let adaptive = matches!(settings.integrator, Integrator::DormandPrince { .. });
    let mut k1 = system.rate(&y).0;
    let mut taken = 0;
    loop {
        if taken >= max_steps {
            return Ok(LightPath {
                samples,
                stop: Stop::StepLimit,
                smooth: true,
            });
        }
        let remaining = settings.s_max_m - s;
        let hs = h.min(remaining).min(max_step);
        let (y1, err, k_next, n_next) = step(system, &y, &k1, hs, &settings.integrator);
        if !finite(&y1) {
            if adaptive && hs > 1e-6 {
                h = hs * 0.2;
                continue;
            }
            return Err(TraceError::NonFinite { s_m: s });
        }
        if adaptive && err > 1.0 {
            h = hs * (0.9 * err.powf(-0.2)).max(0.2);
            continue;
        }
        taken += 1;
        let next = system.sample(s + hs, &y1, n_next);
        if let Some(stop) = event(settings, earth, &re3(&next.x)) {
            let tau = event_fraction(
                samples.last().expect("paths start with a sample"),
                &next,
                stop,
                settings,
                earth,
            );
            // The sample a step of fraction f of hs ends at, and whether it is past the event.
            let at = |f: f64| {
                let (yf, _, _, nf) = step(system, &y, &k1, f * hs, &settings.integrator);
                system.sample(s + f * hs, &yf, nf)
            };
            let past = |x: &PathSample<T>| event(settings, earth, &re3(&x.x)).is_some();
            let mut end = at(tau);
            // Where the step crossed a layer thinner than the interpolant resolves, the
            // re-taken step can still end past the event: bisect on real steps instead.
            if past(&end) {
                end = at(bisect(tau, 50, |f| past(&at(f))).0);
            }
            samples.push(end);
            return Ok(LightPath {
                samples,
                stop,
                smooth: true,
            });
        }
        nearest = nearest.min(near(&next));
        samples.push(next);
        s += hs;
        y = y1;
        k1 = k_next;
        if let Some((_, a)) = &aim
            && system.beyond(a, &y).is_some_and(|bound| bound > nearest)
        {
            return Ok(LightPath {
                samples,
                stop: Stop::Past,
                smooth: true,
            });
        }
        if remaining - hs <= 1e-9 {
            return Ok(LightPath {
                samples,
                stop: Stop::Length,
                smooth: true,
            });
        }
        if adaptive {
            let grow = if err > 0.0 { 0.9 * err.powf(-0.2) } else { 5.0 };
            h = hs * grow.clamp(0.2, 5.0);
        }
    }
}
