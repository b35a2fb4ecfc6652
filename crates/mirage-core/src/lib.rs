//! The numerical core of mirage: refractive-index fields, curved light paths and the
//! point-pair solver.
pub mod field;
pub mod pairs;
pub mod path;
pub mod real;
pub mod solver;
pub mod camera;
pub mod scene;
pub mod diagnostics;
