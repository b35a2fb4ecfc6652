//! Images in and out: numpy arrays of frames, warping by an STMap, EXR and image files.

use super::*;

/// Channels of `h × w` samples as one float32 `(H, W, C)` array.
pub(crate) fn interleaved<'py>(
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

/// An image `(H, W, C)` (C ≥ 3; float) as mirage's RGB.
pub(crate) fn rgb_of(image: &PyReadonlyArray3<'_, f32>) -> PyResult<Rgb> {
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
pub(crate) fn warp<'py>(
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
    if let Some(why) = mirage_render::warp::not_an_stmap(&map) {
        return Err(PyValueError::new_err(format!("stmap: not an STMap: {why}")));
    }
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
pub(crate) fn write_exr(path: PathBuf, planes: &Bound<'_, PyDict>, half: bool) -> PyResult<()> {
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
pub(crate) fn read_exr<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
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
pub(crate) fn read_image<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let img = image_io::read_image(&path).map_err(render_error)?;
    let channels = image_io::rgb_channels("", &img.pixels);
    interleaved(py, &channels, img.height, img.width)
}
