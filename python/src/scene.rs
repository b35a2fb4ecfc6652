//! `mirage.Scene` and the pairs and paths it hands out: reading, solving, tracing, the field
//! at points.

use super::*;

/// A point pair: the object at `source` must appear at `destination` (an anchor where they
/// are equal).
#[pyclass(module = "mirage", from_py_object)]
#[derive(Clone)]
pub(crate) struct Pair {
    #[pyo3(get, set)]
    pub(crate) source: [f64; 3],
    #[pyo3(get, set)]
    pub(crate) destination: [f64; 3],
    #[pyo3(get, set)]
    pub(crate) name: Option<String>,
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

/// A traced light path.
#[pyclass(name = "Path", module = "mirage")]
pub(crate) struct Path_ {
    #[pyo3(get)]
    pub(crate) kind: String,
    #[pyo3(get)]
    pub(crate) pair: Option<usize>,
    pub(crate) points: Vec<[f64; 3]>,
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

pub(crate) fn rows3<'py>(py: Python<'py>, points: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    Array2::from_shape_vec((points.len(), 3), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 3)))
        .into_pyarray(py)
}

/// Points `(N, 3)` from a numpy array.
pub(crate) fn points_of(points: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vector3<f64>>> {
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
pub(crate) struct Scene {
    pub(crate) inner: CoreScene,
    /// Where the scene was read from, for errors on values set later.
    pub(crate) origin: String,
    pub(crate) base_dir: PathBuf,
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
    pub(crate) fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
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

    /// A scene from a dict of the scene file's tables and keys (`{"camera": {...},
    /// "atmosphere": {"model": "logistic"}, "pairs": [{...}]}`), checked as a file is: a
    /// bad value gets the file's field and message, without a line.
    #[staticmethod]
    #[pyo3(signature = (data, base_dir=None))]
    fn from_dict(
        py: Python<'_>,
        data: &Bound<'_, PyDict>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Scene> {
        let base_dir = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let json: String = py
            .import("json")?
            .call_method1("dumps", (data,))?
            .extract()?;
        let table: toml::Table = serde_json::from_str(&json)
            .map_err(|e| PyValueError::new_err(format!("not a scene: {e}")))?;
        let inner =
            CoreScene::from_data(&table, "<dict>", &base_dir).map_err(|e| scene_error(py, e))?;
        Ok(Scene {
            inner,
            origin: "<dict>".into(),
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
        options.method = mirage_core::names::named(&Method::NAMES, "solver", solver)
            .map_err(PyValueError::new_err)?;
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

/// Every pair's light path and line of sight, and `rays` rays fanned over the view's height
/// ([`mirage_core::sightlines`], as `mirage trace` draws them).
pub(crate) fn trace_scene(scene: &CoreScene, rays: usize) -> PyResult<Vec<Path_>> {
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

/// `f` of `scene`'s field at `params` (default: the scene's) at each of `points` `(N, 3)`.
pub(crate) fn field_at<T>(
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
pub(crate) fn refractive_index<'py>(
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
pub(crate) fn index_gradient<'py>(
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
