//! `mirage._mirage`: the Python extension over the headless core and renderer (no GUI, no
//! GPU). The Python-facing names and docstrings are in `mirage/_mirage.pyi`; this file maps
//! them onto `mirage_core` and `mirage_render`, with numpy arrays in and out (`numpy`, the
//! PyO3 project's bindings of the NumPy C-API).
//!
//! - `scene`: `Scene` (reading, parameters, pairs and segments, solving, tracing, the field
//!   at points), `Pair`, `Path`.
//! - `solution`: `Solution` and each pair's `PairResult`.
//! - `frames`: rendering a frame of a shot (`mirage_render::shot`) off the GIL, and a task's
//!   frames written as `mirage render --frames` writes them (`render_frame_files`).
//! - `images`: numpy arrays of frames, `warp`, EXR and image files.
//! - here: the errors Python sees, and the module.
//!
//! Crates: `pyo3` (the bindings, abi3 for CPython ≥ 3.9), `numpy`; `serde_json` and `toml`
//! carry a dict to a scene as the file's tables.
#![warn(clippy::too_many_lines)]

use mirage_core::pairs::PointPair;
use mirage_core::report::{ReportError, SolutionReport, Solved, solve_scene};
use mirage_core::scene::{NamedPair, Scene as CoreScene, SceneError as CoreSceneError};
use mirage_core::sightlines::{fan_settings, sightlines};
use mirage_core::solver::Method;
use mirage_render::image_io::{self, Channel, ExrOptions, Rgb, StMap};
use mirage_render::output::{FrameFiles, ImageFormat, frame_path, write_frame};
use mirage_render::render::{Aovs, Frame};
use mirage_render::shot::{FrameJob, Request, Shot, ShotError, render_frame};
use nalgebra::Vector3;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pyo3::create_exception!(
    _mirage,
    SceneError,
    PyValueError,
    "A scene (or a value set on one) that mirage refuses; `path`, `line`, `column` and `field` say where."
);
pyo3::create_exception!(
    _mirage,
    RenderError,
    PyRuntimeError,
    "A render, an image or a file that failed."
);

/// A [`CoreSceneError`] as `mirage.SceneError`, with its location as attributes and the
/// command line's message as `str(e)`.
fn scene_error(py: Python<'_>, e: CoreSceneError) -> PyErr {
    // A value set from Python has no line in the file: the field says where.
    let text = if e.line == 0 {
        format!("{}: `{}`: {}", e.file, e.field, e.message)
    } else {
        e.to_string()
    };
    let err = SceneError::new_err(text);
    let value = err.value(py);
    let line = (e.line > 0).then_some(e.line);
    let column = (e.column > 0).then_some(e.column);
    let set = || -> PyResult<()> {
        value.setattr("path", &e.file)?;
        value.setattr("line", line)?;
        value.setattr("column", column)?;
        value.setattr("field", &e.field)?;
        Ok(())
    };
    set().err().unwrap_or(err)
}

fn render_error(e: impl ToString) -> PyErr {
    RenderError::new_err(e.to_string())
}

mod frames;
mod images;
mod scene;
mod solution;

use frames::*;
use images::*;
use scene::*;
use solution::*;

/// A solve that gave no report: a `ValueError` where it could not start.
fn unsolved(e: ReportError) -> PyErr {
    match e {
        ReportError::Solve(e) => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A request a shot refuses, naming the keyword argument.
fn refused(e: ShotError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

#[pymodule]
fn _mirage(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("RenderError", m.py().get_type::<RenderError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<Pair>()?;
    m.add_class::<PairResult>()?;
    m.add_class::<Solution>()?;
    m.add_class::<Path_>()?;
    m.add_function(wrap_pyfunction!(refractive_index, m)?)?;
    m.add_function(wrap_pyfunction!(index_gradient, m)?)?;
    m.add_function(wrap_pyfunction!(warp, m)?)?;
    m.add_function(wrap_pyfunction!(write_exr, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(read_exr, m)?)?;
    m.add_function(wrap_pyfunction!(render_frame_files, m)?)?;
    Ok(())
}
