//! The field nearest a reference among those that meet the pairs: a Newton projection onto
//! the pairs' solution set, which ends every least-change solve ([`super::solve`]).
//!
//! The least-change rows ([`Problem::regularization`]) choose a point of the pairs' valley
//! near the start, but as the solver lightens and drops them the run slides along the
//! valley, by an amount that depends on how it got there. So a field that already meets its
//! pairs moved when solved again, and a shot solved frame by frame drifted along its valley
//! for dozens of frames (its first steps ten times its median one) although its pairs
//! moved evenly. The projection repeats, in the solver's variables `u`,
//!
//! `u ← u_ref + J⁺ (J (u − u_ref) − r)`,
//!
//! the point that meets the pairs' linearization at `u` and is nearest the reference `u_ref`
//! (the pseudo-inverse `J⁺` over the variables not held at a bound). Its fixed point is the
//! met field whose change from `u_ref` is normal to the valley, the locally nearest one; it
//! converges quadratically there, so a field that meets its pairs stays where it is, and
//! consecutive frames move by what their pairs ask.
//!
//! [`corrected`] takes the same Newton steps without a reference, each the least change of
//! the scene's own parameters (each weighted) that meets the pairs' linearization where it
//! stands: it brings a field the pairs nearly meet onto their solution set the shortest
//! way in the measure a shot's in-between frames are kept even by ([`crate::sequence`]).
//! In the variables `y = R u`, where `Q R = W^½ ∂p/∂u`, that change is Euclidean to first
//! order, so a step is the minimum-norm one there.
//!
//! # References
//! - A. Ben-Israel, "A Newton-Raphson method for the solution of systems of equations",
//!   J. Math. Anal. Appl. 15(2), 1966 (the Moore–Penrose inverse in Newton's method for
//!   underdetermined systems).

use super::{Problem, SolveOptions, SolveState};
use nalgebra::{DMatrix, DVector};

/// Most projection steps (and no more than `max_iterations`): each costs one traced
/// Jacobian, and from a met field two or three reach the integrator's precision.
const STEPS: usize = 10;
/// The largest relative change of a variable below which a projection step is not taken.
const SETTLED: f64 = 1e-10;
/// Singular values of `J` below this fraction of its largest are directions the pairs do not
/// see (the component of a miss along its path, a layer with no amplitude).
const RANK_CUTOFF: f64 = 1e-9;

/// Halvings of a step that would miss some pair by more than the field it starts from
/// (or than `tolerance_m`).
const HALVINGS: usize = 4;

/// The field nearest `toward` that meets the pairs of `problem` (its least-change rows
/// not used), projected from `from`: where the projection stops, with its own evaluations
/// counted; `None` where `from` cannot be traced. A step is halved up to [`HALVINGS`]
/// times while it would miss some pair by more than the field it starts from (or than
/// `options.tolerance_m`) or go further beyond the plausibility limits than `from`, and the
/// projection stops at the first step it cannot take.
pub fn nearest(
    problem: &Problem,
    from: &[f64],
    toward: &[f64],
    options: &SolveOptions,
) -> Option<SolveState> {
    let (lo, hi) = problem.internal_bounds();
    let reference = problem.to_internal(toward);
    newton(problem, from, options, |at, u, jac, r| {
        // Still at the reference and meeting the pairs to `converge_m`: the field is its own
        // nearest and stays exactly where it is (a saved solution solved again takes no step).
        if u == reference.as_slice() && at.max_distance_m() <= options.converge_m {
            return None;
        }
        projected(jac, r, u, &reference, &lo, &hi)
    })
}

/// `from` brought onto the fields that meet the pairs of `problem` by Newton steps each of
/// the least weighted change of the effective parameters (`Σ weights[i]·Δp_i²`) that meets
/// the pairs' linearization; steps halved and stopped as in [`nearest`].
pub fn corrected(
    problem: &Problem,
    from: &[f64],
    weights: &[f64],
    options: &SolveOptions,
) -> Option<SolveState> {
    let sqrt_w = DMatrix::from_diagonal(&DVector::from_iterator(
        weights.len(),
        weights.iter().map(|w| w.sqrt()),
    ));
    newton(problem, from, options, |at, u, jac, r| {
        // The change in y = R u is |W^½ Δp| to first order. A variable that does not move
        // the parameters (clamped at a bound) does not move the pairs either and is left
        // where it is; the effective vector's own clamps are the bounds, so no other is held.
        let a = &sqrt_w * problem.parameter_jacobian(&at.params);
        let moving: Vec<usize> = (0..u.len()).filter(|&j| a.column(j).norm() > 0.0).collect();
        let pick =
            |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), moving.len(), |i, k| m[(i, moving[k])]);
        let rm = pick(&a).qr().r();
        let rm_inv = rm.clone().try_inverse()?;
        let y = &rm * DVector::from_iterator(moving.len(), moving.iter().map(|&j| u[j]));
        let free = (
            vec![f64::NEG_INFINITY; y.len()],
            vec![f64::INFINITY; y.len()],
        );
        let v = projected(
            &(pick(jac) * &rm_inv),
            r,
            y.as_slice(),
            y.as_slice(),
            &free.0,
            &free.1,
        )?;
        let mut target = u.to_vec();
        for (k, x) in (rm_inv * DVector::from_vec(v)).iter().enumerate() {
            target[moving[k]] = *x;
        }
        Some(target)
    })
}

/// Newton steps from `from` toward the variables `target(at, u, J, r)` gives at each state
/// `at` (its field's variables `u`, the pairs' residuals `r` and Jacobian `J` there), each halved up to
/// [`HALVINGS`] times while it would miss some pair by more than the field it starts from
/// (or than `options.tolerance_m`) or go further beyond the plausibility limits than
/// `from`; stopped at the first step it cannot take or too small to take.
fn newton(
    problem: &Problem,
    from: &[f64],
    options: &SolveOptions,
    target: impl Fn(&SolveState, &[f64], &DMatrix<f64>, &DVector<f64>) -> Option<Vec<f64>>,
) -> Option<SolveState> {
    let problem = Problem {
        regularization: 0.0,
        ..problem.clone()
    };
    let rows = 3 * problem.pairs.len();
    let mut lin = problem.residuals_and_jacobian(from).ok()?;
    let mut at = SolveState::initial(from.to_vec(), lin.distances_m.clone(), lin.violation);
    let limit = lin.violation;
    for _ in 0..STEPS.min(options.max_iterations) {
        let u = problem.to_internal(&at.params);
        let r = lin.residuals.rows(0, rows).into_owned();
        let jac = lin.jacobian.rows(0, rows).into_owned();
        let Some(target) = target(&at, &u, &jac, &r) else {
            break;
        };
        let moved = target
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max);
        // At the fixed point: a step this small is rounding, and not taking it keeps a
        // projected field exactly where it is when projected again.
        if moved < SETTLED {
            break;
        }
        let worst = at.max_distance_m().max(options.tolerance_m);
        let within =
            |d: &[f64], violation: f64| d.iter().all(|&d| d <= worst) && violation <= limit;
        let mut step = 1.0;
        let mut next = None;
        for _ in 0..=HALVINGS {
            let trial: Vec<f64> = u
                .iter()
                .zip(&target)
                .map(|(a, b)| a + step * (b - a))
                .collect();
            let p = problem.from_internal(&trial, &at.params);
            // The full step, most often taken, is traced with its Jacobian at once; a halved
            // one is judged on plain values first, and only if taken pays for the traced
            // Jacobian (several times a plain trace) that the next step needs.
            let halved = step < 1.0;
            at.evaluations += usize::from(halved);
            let takes = problem.check_start(&p).is_ok()
                && (!halved
                    || (problem.distances(&p)).is_ok_and(|d| within(&d, problem.violation(&p))));
            if takes && let Ok(l) = problem.residuals_and_jacobian(&p) {
                at.evaluations += 1;
                if within(&l.distances_m, l.violation) {
                    next = Some((p, l));
                    break;
                }
            }
            step *= 0.5;
        }
        let Some((p, l)) = next else {
            break;
        };
        at.iterations += 1;
        at.params = p;
        at.distances_m.clone_from(&l.distances_m);
        at.violation = l.violation;
        lin = l;
    }
    Some(at)
}

/// The squared distance of `p` from `toward` in the solver's variables, which [`nearest`]
/// shortens (as the least-change rows measure it).
pub fn change(problem: &Problem, p: &[f64], toward: &[f64]) -> f64 {
    problem
        .to_internal(p)
        .iter()
        .zip(problem.to_internal(toward))
        .map(|(a, b)| (a - b).powi(2))
        .sum()
}

/// The variables that meet the linearized pairs `r + J (v − u) = 0` nearest `reference`,
/// those that would leave their bounds held at them; `None` where no variable is left free.
fn projected(
    jac: &DMatrix<f64>,
    r: &DVector<f64>,
    u: &[f64],
    reference: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> Option<Vec<f64>> {
    let n = u.len();
    let mut held: Vec<Option<f64>> = vec![None; n];
    loop {
        let free: Vec<usize> = (0..n).filter(|&j| held[j].is_none()).collect();
        if free.is_empty() {
            return None;
        }
        // J_F (v_F − ref_F) = J_F (u_F − ref_F) − r − J_H (v_H − u_H)
        let mut b = -r.clone();
        for j in 0..n {
            let shift = match held[j] {
                Some(v) => u[j] - v,
                None => u[j] - reference[j],
            };
            b += jac.column(j) * shift;
        }
        let jf = DMatrix::from_fn(jac.nrows(), free.len(), |i, k| jac[(i, free[k])]);
        let svd = jf.svd(true, true);
        let cutoff = RANK_CUTOFF * svd.singular_values.max();
        let q = svd.solve(&b, cutoff).ok()?;
        let mut v: Vec<f64> = (0..n).map(|j| held[j].unwrap_or(reference[j])).collect();
        for (k, &j) in free.iter().enumerate() {
            v[j] += q[k];
        }
        let out: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&j| v[j] < lo[j] || v[j] > hi[j])
            .collect();
        if out.is_empty() {
            return Some(v);
        }
        for j in out {
            held[j] = Some(v[j].clamp(lo[j], hi[j]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::tests::synthetic;

    /// Two pairs met exactly by `truth` (each source on the true path), all eight of the
    /// logistic model's parameters free: a six-dimensional family of fields meets them.
    fn problem(truth: &[f64]) -> Problem {
        synthetic(truth, &[[0.0, 7.0, 2500.0], [0.0, 1.0, 1500.0]])
    }

    const TRUTH: [f64; 8] = [1.0, 3.0, 0.2, 8.0, 200.0, 1.5, 0.3, 6e-4];

    /// The fraction of `d` in the row space of `jac` (by an SVD computed here): 1 where `d`
    /// is normal to the set `jac` linearizes.
    fn in_row_space(jac: &DMatrix<f64>, d: &DVector<f64>) -> f64 {
        let svd = jac.clone().svd(false, true);
        let vt = svd.v_t.unwrap();
        let big = svd.singular_values.max();
        let mut in_rows = DVector::zeros(d.len());
        for (k, &s) in svd.singular_values.iter().enumerate() {
            if s > RANK_CUTOFF * big {
                let v = vt.row(k).transpose();
                in_rows += &v * v.dot(d);
            }
        }
        in_rows.norm() / d.norm()
    }

    /// The projection from a field off the solution set toward another: the pairs met to the
    /// integrator's precision, and the change from the reference normal to the set (in the
    /// row space of the pairs' Jacobian there, Lagrange's condition for the nearest point),
    /// checked against an SVD of that Jacobian computed here.
    #[test]
    fn the_projection_meets_the_pairs_at_the_nearest_field() {
        let problem = problem(&TRUTH);
        let toward: Vec<f64> = TRUTH
            .iter()
            .zip([1.04, 0.97, 1.03, 1.01, 0.98, 1.02, 1.0, 0.99])
            .map(|(a, b)| a * b)
            .collect();
        let options = SolveOptions::default();
        let at = nearest(&problem, &TRUTH, &toward, &options).unwrap();
        assert!(at.max_distance_m() < 1e-7, "{:?}", at.distances_m);
        let lin = problem.residuals_and_jacobian(&at.params).unwrap();
        let jac = lin.jacobian.rows(0, 6).into_owned();
        let n = problem.dimension();
        let d = DVector::from_iterator(
            n,
            problem
                .to_internal(&at.params)
                .iter()
                .zip(problem.to_internal(&toward))
                .map(|(a, b)| a - b),
        );
        let normal = in_row_space(&jac, &d);
        assert!(
            normal > 1.0 - 1e-6,
            "only {normal} of the change is normal to the set"
        );
        assert!(change(&problem, &at.params, &toward) < change(&problem, &TRUTH, &toward));
    }

    /// A field a little off the solution set, corrected onto it: the pairs met, and the
    /// weighted change `W (p − from)`, carried to the solver's variables by `(∂p/∂u)ᵀ`, in
    /// the row space of the pairs' Jacobian there (Lagrange's condition for the nearest
    /// point in that measure, which the Newton steps reach to second order in the miss),
    /// checked against an SVD computed here; less weighted change than the projection in
    /// the solver's variables.
    #[test]
    fn a_correction_is_the_least_weighted_change_onto_the_pairs() {
        let problem = problem(&TRUTH);
        let off: Vec<f64> = TRUTH
            .iter()
            .zip([1.004, 0.997, 1.003, 1.001, 0.998, 1.002, 1.0, 0.999])
            .map(|(a, b)| a * b)
            .collect();
        // The amplitudes as the solver writes them (Σn = 1), the same field.
        let from = problem.from_internal(&problem.to_internal(&off), &off);
        let weights: Vec<f64> = (problem.lower.iter().zip(&problem.upper))
            .map(|(lo, hi)| (hi - lo).powi(-2))
            .collect();
        let options = SolveOptions::default();
        let at = corrected(&problem, &from, &weights, &options).unwrap();
        assert!(at.max_distance_m() < 1e-7, "{:?}", at.distances_m);
        let lin = problem.residuals_and_jacobian(&at.params).unwrap();
        let jac = lin.jacobian.rows(0, 6).into_owned();
        let d = DVector::from_iterator(
            from.len(),
            (at.params.iter().zip(&from).zip(&weights)).map(|((a, b), w)| w * (a - b)),
        );
        let g = problem.parameter_jacobian(&at.params).transpose() * d;
        let normal = in_row_space(&jac, &g);
        assert!(
            normal > 1.0 - 1e-4,
            "only {normal} of the change is normal to the set"
        );
        let weighted = |p: &[f64]| -> f64 {
            (p.iter().zip(&from).zip(&weights))
                .map(|((a, b), w)| w * (a - b).powi(2))
                .sum()
        };
        let solver = nearest(&problem, &from, &from, &options).unwrap();
        assert!(solver.max_distance_m() < 1e-7);
        assert!(weighted(&at.params) < weighted(&solver.params));
    }

    /// A field that meets its pairs, projected toward itself, stays where it is: a re-solve
    /// of a solution, or a frame whose pairs did not move, does not move the field.
    #[test]
    fn a_met_field_projected_toward_itself_stays() {
        let problem = problem(&TRUTH);
        let at = nearest(&problem, &TRUTH, &TRUTH, &SolveOptions::default()).unwrap();
        // In the solver's variables: the amplitudes come back in their own scaling.
        let moved = change(&problem, &at.params, &TRUTH).sqrt();
        assert!(moved < 1e-9, "moved by {moved:e}: {:?}", at.params);
    }
}
