//! `mirage._mirage`: the Python extension over the headless core and renderer (no GUI, no
//! GPU). The Python-facing names and docstrings are in `mirage/_mirage.pyi`; this file maps
//! them onto `mirage_core` and `mirage_render`, with numpy arrays in and out (`numpy`, the
//! PyO3 project's bindings of the NumPy C-API).
//!
//! Crates: `pyo3` (the bindings, abi3 for CPython ≥ 3.9), `numpy`.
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

/// A point pair: the object at `source` must appear at `destination` (an anchor where they
/// are equal).
#[pyclass(module = "mirage", from_py_object)]
#[derive(Clone)]
struct Pair {
    #[pyo3(get, set)]
    source: [f64; 3],
    #[pyo3(get, set)]
    destination: [f64; 3],
    #[pyo3(get, set)]
    name: Option<String>,
}

#[pymethods]
impl Pair {
    #[new]
    #[pyo3(signature = (source, destination, name=None))]
    fn new(source: [f64; 3], destination: [f64; 3], name: Option<String>) -> Pair {
        Pair {
            source,
            destination,
            name,
        }
    }

    /// Whether source and destination coincide.
    #[getter]
    fn anchor(&self) -> bool {
        self.source == self.destination
    }

    fn __repr__(&self) -> String {
        format!(
            "Pair(source={:?}, destination={:?}, name={:?})",
            self.source, self.destination, self.name
        )
    }
}

/// One pair's outcome in a [`Solution`].
#[pyclass(module = "mirage", get_all)]
#[derive(Clone)]
struct PairResult {
    index: usize,
    name: Option<String>,
    anchor: bool,
    residual_m: f64,
    residual_px: f64,
    met: bool,
}

/// A finished solve: the same report `mirage solve --json` prints.
#[pyclass(module = "mirage")]
struct Solution {
    report: SolutionReport,
}

#[pymethods]
impl Solution {
    /// Effective parameter values by name.
    /// The frame of a shot this solution is (`Scene.solve_frames`), else `None`.
    #[getter]
    fn frame(&self) -> Option<i64> {
        self.report.frame
    }

    #[getter]
    fn params(&self) -> BTreeMap<String, f64> {
        self.report.params.clone()
    }
    #[getter]
    fn converged(&self) -> bool {
        self.report.converged
    }
    #[getter]
    fn max_residual_m(&self) -> f64 {
        self.report.max_residual_m
    }
    #[getter]
    fn pairs(&self) -> Vec<PairResult> {
        self.report
            .diagnosis
            .pairs
            .iter()
            .map(|p| PairResult {
                index: p.index,
                name: p.name.clone(),
                anchor: p.anchor,
                residual_m: p.residual_m,
                residual_px: p.residual_px,
                met: p.met,
            })
            .collect()
    }
    #[getter]
    fn unreachable(&self) -> Vec<usize> {
        self.report.diagnosis.unreachable.clone()
    }
    #[getter]
    fn conflicts(&self) -> Vec<[usize; 2]> {
        self.report.diagnosis.conflicts.clone()
    }
    #[getter]
    fn unresolved(&self) -> Vec<usize> {
        self.report.diagnosis.unresolved.clone()
    }
    #[getter]
    fn messages(&self) -> Vec<String> {
        self.report.diagnosis.messages.clone()
    }
    #[getter]
    fn solve_ms(&self) -> f64 {
        self.report.solve_ms
    }
    /// Why the search stopped: `"converged"`, `"stalled"`, `"time_limit"`, …
    #[getter]
    fn termination(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.report.termination)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }
    /// What ended the work: `"met"`, `"work"` (the budget: the same on any machine) or
    /// `"time"` (the wall-clock safety net: the field then depends on the machine).
    #[getter]
    fn stopped_by(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.report.stopped_by)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }
    /// The field model solved for (under `model = "auto"`, the one it chose:
    /// `"standard, 2 inversions"`).
    #[getter]
    fn model(&self) -> String {
        self.report.model_label()
    }
    /// The field read as temperatures (`surface_excess_k`, …, `plausible`, `binding`).
    #[getter]
    fn physical<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.report.physical)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
    /// The command line's JSON for this solve (`mirage solve --json`).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.report)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    fn __repr__(&self) -> String {
        format!(
            "Solution(converged={}, max_residual_m={:.3e}, termination={:?})",
            self.report.converged, self.report.max_residual_m, self.report.termination
        )
    }
}

/// A traced light path.
#[pyclass(name = "Path", module = "mirage")]
struct Path_ {
    #[pyo3(get)]
    kind: String,
    #[pyo3(get)]
    pair: Option<usize>,
    points: Vec<[f64; 3]>,
}

#[pymethods]
impl Path_ {
    /// The path's points, numpy float64 `(N, 3)`.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows3(py, &self.points)
    }
    fn __repr__(&self) -> String {
        format!(
            "Path(kind={:?}, pair={:?}, points={})",
            self.kind,
            self.pair,
            self.points.len()
        )
    }
}

fn rows3<'py>(py: Python<'py>, points: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    Array2::from_shape_vec((points.len(), 3), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 3)))
        .into_pyarray(py)
}

/// Points `(N, 3)` from a numpy array.
fn points_of(points: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vector3<f64>>> {
    let a = points.as_array();
    if a.ncols() != 3 {
        return Err(PyValueError::new_err(format!(
            "points must have shape (N, 3), got (N, {})",
            a.ncols()
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

/// A scene: camera, air, pairs, world.
#[pyclass(module = "mirage")]
#[derive(Clone)]
struct Scene {
    inner: CoreScene,
    /// Where the scene was read from, for errors on values set later.
    origin: String,
    base_dir: PathBuf,
}

impl Scene {
    /// The parameter vector `params` (a dict of effective values by name) asks for, over the
    /// scene's own.
    fn params_vector(
        &self,
        py: Python<'_>,
        params: Option<BTreeMap<String, f64>>,
    ) -> PyResult<Vec<f64>> {
        let Some(values) = params else {
            return Ok(self.inner.params.clone());
        };
        let mut scene = self.inner.clone();
        scene
            .set_params(&values, "params")
            .map_err(|e| scene_error(py, e))?;
        Ok(scene.params)
    }

    /// The render a call asks for: the scene at `params`, the camera (`camera` by name, at
    /// `frame` of its path) at `size`, the frame's time, samples and planes — checked as the
    /// command line checks its flags.
    #[allow(clippy::too_many_arguments)]
    /// The shot `request` asks of the scene at `params` (default: the scene's).
    fn shot(
        &self,
        py: Python<'_>,
        params: Option<BTreeMap<String, f64>>,
        request: &Request,
    ) -> PyResult<Shot> {
        Shot::new(self.at(py, params)?, request).map_err(refused)
    }

    /// A copy of the scene at parameters `params`.
    fn at(&self, py: Python<'_>, params: Option<BTreeMap<String, f64>>) -> PyResult<CoreScene> {
        let mut scene = self.inner.clone();
        scene.params = self.params_vector(py, params)?;
        Ok(scene)
    }
}

#[pymethods]
impl Scene {
    /// Reads and checks a scene file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        let inner = CoreScene::load(&path).map_err(|e| scene_error(py, e))?;
        Ok(Scene {
            inner,
            origin: path.display().to_string(),
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        })
    }

    /// Parses scene text; `base_dir` resolves its relative paths (default: the working
    /// directory).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(py: Python<'_>, text: &str, base_dir: Option<PathBuf>) -> PyResult<Scene> {
        let base_dir = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let inner =
            CoreScene::parse(text, "<string>", &base_dir).map_err(|e| scene_error(py, e))?;
        Ok(Scene {
            inner,
            origin: "<string>".into(),
            base_dir,
        })
    }

    /// The scene as TOML, with its current parameters and pairs.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The field model's name.
    #[getter]
    fn model(&self) -> &'static str {
        self.inner.field.model.name()
    }

    /// Effective parameter values by name.
    #[getter]
    fn params(&self) -> BTreeMap<String, f64> {
        mirage_core::report::named_params(&self.inner, &self.inner.params)
    }

    #[setter]
    fn set_params(&mut self, py: Python<'_>, values: BTreeMap<String, f64>) -> PyResult<()> {
        self.inner
            .set_params(&values, &self.origin)
            .map_err(|e| scene_error(py, e))
    }

    /// The pairs, anchors where source and destination are equal.
    #[getter]
    fn pairs(&self) -> Vec<Pair> {
        self.inner
            .pairs
            .iter()
            .map(|p| Pair {
                source: p.pair.source,
                destination: p.pair.destination,
                name: p.name.clone(),
            })
            .collect()
    }

    /// The scene's segment pairs (`[[segments]]`), each a dict: `name`, `source` and
    /// `destination` (each its two ends, metres) and `samples`.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .segments
            .iter()
            .map(|g| {
                let d = PyDict::new(py);
                d.set_item("name", g.name.clone())?;
                d.set_item("source", g.source.to_vec())?;
                d.set_item("destination", g.destination.to_vec())?;
                d.set_item("samples", g.samples)?;
                Ok(d)
            })
            .collect()
    }

    /// Replaces the pairs, checked as the scene file's are (inside the world, above the
    /// ground, in front of the camera).
    #[setter]
    fn set_pairs(&mut self, py: Python<'_>, pairs: Vec<Pair>) -> PyResult<()> {
        let mut scene = self.inner.clone();
        scene.pairs = pairs
            .into_iter()
            .map(|p| {
                NamedPair::metric(
                    p.name,
                    PointPair {
                        source: p.source,
                        destination: p.destination,
                    },
                )
            })
            .collect();
        // The file's own checks, on the scene as it would be saved; an error names the
        // pair's field, not a line of that text (the file on disk has no such line).
        let checked =
            CoreScene::parse(&scene.to_toml(), &self.origin, &self.base_dir).map_err(|e| {
                scene_error(
                    py,
                    CoreSceneError {
                        line: 0,
                        column: 0,
                        ..e
                    },
                )
            })?;
        self.inner.pairs = checked.pairs;
        self.inner.source = checked.source;
        Ok(())
    }

    /// Solves for the field parameters that bend each pair's line of sight through its
    /// source, from `params` (default: the scene's).
    #[pyo3(signature = (solver="lm", time_limit_ms=None, params=None))]
    fn solve(
        &self,
        py: Python<'_>,
        solver: &str,
        time_limit_ms: Option<f64>,
        params: Option<BTreeMap<String, f64>>,
    ) -> PyResult<Solution> {
        let scene = self.at(py, params)?;
        let mut options = scene.solver;
        options.method = match solver {
            "lm" => Method::Lm,
            "bobyqa" => Method::Bobyqa,
            other => {
                return Err(PyValueError::new_err(format!(
                    "solver `{other}` is not one of lm, bobyqa"
                )));
            }
        };
        if let Some(ms) = time_limit_ms {
            if !(ms.is_finite() && ms > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "time_limit_ms must be a positive number, got {ms}"
                )));
            }
            options.time_limit_ms = ms;
        }
        let name = self.origin.clone();
        let solved: Result<Solved, ReportError> =
            py.detach(|| solve_scene(&scene, &name, &options));
        match solved {
            Ok(s) => Ok(Solution { report: s.report }),
            Err(e) => Err(unsolved(e)),
        }
    }

    /// Frames `first`–`last` of a keyed shot solved as `mirage solve --frames` does, each
    /// from its neighbour's field (`mirage_core::sequence`): one solution a frame, its
    /// `frame` set; the same fields whatever range is asked.
    fn solve_frames(&self, py: Python<'_>, first: i64, last: i64) -> PyResult<Vec<Solution>> {
        if first > last || last - first > 1_000_000 {
            return Err(PyValueError::new_err(format!(
                "frames {first}–{last} are not a range: give first ≤ last"
            )));
        }
        let scene = self.inner.clone();
        let name = self.origin.clone();
        let solved = py.detach(|| mirage_core::sequence::solve_frames(&scene, &name, first..=last));
        match solved {
            Ok(s) => Ok(s
                .into_iter()
                .map(|s| Solution { report: s.report })
                .collect()),
            Err(e) => Err(unsolved(e)),
        }
    }

    /// The light path of every pair (`"light"`) and its line of sight (`"sight"`), and `rays`
    /// rays fanned over the view's height (`"fan"`), at `params` (default: the scene's).
    #[pyo3(signature = (params=None, rays=0))]
    fn trace(
        &self,
        py: Python<'_>,
        params: Option<BTreeMap<String, f64>>,
        rays: usize,
    ) -> PyResult<Vec<Path_>> {
        let scene = self.at(py, params)?;
        py.detach(|| trace_scene(&scene, rays))
    }

    /// Renders the view through the air at `params` (default: the scene's): `"rgba"`
    /// float32 `(H, W, 4)` scene-linear, and with `aovs=("depth", "stmap")` `"depth"`
    /// `(H, W)` and `"stmap"` `(H, W, 4)`, the values the command line's EXR planes hold.
    #[pyo3(signature = (width=None, height=None, spp=None, straight=false, aovs=Vec::new(), params=None, frame=None, camera=None, progress=None, dispersion=false))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
        spp: Option<u32>,
        straight: bool,
        aovs: Vec<String>,
        params: Option<BTreeMap<String, f64>>,
        frame: Option<i64>,
        camera: Option<String>,
        progress: Option<Py<PyAny>>,
        dispersion: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let request = Request {
            camera,
            width,
            height,
            spp,
            straight,
            dispersion,
            planes: planes(&aovs)?,
        };
        let job = self.shot(py, params, &request)?.frame(frame);
        let frame = render(py, &job, progress)?;
        let out = PyDict::new(py);
        let (w, h) = (frame.width, frame.height);
        let mut rgba = image_io::rgb_channels("", &frame.color);
        rgba.push(Channel::new("A", vec![1.0; w * h]));
        out.set_item("rgba", interleaved(py, &rgba, h, w)?)?;
        if let Some(depth) = &frame.depth {
            let a = Array2::from_shape_vec((h, w), depth.clone()).map_err(render_error)?;
            out.set_item("depth", a.into_pyarray(py))?;
        }
        if let Some(stmap) = &frame.stmap {
            out.set_item(
                "stmap",
                interleaved(py, &image_io::stmap_channels("", stmap), h, w)?,
            )?;
        }
        Ok(out)
    }

    /// Straight pinhole pixel coordinates `(N, 2)` (x right, y down, pixel centres at +0.5)
    /// of world points `(N, 3)` in the scene camera (at `frame` of its camera path or
    /// track); NaN for points behind it.
    #[pyo3(signature = (points, frame=None))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        frame: Option<i64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts = points_of(&points)?;
        let camera = match frame {
            Some(f) => self.inner.frame_view(self.inner.camera, f).0,
            None => self.inner.camera,
        };
        let flat: Vec<f64> = pts
            .iter()
            .flat_map(|p| camera.project(p).unwrap_or([f64::NAN, f64::NAN]))
            .collect();
        Ok(Array2::from_shape_vec((pts.len(), 2), flat)
            .map_err(render_error)?
            .into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, model={:?}, pairs={})",
            self.origin,
            self.inner.field.model.name(),
            self.inner.pairs.len()
        )
    }
}

/// `aovs=` as the planes a render writes.
fn planes(aovs: &[String]) -> PyResult<Aovs> {
    let mut planes = Aovs::default();
    for a in aovs {
        match a.as_str() {
            "depth" => planes.depth = true,
            "stmap" => planes.stmap = true,
            other => {
                return Err(PyValueError::new_err(format!(
                    "aov `{other}` is not one of depth, stmap"
                )));
            }
        }
    }
    Ok(planes)
}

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

/// Renders `job` ([`render_frame`]) off the GIL: `progress(done, total)` gets rows, and
/// Ctrl-C (a pending `KeyboardInterrupt`) stops the render within a few rows and is raised.
fn render(py: Python<'_>, job: &FrameJob, progress: Option<Py<PyAny>>) -> PyResult<Frame> {
    let world = mirage_render::scene_world::world(&job.scene).map_err(render_error)?;
    let cancel = AtomicBool::new(false);
    let frame = interruptible(py, &cancel, || {
        let report = |done: usize, rows: usize| {
            if let Some(cb) = &progress {
                Python::attach(|py| {
                    let _ = cb.call1(py, (done, rows));
                });
            }
        };
        render_frame(job, &world, &report, &cancel)
    })?;
    frame.ok_or_else(|| render_error("the render was cancelled"))
}

/// Runs `job` off the GIL on a thread of its own while this one looks for Ctrl-C every
/// 20 ms; one sets `cancel` (which the job watches) and is raised once the job returns.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    job: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let done = AtomicBool::new(false);
    let (out, interrupt) = py.detach(|| {
        std::thread::scope(|scope| {
            let handle = scope.spawn(|| {
                let out = job();
                done.store(true, Ordering::Release);
                out
            });
            let mut interrupt = None;
            while !done.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(20));
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                    break;
                }
            }
            (handle.join(), interrupt)
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    out.map_err(|_| PyRuntimeError::new_err("the render panicked"))
}

/// Renders frames `frames` of the scene file `scene_path` into the files `mirage render
/// --frames A-B --out OUT` writes (`OUT`'s `####` or a `.NNNN` before the extension names
/// the frame, planes beside it), through the same code: with `solve=True` the frames solved
/// as a sequence (`--solve`), with `params=` a saved solution or a sequence's solutions
/// (`--params`); returns the images' paths.
#[pyfunction]
#[pyo3(signature = (scene_path, frames, out, width=None, height=None, spp=None, straight=false, aovs=Vec::new(), dispersion=false, solve=false, params=None))]
#[allow(clippy::too_many_arguments)]
fn render_frame_files(
    py: Python<'_>,
    scene_path: PathBuf,
    frames: Vec<i64>,
    out: PathBuf,
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
    straight: bool,
    aovs: Vec<String>,
    dispersion: bool,
    solve: bool,
    params: Option<PathBuf>,
) -> PyResult<Vec<String>> {
    let (Some(&a), Some(&b)) = (frames.iter().min(), frames.iter().max()) else {
        return Ok(Vec::new());
    };
    if solve && params.is_some() {
        return Err(PyValueError::new_err(
            "solve and params: give one (solve=True solves the frames, params= reads them)",
        ));
    }
    let scene = Scene::load(py, scene_path)?;
    let format = ImageFormat::of(&out, "out").map_err(render_error)?;
    let request = Request {
        width,
        height,
        spp,
        straight,
        dispersion,
        planes: planes(&aovs)?,
        ..Request::default()
    };
    let mut shot = Shot::new(scene.inner.clone(), &request).map_err(refused)?;
    if let Some(file) = &params {
        let name = file.display().to_string();
        let text = std::fs::read_to_string(file)
            .map_err(|e| render_error(format!("{name}: cannot read: {e}")))?;
        match mirage_core::scene::frame_params_from_json(&text, &name)
            .map_err(|e| scene_error(py, e))?
        {
            Some(saved) => shot
                .take_fields(&saved, frames.iter().copied(), &name)
                .map_err(|e| scene_error(py, e))?,
            None => {
                let values = mirage_core::scene::params_from_json(&text, &name)
                    .map_err(|e| scene_error(py, e))?;
                shot.scene
                    .set_params(&values, &name)
                    .map_err(|e| scene_error(py, e))?;
            }
        }
    } else if solve {
        let name = scene.origin.clone();
        py.detach(|| shot.solve_frames(&name, a..=b))
            .map_err(unsolved)?;
    }
    if let Some(missing) = shot.missing_plate(frames.iter().copied()) {
        return Err(render_error(missing));
    }
    let mut paths = Vec::new();
    for f in frames {
        let image = render(py, &shot.frame(Some(f)), None)?;
        let path = frame_path(&out, f);
        write_frame(&image, &path, FrameFiles::plain(format), None).map_err(render_error)?;
        paths.push(path.display().to_string());
    }
    Ok(paths)
}

/// Every pair's light path and line of sight, and `rays` rays fanned over the view's height
/// ([`mirage_core::sightlines`], as `mirage trace` draws them).
fn trace_scene(scene: &CoreScene, rays: usize) -> PyResult<Vec<Path_>> {
    let lines = sightlines(scene, rays, &fan_settings(scene))
        .map_err(|(i, e)| render_error(format!("pair {i}: {e}")))?;
    Ok(lines
        .into_iter()
        .map(|s| Path_ {
            kind: s.kind.name().to_string(),
            pair: s.pair,
            points: s.points,
        })
        .collect())
}

/// Channels of `h × w` samples as one float32 `(H, W, C)` array.
fn interleaved<'py>(
    py: Python<'py>,
    channels: &[Channel],
    h: usize,
    w: usize,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let c = channels.len();
    let mut flat = Vec::with_capacity(h * w * c);
    for i in 0..h * w {
        flat.extend(channels.iter().map(|ch| ch.samples[i]));
    }
    Ok(Array3::from_shape_vec((h, w, c), flat)
        .map_err(render_error)?
        .into_pyarray(py))
}

/// `f` of `scene`'s field at `params` (default: the scene's) at each of `points` `(N, 3)`.
fn field_at<T>(
    py: Python<'_>,
    scene: &Scene,
    points: &PyReadonlyArray2<'_, f64>,
    params: Option<BTreeMap<String, f64>>,
    f: impl Fn(&mirage_core::field::IndexField, &[f64], &Vector3<f64>) -> T,
) -> PyResult<Vec<T>> {
    let p = scene.params_vector(py, params)?;
    Ok(points_of(points)?
        .iter()
        .map(|x| f(&scene.inner.field, &p, x))
        .collect())
}

/// `n` at world points `(N, 3)` of `scene`'s field at `params` (default: the scene's).
#[pyfunction]
#[pyo3(signature = (scene, points, params=None))]
fn refractive_index<'py>(
    py: Python<'py>,
    scene: &Scene,
    points: PyReadonlyArray2<'_, f64>,
    params: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n = field_at(py, scene, &points, params, |field, p, x| field.index(p, x))?;
    Ok(Array1::from_vec(n).into_pyarray(py))
}

/// `∇n` `(N, 3)` at world points `(N, 3)`, as [`refractive_index`].
#[pyfunction]
#[pyo3(signature = (scene, points, params=None))]
fn index_gradient<'py>(
    py: Python<'py>,
    scene: &Scene,
    points: PyReadonlyArray2<'_, f64>,
    params: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let g = field_at(py, scene, &points, params, |field, p, x| {
        <[f64; 3]>::from(field.index_and_gradient(p, x).1)
    })?;
    Ok(rows3(py, &g))
}

/// An image `(H, W, C)` (C ≥ 3; float) as mirage's RGB.
fn rgb_of(image: &PyReadonlyArray3<'_, f32>) -> PyResult<Rgb> {
    let a = image.as_array();
    let (h, w, c) = a.dim();
    if c < 3 {
        return Err(PyValueError::new_err(format!(
            "image must have shape (H, W, 3) or (H, W, 4), got (H, W, {c})"
        )));
    }
    let pixels = (0..h)
        .flat_map(|y| (0..w).map(move |x| (y, x)))
        .map(|(y, x)| [a[[y, x, 0]], a[[y, x, 1]], a[[y, x, 2]]])
        .collect();
    Ok(Rgb {
        width: w,
        height: h,
        pixels,
    })
}

/// `image` `(H, W, 3|4)` float32 warped by `stmap` `(H, W, 4)` (R = u, G = v, A = where
/// defined), bilinear, as `mirage warp`: RGBA float32, alpha 0 where the map is undefined.
/// A map of another size than the image is refused unless `resample`.
#[pyfunction]
#[pyo3(signature = (image, stmap, resample=false))]
fn warp<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'_, f32>,
    stmap: PyReadonlyArray3<'_, f32>,
    resample: bool,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let plate = rgb_of(&image)?;
    let m = stmap.as_array();
    let (h, w, c) = m.dim();
    if c < 2 {
        return Err(PyValueError::new_err("stmap must have shape (H, W, 4)"));
    }
    let uv = (0..h)
        .flat_map(|y| (0..w).map(move |x| (y, x)))
        .map(|(y, x)| {
            let defined = c < 4 || m[[y, x, 3]] > 0.0;
            defined.then(|| [m[[y, x, 0]], m[[y, x, 1]]])
        })
        .collect();
    let map = StMap {
        width: w,
        height: h,
        uv,
    };
    if let Some(why) = mirage_render::warp::size_mismatch(&plate, &map).filter(|_| !resample) {
        return Err(PyValueError::new_err(format!(
            "stmap: {why} (resample=True)"
        )));
    }
    let (out, inside) = mirage_render::warp::warp(&plate, &map);
    let mut channels = image_io::rgb_channels("", &out.pixels);
    channels.push(Channel::new(
        "A",
        inside.iter().map(|&i| if i { 1.0 } else { 0.0 }).collect(),
    ));
    interleaved(py, &channels, out.height, out.width)
}

/// Writes `planes` (a dict of float32 arrays: `"rgba"` or `"rgb"` `(H, W, 3|4)`, `"depth"`
/// `(H, W)`, `"stmap"` `(H, W, 4)`) as one OpenEXR file, atomically; `half` stores 16-bit
/// floats.
#[pyfunction]
#[pyo3(signature = (path, planes, half=false))]
fn write_exr(path: PathBuf, planes: &Bound<'_, PyDict>, half: bool) -> PyResult<()> {
    let mut channels = Vec::new();
    let mut size: Option<(usize, usize)> = None;
    let mut check = |h: usize, w: usize| -> PyResult<()> {
        match size {
            Some(s) if s != (h, w) => Err(PyValueError::new_err(format!(
                "planes differ in size: {s:?} and {:?}",
                (h, w)
            ))),
            _ => {
                size = Some((h, w));
                Ok(())
            }
        }
    };
    for (key, value) in planes.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "rgba" | "rgb" | "stmap" => {
                let a: PyReadonlyArray3<'_, f32> = value.extract()?;
                let a = a.as_array();
                let (h, w, c) = a.dim();
                check(h, w)?;
                let names: &[&str] = if key == "stmap" {
                    &["stmap.R", "stmap.G", "stmap.B", "stmap.A"]
                } else {
                    &["R", "G", "B", "A"]
                };
                for (k, name) in names.iter().enumerate().take(c.min(4)) {
                    channels.push(Channel::new(
                        name,
                        a.slice(numpy::ndarray::s![.., .., k])
                            .iter()
                            .copied()
                            .collect(),
                    ));
                }
            }
            "depth" => {
                let a: PyReadonlyArray2<'_, f32> = value.extract()?;
                let a = a.as_array();
                let (h, w) = a.dim();
                check(h, w)?;
                channels.push(Channel::new("depth.Z", a.iter().copied().collect()));
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "plane `{other}` is not one of rgba, rgb, depth, stmap"
                )));
            }
        }
    }
    let Some((h, w)) = size else {
        return Err(PyValueError::new_err("no planes to write"));
    };
    if channels
        .iter()
        .any(|c| c.samples.iter().any(|v| !v.is_finite()))
    {
        return Err(PyValueError::new_err(
            "a plane holds a NaN or an infinity; nothing was written",
        ));
    }
    image_io::write_exr_channels(&path, w, h, channels, ExrOptions { half }).map_err(render_error)
}

/// Every channel of an OpenEXR file as a dict of float32 `(H, W)` arrays by channel name
/// (`"R"`, `"depth.Z"`, `"stmap.A"`, …): what `write_exr` and the command line write.
#[pyfunction]
fn read_exr<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let (w, h, channels) = image_io::read_exr_channels(&path).map_err(render_error)?;
    let out = PyDict::new(py);
    for c in channels {
        let a = Array2::from_shape_vec((h, w), c.samples).map_err(render_error)?;
        out.set_item(c.name, a.into_pyarray(py))?;
    }
    Ok(out)
}

/// Reads an image (OpenEXR, PNG, JPEG, Radiance HDR) as float32 linear RGB `(H, W, 3)`.
#[pyfunction]
fn read_image<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let img = image_io::read_image(&path).map_err(render_error)?;
    let channels = image_io::rgb_channels("", &img.pixels);
    interleaved(py, &channels, img.height, img.width)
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
