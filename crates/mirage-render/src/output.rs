//! Output files, one definition each: the image format a file name asks for, the names of a
//! frame's planes (`NAME.depth.exr`, `NAME.stmap.exr`) and of a sequence's frames, and
//! writing a rendered frame with its planes, atomically ([`crate::files`]).

use crate::files::FileError;
use crate::image_io::{self, Channel, ExrOptions, Rgb};
use crate::overlay::{self, Marker};
use crate::render::{Frame, Plane};
use crate::view::ViewTransform;
use mirage_core::camera::Camera;
use std::path::{Path, PathBuf};

/// An image format we write, by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit sRGB.
    Png,
    /// Linear 32-bit float.
    Exr,
}

impl ImageFormat {
    /// The format `path` asks for; `field` names the option or field it came from.
    pub fn of(path: &Path, field: &str) -> Result<ImageFormat, FileError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => Err(FileError::Format {
                path: path.to_path_buf(),
                field: field.to_string(),
            }),
        }
    }
}

/// Writes a linear image in the format its name asks for, a PNG through `view`.
pub fn write_image(
    path: &Path,
    image: &Rgb,
    field: &str,
    view: ViewTransform,
) -> Result<(), FileError> {
    match ImageFormat::of(path, field)? {
        ImageFormat::Png => image_io::write_png(path, image, view),
        ImageFormat::Exr => image_io::write_exr(path, image, ExrOptions::default()),
    }
}

/// How a frame's files are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameFiles {
    pub format: ImageFormat,
    pub exr: ExrOptions,
    /// One multi-layer EXR: beauty `R`, `G`, `B`, `A`, then `depth.Z` and `stmap.R`…`stmap.A`
    /// where the frame has them (Nuke's Read splits them into layers), in place of the
    /// separate plane files.
    pub layers: bool,
}

impl FrameFiles {
    /// Separate files in `format`, 32-bit EXRs.
    pub fn plain(format: ImageFormat) -> FrameFiles {
        FrameFiles {
            format,
            exr: ExrOptions::default(),
            layers: false,
        }
    }
}

/// `dir/stem.PLANE.exr` beside the image `out`: where a frame's depth or STMap goes.
pub fn plane_path(out: &Path, plane: Plane) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}.{}.exr", plane.name()))
}

/// The file for `frame` of a sequence: `####` in the name becomes the zero-padded number,
/// else `.NNNN` is inserted before the extension.
pub fn frame_path(out: &Path, frame: i64) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let renamed = match (name.find('#'), name.rfind('#')) {
        (Some(a), Some(b)) => format!(
            "{}{:0width$}{}",
            &name[..a],
            frame,
            &name[b + 1..],
            width = b - a + 1
        ),
        _ => match name.rsplit_once('.') {
            Some((stem, ext)) => format!("{stem}.{frame:04}.{ext}"),
            None => format!("{name}.{frame:04}"),
        },
    };
    out.with_file_name(renamed)
}

/// Writes a rendered frame to `out` in `format`, with the pair markers drawn in where
/// `overlay` gives them (PNG only), and its depth and STMap planes where it has them; the
/// files written come back, the image first.
pub fn write_frame(
    frame: &Frame,
    out: &Path,
    files: FrameFiles,
    overlay: Option<(&Camera, &[Marker])>,
) -> Result<Vec<PathBuf>, FileError> {
    let (w, h) = (frame.width, frame.height);
    if files.layers {
        let mut channels = image_io::rgb_channels("", &frame.color);
        channels.push(Channel::new("A", vec![1.0; w * h]));
        if let Some(depth) = &frame.depth {
            channels.push(Channel::new("depth.Z", depth.clone()));
        }
        if let Some(stmap) = &frame.stmap {
            channels.extend(image_io::stmap_channels("stmap.", stmap));
        }
        image_io::write_exr_channels(out, w, h, channels, files.exr)?;
        return Ok(vec![out.to_path_buf()]);
    }
    let image = Rgb {
        width: w,
        height: h,
        pixels: frame.color.clone(),
    };
    match (files.format, overlay) {
        (ImageFormat::Exr, _) => {
            // The same channels as a layered file's beauty: RGB and an opaque alpha.
            let mut channels = image_io::rgb_channels("", &frame.color);
            channels.push(Channel::new("A", vec![1.0; w * h]));
            image_io::write_exr_channels(out, w, h, channels, files.exr)?;
        }
        (ImageFormat::Png, None) => image_io::write_png(out, &image, frame.view)?,
        (ImageFormat::Png, Some((camera, markers))) => {
            let bytes = image_io::to_display_rgb8(frame.view, &frame.color);
            let mut img = image::RgbImage::from_raw(frame.width as u32, frame.height as u32, bytes)
                .unwrap_or_default();
            overlay::draw(&mut img, camera, markers);
            image_io::write_png8(out, frame.width, frame.height, img.as_raw())?;
        }
    }
    // `--half` is the picture's: the planes keep float (an STMap's positions to a pixel's
    // fraction at any size, depth past half's 65 504 m).
    let planes = ExrOptions { half: false };
    let mut written = vec![out.to_path_buf()];
    if let Some(depth) = &frame.depth {
        let path = plane_path(out, Plane::Depth);
        image_io::write_depth_exr(&path, w, h, depth, planes)?;
        written.push(path);
    }
    if let Some(stmap) = &frame.stmap {
        let path = plane_path(out, Plane::Stmap);
        image_io::write_stmap_exr(&path, w, h, stmap, planes)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_planes_and_frames_are_named_from_the_output() {
        let p = Path::new("out/shot.EXR");
        assert_eq!(ImageFormat::of(p, "--out"), Ok(ImageFormat::Exr));
        let e = ImageFormat::of(Path::new("a.tif"), "--out").unwrap_err();
        assert!(e.is_input());
        assert_eq!(
            e.to_string(),
            "a.tif: field `--out`: unsupported image format; use .png or .exr"
        );
        assert_eq!(plane_path(p, Plane::Depth), Path::new("out/shot.depth.exr"));
        assert_eq!(
            frame_path(Path::new("f.####.png"), 7),
            Path::new("f.0007.png")
        );
        assert_eq!(frame_path(Path::new("f.png"), 12), Path::new("f.0012.png"));
        assert_eq!(frame_path(Path::new("f"), 3), Path::new("f.0003"));
    }
}
