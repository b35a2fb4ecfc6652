//! The point-pair inverse problem (thesis §4.1): the field, the camera, the pairs and the
//! free parameters; the cost of Eq. 4.1 and its exact Jacobian through dual numbers.
//!
//! Beyond the pairs' residuals the least squares has two more kinds of rows, so that every
//! solver sees one objective:
//! - the plausibility hinges ([`crate::physical::penalty_rows`]), where limits are set:
//!   zero while the field's temperatures stay inside what real air does;
//! - the least-change rows `w·(u − u_ref)` over the solver's variables, toward the field the
//!   solve started from ([`Problem::toward`]): with a weight of a millimetre per unit, a
//!   thousandth of the pairs' own, they pick among the fields that meet the pairs the one
//!   nearest the start, and hardly move the misses (`[solver] regularization`).

use super::{SolveError, Termination};
use crate::field::IndexField;
use crate::pairs::{Closest, PointPair, closest_point};
use crate::path::{Integrator, LightPath, TraceError, TraceSettings, trace, trace_toward};
use crate::physical::{Limits, PENALTY_ROWS, ReferenceAir, penalty_rows};
use crate::real::{Dual, MAX_FREE, Real};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// The point-pair inverse problem.
#[derive(Clone, Debug)]
pub struct Problem {
    pub field: IndexField,
    pub camera: Vector3<f64>,
    pub pairs: Vec<PointPair>,
    pub settings: TraceSettings,
    /// Indices of the free parameters.
    pub free: Vec<usize>,
    /// Effective bounds of every parameter.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// Internal scaling of the parameters the solver moves linearly (effective = internal ·
    /// scale); wide positive ones it moves through their logarithm ([`Problem::to_internal`]).
    pub scale: Vec<f64>,
    /// The air a field without temperatures is read against ([`crate::physical`]).
    pub air: ReferenceAir,
    /// The plausibility limits the search keeps to (`[solver] plausible`); `None`: art may
    /// go beyond physics.
    pub limits: Option<Limits>,
    /// Weight of the least-change rows: metres of pair miss one unit of the solver's
    /// variables away from [`Problem::toward`] weighs (`[solver] regularization`); 0: none.
    pub regularization: f64,
    /// The field the least change is measured from; [`super::start`] sets it to the
    /// caller's start where it is unset.
    pub toward: Option<Vec<f64>>,
}

impl Problem {
    /// [`Termination::NothingToSolve`] where no parameter is free or no pair is placed.
    pub fn nothing_to_solve(&self) -> Option<Termination> {
        (self.free.is_empty() || self.pairs.is_empty()).then_some(Termination::NothingToSolve)
    }

    /// All of the field's parameters free, with their default bounds: the bare inverse
    /// problem, without plausibility limits or least-change rows (a scene's
    /// [`crate::scene::Scene::problem`] adds what its `[solver]` asks for).
    pub fn new(
        field: IndexField,
        camera: Vector3<f64>,
        pairs: Vec<PointPair>,
        settings: TraceSettings,
    ) -> Problem {
        let specs = field.param_specs();
        Problem {
            free: (0..specs.len()).collect(),
            lower: specs.iter().map(|s| s.lower).collect(),
            upper: specs.iter().map(|s| s.upper).collect(),
            scale: specs.iter().map(|s| s.scale).collect(),
            field,
            camera,
            pairs,
            settings,
            air: ReferenceAir::default(),
            limits: None,
            regularization: 0.0,
            toward: None,
        }
    }

    /// The top of the heights the light paths use: 1.5 times the highest pair point's or
    /// the camera's altitude, plus a metre. Generated layer heights are drawn below it and
    /// the field is read up to it ([`crate::physical`]).
    pub fn path_top(&self) -> f64 {
        let earth = &self.field.earth;
        let top = self
            .pairs
            .iter()
            .flat_map(|p| [p.source(), p.destination()])
            .map(|x| earth.altitude(&x))
            .fold(earth.altitude(&self.camera), f64::max);
        1.5 * top + 1.0
    }

    /// The rows after the pairs' residuals at the effective parameters `p`, whose solver
    /// variables are `u`: the plausibility hinges, then the least-change rows; with the
    /// largest relative excess over the limits (0 when they hold, or are not set).
    fn extra_rows<T: Real>(&self, p: &[T], u: &[T]) -> (Vec<T>, f64) {
        let mut rows = Vec::new();
        let mut violation = 0.0;
        if let Some(limits) = &self.limits {
            let (hinges, v) = penalty_rows(&self.field, p, &self.air, self.path_top(), limits);
            rows.extend(hinges);
            violation = v;
        }
        if let Some(toward) = self.toward.as_ref().filter(|_| self.regularization > 0.0) {
            let reference = self.to_internal(toward);
            rows.extend(
                u.iter()
                    .zip(reference)
                    .map(|(&x, r)| (x - r) * self.regularization),
            );
        }
        (rows, violation)
    }

    /// Rows of the residual vector that measure the fit (the pairs and the hinges), before
    /// the least-change rows: what a solver's progress and stopping tests look at.
    pub fn fit_rows(&self) -> usize {
        3 * self.pairs.len()
            + if self.limits.is_some() {
                PENALTY_ROWS
            } else {
                0
            }
    }

    /// How far `p` goes beyond the limits: the largest relative excess, 0 when every one
    /// holds or none is set.
    pub fn violation(&self, p: &[f64]) -> f64 {
        self.limits.as_ref().map_or(0.0, |limits| {
            penalty_rows(&self.field, p, &self.air, self.path_top(), limits).1
        })
    }

    /// The sum of squares of the rows after the pairs' ([`Problem::extra_rows`]) at `p`.
    pub fn extra_cost(&self, p: &[f64]) -> f64 {
        let u = self.to_internal(p);
        self.extra_rows(p, &u).0.iter().map(|x| x * x).sum()
    }

    /// The same problem on a subset of the pairs.
    pub fn with_pairs(&self, which: &[usize]) -> Problem {
        Problem {
            pairs: which.iter().map(|&i| self.pairs[i]).collect(),
            ..self.clone()
        }
    }

    /// Trace settings for pair `i`: the path need not be much longer than the pair is far
    /// (mirage paths are nearly horizontal, so arc length and distance differ little), and
    /// an adaptive path ends after [`SOLVE_MAX_STEPS`].
    fn pair_settings(&self, i: usize) -> TraceSettings {
        let pair = &self.pairs[i];
        let reach = (pair.source() - self.camera)
            .norm()
            .max((pair.destination() - self.camera).norm());
        let mut integrator = self.settings.integrator;
        if let Integrator::DormandPrince { max_steps, .. } = &mut integrator {
            *max_steps = (*max_steps).min(SOLVE_MAX_STEPS);
        }
        TraceSettings {
            s_max_m: self.settings.s_max_m.min(1.5 * reach + 10.0),
            integrator,
            ..self.settings
        }
    }

    /// The direction from the camera toward pair `i`'s destination, where its path starts.
    fn launch(&self, i: usize) -> Vector3<f64> {
        self.pairs[i].destination() - self.camera
    }

    /// The light path from the camera toward pair `i`'s destination.
    pub fn trace_pair<T: Real>(&self, p: &[T], i: usize) -> Result<LightPath<T>, TraceError> {
        trace(
            &self.field,
            p,
            &self.camera,
            &self.launch(i),
            &self.pair_settings(i),
        )
    }

    /// The closest point of every pair's path to its source, each path traced only until it
    /// has passed its source ([`trace_toward`]).
    ///
    /// Serial on purpose: a path takes ~0.1 ms, and handing the pairs to a thread pool was
    /// measured slower than tracing them in turn on the two-core machine.
    pub fn closest_points<T: Real>(&self, p: &[T]) -> Result<Vec<Closest<T>>, SolveError> {
        (0..self.pairs.len())
            .map(|i| self.closest_point_of(p, i))
            .collect()
    }

    /// [`Problem::closest_points`] of pair `i` alone.
    fn closest_point_of<T: Real>(&self, p: &[T], i: usize) -> Result<Closest<T>, SolveError> {
        let source = self.pairs[i].source();
        let path = trace_toward(
            &self.field,
            p,
            &self.camera,
            &self.launch(i),
            &self.pair_settings(i),
            &source,
        )
        .map_err(|error| SolveError::Trace { pair: i, error })?;
        Ok(closest_point(&path, &source))
    }

    /// Eq. 4.1 for every pair.
    pub fn distances(&self, p: &[f64]) -> Result<Vec<f64>, SolveError> {
        let closest = self.closest_points(p)?;
        Ok(closest
            .iter()
            .zip(&self.pairs)
            .map(|(c, pair)| c.distance(&pair.source()))
            .collect())
    }

    /// `Σ dist²` over the pairs (plus the rows after them, [`Problem::extra_cost`]), traced
    /// in turn, but only until the sum passes `cap`: then that partial sum (over `cap`, the
    /// rows after the pairs left out) is returned and the remaining pairs are not traced. A
    /// trial step or a screened start that is already worse than what it competes with
    /// need not be traced to the end.
    pub fn cost_within(&self, p: &[f64], cap: f64) -> Result<f64, SolveError> {
        let mut sum = 0.0;
        for i in 0..self.pairs.len() {
            let d = self
                .closest_point_of(p, i)?
                .distance(&self.pairs[i].source());
            sum += d * d;
            if sum > cap {
                return Ok(sum);
            }
        }
        // The rows after the pairs' last: reading the field's air is not needed where the
        // pairs alone are over the cap.
        Ok(sum + self.extra_cost(p))
    }

    /// Residual vectors (closest point minus source, 3 per pair) and the rows after them,
    /// values only.
    pub fn residual_vector(&self, p: &[f64]) -> Result<DVector<f64>, SolveError> {
        let closest = self.closest_points(p)?;
        let (extra, _) = self.extra_rows(p, &self.to_internal(p));
        Ok(DVector::from_iterator(
            3 * self.pairs.len() + extra.len(),
            closest
                .iter()
                .zip(&self.pairs)
                .flat_map(|(c, pair)| (c.point - pair.source()).data.0[0])
                .chain(extra),
        ))
    }

    /// Whether parameter `i` is solved for through its logarithm: a positive parameter whose
    /// bounds span two decades or more (the widths, `k_s`), where equal relative changes
    /// bend light alike, so that steps and generated starts treat each decade the same.
    fn logarithmic(&self, i: usize) -> bool {
        self.lower[i] > 0.0 && self.upper[i] >= 100.0 * self.lower[i]
    }

    /// The solver's variables, one per free degree of freedom.
    ///
    /// Eq. 4.3 uses its three amplitudes only through their ratios, times `k_s`: the field
    /// is `1 + Σ A_j·f_j(h)` with `A_j = k_s·n_j/Σn`. When all four are free (and the
    /// amplitudes may reach zero), the solver works on the three `A_j` instead — `n` is
    /// linear in them and none is a direction that changes nothing — and maps them back as
    /// `k_s = ΣA`, `n_j = A_j/ΣA`.
    fn variables(&self) -> Vec<Variable> {
        let amplitudes = matches!(self.field.model, crate::field::Model::Logistic)
            && [0, 1, 2, 7].iter().all(|i| self.free.contains(i))
            && (0..3).all(|i| self.lower[i] == 0.0 && self.upper[i] >= 1.0);
        self.free
            .iter()
            .filter(|&&i| !(amplitudes && i == 7))
            .map(|&i| match i {
                0..3 if amplitudes => Variable::Amplitude(i),
                _ => Variable::Param(i),
            })
            .collect()
    }

    /// How many variables the solver moves.
    pub fn dimension(&self) -> usize {
        self.variables().len()
    }

    /// The solver's variables for the effective vector `p`.
    pub fn to_internal(&self, p: &[f64]) -> Vec<f64> {
        let norm = || p[0].abs() + p[1].abs() + p[2].abs();
        self.variables()
            .into_iter()
            .map(|v| match v {
                Variable::Param(i) if self.logarithmic(i) => p[i].ln(),
                Variable::Param(i) => p[i] / self.scale[i],
                Variable::Amplitude(j) if norm() > 0.0 => {
                    p[7] * p[j].abs() / norm() / AMPLITUDE_SCALE
                }
                Variable::Amplitude(_) => 0.0,
            })
            .collect()
    }

    /// The full effective vector from the solver's variables over `base`, in any scalar
    /// (dual variables give the Jacobian in the solver's variables directly).
    pub fn effective<T: Real>(&self, u: &[T], base: &[f64]) -> Vec<T> {
        let mut p: Vec<T> = base.iter().map(|&v| T::cst(v)).collect();
        let clamp = |i: usize, v: T| {
            if v.val() < self.lower[i] {
                T::cst(self.lower[i])
            } else if v.val() > self.upper[i] {
                T::cst(self.upper[i])
            } else {
                v
            }
        };
        let mut amplitudes = None;
        for (v, &x) in self.variables().into_iter().zip(u) {
            match v {
                Variable::Param(i) if self.logarithmic(i) => p[i] = clamp(i, x.exp()),
                Variable::Param(i) => p[i] = clamp(i, x * self.scale[i]),
                Variable::Amplitude(j) => {
                    let a = amplitudes.get_or_insert([T::zero(); 3]);
                    a[j] = if x.val() > 0.0 {
                        x * AMPLITUDE_SCALE
                    } else {
                        T::zero()
                    };
                }
            }
        }
        if let Some(a) = amplitudes {
            let sum = a[0] + a[1] + a[2];
            if sum.val() > 0.0 {
                p[7] = clamp(7, sum);
                for j in 0..3 {
                    p[j] = a[j] / sum;
                }
            } else {
                // No bending at all: the weakest field the bounds allow, evenly shared.
                p[7] = T::cst(self.lower[7]);
                for pj in p.iter_mut().take(3) {
                    *pj = T::cst(1.0 / 3.0);
                }
            }
        }
        p
    }

    /// [`Problem::effective`] in plain numbers.
    pub fn from_internal(&self, u: &[f64], base: &[f64]) -> Vec<f64> {
        self.effective(u, base)
    }

    /// `∂p/∂u`: how the effective vector moves with the solver's variables at `p` (one row a
    /// parameter, one column a variable; zero rows for fixed parameters and zero columns for
    /// variables held at a bound).
    pub fn parameter_jacobian(&self, p: &[f64]) -> DMatrix<f64> {
        let (ud, pd) = self.seeded(p);
        DMatrix::from_fn(p.len(), ud.len(), |i, k| pd[i].eps[k])
    }

    /// The solver's variables at `p`, each a dual number seeded with its own derivative,
    /// and the effective vector of them (the same field as `p`; amplitudes may come back
    /// in another, equivalent scaling).
    fn seeded(&self, p: &[f64]) -> (Vec<Dual>, Vec<Dual>) {
        let ud: Vec<Dual> = (self.to_internal(p).iter().enumerate())
            .map(|(k, &v)| Dual::constant(v).derivative(k))
            .collect();
        let pd = self.effective(&ud, p);
        (ud, pd)
    }

    /// Bounds of the solver's variables.
    pub fn internal_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.variables()
            .into_iter()
            .map(|v| match v {
                Variable::Param(i) if self.logarithmic(i) => {
                    (self.lower[i].ln(), self.upper[i].ln())
                }
                Variable::Param(i) => {
                    (self.lower[i] / self.scale[i], self.upper[i] / self.scale[i])
                }
                Variable::Amplitude(_) => (0.0, self.upper[7] / AMPLITUDE_SCALE),
            })
            .unzip()
    }

    /// The solver's variables at the point `t ∈ [0, 1]ᵈ` of the box generated starts are
    /// drawn from: the bounds, except that amplitudes are spread evenly over their decades
    /// (`10⁻⁷` to `10⁻³`, where air bends light from barely to strongly) and layer heights
    /// over the heights the light paths span (up to 1.5 times the highest pair point or the
    /// camera): a layer far above every path bends none of them.
    pub fn start_point(&self, t: &[f64]) -> Vec<f64> {
        let (lo, hi) = self.internal_bounds();
        let specs = self.field.param_specs();
        let top = self.path_top();
        self.variables()
            .into_iter()
            .enumerate()
            .map(|(k, v)| match v {
                Variable::Amplitude(_) => {
                    (1e-7f64.ln() + t[k] * (1e-3f64.ln() - 1e-7f64.ln())).exp() / AMPLITUDE_SCALE
                }
                Variable::Param(i) if specs[i].height && !self.logarithmic(i) => {
                    let hi = hi[k].min(top / self.scale[i]).max(lo[k]);
                    lo[k] + t[k] * (hi - lo[k])
                }
                Variable::Param(_) => lo[k] + t[k] * (hi[k] - lo[k]),
            })
            .collect()
    }

    /// Whether `p` is a valid start: few enough free parameters and a physical field.
    pub fn check_start(&self, p: &[f64]) -> Result<(), SolveError> {
        if self.free.len() > MAX_FREE {
            return Err(SolveError::TooManyFree {
                count: self.free.len(),
            });
        }
        let b = &self.settings.bounds;
        self.field.validate(
            p,
            if self.settings.ground { 0.0 } else { b.min[1] },
            b.max[1],
        )?;
        Ok(())
    }

    /// Residual vectors (closest point minus source, 3 per pair) and their Jacobian with respect
    /// to the internal free variables. Where the closest point is interior, the Jacobian is
    /// projected normal to the path: moving along the path does not change the distance
    /// (the envelope theorem), so that part of `∂x/∂k` is not a residual change.
    pub fn residuals_and_jacobian(&self, p: &[f64]) -> Result<Linearization, SolveError> {
        let m = self.pairs.len();
        let (ud, pd) = self.seeded(p);
        let nf = ud.len();
        let (extra, violation) = self.extra_rows(&pd, &ud);
        let mut r = DVector::zeros(3 * m + extra.len());
        let mut jac = DMatrix::zeros(3 * m + extra.len(), nf);
        for (row, x) in extra.iter().enumerate() {
            r[3 * m + row] = x.re;
            for k in 0..nf {
                jac[(3 * m + row, k)] = x.eps[k];
            }
        }
        let mut dist = Vec::with_capacity(m);
        for (i, c) in self.closest_points(&pd)?.into_iter().enumerate() {
            let src = self.pairs[i].source();
            dist.push(c.distance(&src));
            let proj = if c.at_end {
                Matrix3::identity()
            } else {
                Matrix3::identity() - c.tangent * c.tangent.transpose()
            };
            for a in 0..3 {
                r[3 * i + a] = c.point[a].re - src[a];
            }
            let mut d = Matrix3xN::zeros(nf);
            for a in 0..3 {
                for k in 0..nf {
                    d[(a, k)] = c.point[a].eps[k];
                }
            }
            jac.view_mut((3 * i, 0), (3, nf)).copy_from(&(proj * d));
        }
        Ok(Linearization {
            residuals: r,
            jacobian: jac,
            distances_m: dist,
            violation,
        })
    }
}

/// Most adaptive steps of a solver's path. A path of the suite takes tens; a trial step
/// into an extreme field (an APM hot spot `e^((h_hotspot − h)/d0)` of thousands of kelvin
/// under a centimetre-thin `d0`) made the integrator crawl in millimetre steps to the scene's
/// 100 000 and cost a quarter of a second per pair. Cut short, such a path ends far from its
/// source and the trial is rejected like any worse one.
const SOLVE_MAX_STEPS: usize = 5000;

/// Internal amplitudes are `A_j / AMPLITUDE_SCALE`, so that typical ones are of order one.
const AMPLITUDE_SCALE: f64 = 1e-4;

/// One of the solver's variables ([`Problem::variables`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Variable {
    /// A free parameter, linear (over its scale) or logarithmic.
    Param(usize),
    /// The logistic model's layer amplitude `A_j = k_s·n_j/Σn`, `j` = bg, inv, hotspot.
    Amplitude(usize),
}

/// The residual vectors (and the rows after them), their Jacobian, the pair distances and
/// the excess over the limits at one parameter vector.
pub struct Linearization {
    pub residuals: DVector<f64>,
    pub jacobian: DMatrix<f64>,
    pub distances_m: Vec<f64>,
    pub violation: f64,
}

type Matrix3xN = nalgebra::Matrix3xX<f64>;
