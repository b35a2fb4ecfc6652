//! Rendering: a frame of a shot through `mirage_render::shot`, off the GIL and stoppable
//! by Ctrl-C, and a task's frames written as `mirage render --frames` writes them.

use super::*;

/// `aovs=` as the planes a render writes.
pub(crate) fn planes(aovs: &[String]) -> PyResult<Aovs> {
    Aovs::named(aovs).map_err(PyValueError::new_err)
}

/// Renders `job` ([`render_frame`]) off the GIL: `progress(done, total)` gets rows, and
/// Ctrl-C (a pending `KeyboardInterrupt`) stops the render within a few rows and is raised.
pub(crate) fn render(
    py: Python<'_>,
    job: &FrameJob,
    progress: Option<Py<PyAny>>,
) -> PyResult<Frame> {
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
pub(crate) fn interruptible<T: Send>(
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
pub(crate) fn render_frame_files(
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
