//! The numerical core of mirage: refractive-index fields, curved light paths and the
//! point-pair solver of Choi 2017 ("Artistic Editing for Mirage Image Generation"), taken
//! further.
//!
//! # Conventions
//! - Lengths in metres, angles in degrees only where a name says so (`fov_y_deg`).
//! - World space is right-handed with `y` up: `y` is the altitude `h`, and the ground plane,
//!   when a scene has one, is `y = 0`.
//! - Field parameters are always the *effective* values that enter the model equations (for
//!   the logistic model, the values of thesis Eq. 4.3 directly). The thesis's optimizer
//!   scaling (`a_bg`×10, `a_inv`×0.1, `a_hotspot`×0.3, `k_s`×0.003) lives only inside the
//!   solvers, as [`field::ParamSpec::scale`]; files and JSON never see it.
//! - Light paths are parametrized by arc length: `|v| = n` (see [`path`]).
//!
//! # Map
//! - [`field`]: [`field::IndexField`], `n(x)` and `∇n(x)` of the logistic (Eq. 4.3), APM
//!   (Eq. 4.2), profile, layered (Berger 1990) and constant-gradient models plus localized 3D
//!   bumps, generic over [`real::Real`] so derivatives come from forward-mode AD.
//! - [`path`]: [`path::trace`], the ray equation by RK4 or Dormand–Prince 5(4) — in stratified
//!   fields on the reduced state of the ray's vertical plane (`n·cos e` conserved) — Snell
//!   tracing for layers, into a [`path::LightPath`].
//! - [`jet`]: [`jet::Jet`], the fixed-size dual number the solver differentiates paths in.
//! - [`pairs`]: [`pairs::PointPair`] and the distance of Eq. 4.1.
//! - [`solver`]: [`solver::Problem`] and the stepwise solvers: Levenberg–Marquardt under the
//!   multi-start global strategy ([`solver::Global`]), BOBYQA; the least-change rows.
//! - [`diagnostics`]: per-pair residuals in metres and pixels; unmet pairs either proved
//!   impossible (`unreachable`, `conflicts`) or `unresolved` by the search, and the
//!   plausibility limits that hold a solve back.
//! - [`physical`]: a field read as temperatures (surface excess, steepest gradient,
//!   inversion; Gladstone–Dale against reference air where the model has none), and the
//!   plausibility limits the solver keeps to.
//! - [`report`]: a solve as `mirage solve` reports it — the solution JSON, the text report —
//!   shared by the command line and the Python package.
//! - [`suite`]: scenes solvable by construction from random truth fields, for measuring the
//!   solver (`examples/solve-suite.rs`, `tests/core/suite.rs`).
//! - [`directives`]: the iconic mirages (Fata Morgana, looming, towering, stooping, sinking,
//!   hull-down restored, the road's double image) as an artist writes them, from known
//!   plausible fields (`examples/directives-suite.rs`).
//! - [`plate`]: a photograph as the scene: its camera from the horizon row, and the proxy
//!   (ground, backdrop, cards) that places pairs given in pixels.
//! - [`camera`], [`scene`]: the pinhole camera and the TOML scene format.
//! - [`sightlines`]: what a light-trace view draws — pairs' paths, lines of sight, a fan.
//! - [`keys`]: keyframe tracks (linear, Catmull–Rom) for pairs, segments and parameters.
//! - [`sequence`]: a shot's frames solved in order, each from its neighbour's field.
//! - [`track`]: camera tracks from other tools, one pose per frame: Nuke's `.chan` and glTF
//!   camera nodes with their animation (`[camera] from_chan`, `from_gltf`).
//!
//! # Equations
//! Each implementation of a thesis equation carries its tag (`Eq. 4.x`, or `§4.2` for the
//! unnumbered ray equation) in a comment, Rust and WGSL alike:
//!
//! | thesis | what | where |
//! |---|---|---|
//! | §4.2 | ray equation `dv/ds = ∇n`, `dx/ds = v/n` | `mirage-core/src/path/systems.rs` (`Free`, `Planar`); `mirage-gpu/src/ray.wgsl` (`rate`, `rk4`) |
//! | Eq. 4.1 | `dist_i = inf_s ‖x(s) − x_src‖` and the cost `Σ dist_i` | `mirage-core/src/pairs.rs` (`closest_point`); `mirage-core/src/solver/mod.rs` (`Cost`); `mirage-core/src/solver/problem.rs` (residuals) |
//! | Eq. 4.2 | APM temperature `T(h)` | `mirage-core/src/field/apm.rs`; `mirage-gpu/src/field.wgsl` (`altitude`) |
//! | Eq. 4.3 | logistic approximation `n(h)` | `mirage-core/src/field/logistic.rs`; `mirage-gpu/src/field.wgsl` (`logistic`, `altitude`) |
//!
//! ```
//! use mirage_core::scene::Scene;
//! use mirage_core::solver::solve;
//! let text = r#"
//! [camera]
//! position = [0.0, 2.0, 0.0]
//! look_at = [0.0, 4.0, 3000.0]
//! fov_y_deg = 3.0
//! width = 1280
//! height = 720
//! [atmosphere]
//! model = "logistic"
//! [atmosphere.params]
//! n_inv = 1.0
//! h_ciso = 8.0
//! a_inv = 2.0
//! [[pairs]]
//! source = [0.0, 6.0, 3000.0]
//! destination = [0.0, 14.0, 3000.0]
//! "#;
//! let scene = Scene::parse(text, "doc.toml", std::path::Path::new(".")).unwrap();
//! let solution = solve(scene.problem(), &scene.params, &scene.solver).unwrap();
//! assert!(solution.state.max_distance_m() < 1e-3);
//! ```
//!
//! # Crates
//! `nalgebra` (small vectors and the LM linear solves), `num-dual` (the dual-number trait
//! the physics is written against, and nested duals for height slopes; the solver's own
//! dual vector is [`jet::Jet`], hand-written because num-dual's optional derivative part
//! made the Jacobian traces 1.7–2× slower), `bobyqa` (a maintained pure-Rust port of PRIMA's BOBYQA),
//! `toml`/`serde` (scene files with spans for error locations), `csv` (profiles), `thiserror`,
//! `rayon` (the global strategy's parallel runs and start screening), `sobol` (Joe–Kuo
//! direction numbers for the generated starts), `imagesize` (a plate's size from its file's header, without decoding it), `gltf`
//! (camera nodes and their animation from a shot's glTF, as the renderer reads its meshes), `rand`/`rand_pcg` (the suite's reproducible
//! random scenes: PCG64 is specified, so a seed means the same scene on every platform).
//! The field models, the integrators and the solver logic are hand-written: they are the
//! product.

pub mod air;
pub mod camera;
pub mod diagnostics;
pub mod directives;
pub mod earth;
pub mod field;
pub mod jet;
pub mod keys;
pub mod names;
pub mod pairs;
pub mod path;
pub mod physical;
pub mod plate;
pub mod real;
pub mod report;
pub mod scene;
pub mod sequence;
pub mod sightlines;
pub mod solver;
pub mod suite;
pub mod track;
