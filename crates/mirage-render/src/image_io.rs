//! Image files: 8-bit sRGB PNG (`image`), linear float OpenEXR (`exr`), depth and STMap
//! planes, and reading plates and STMaps back. Every write goes to a temporary file in the
//! target's folder that is renamed into place, so no half-written image is ever left.

use crate::files::{FileError, atomically};
use crate::view::{ViewTransform, display8, srgb_to_linear};
use std::path::Path;

/// An image in memory: linear RGB, row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 3]>,
}

/// Linear to sRGB-encoded byte (values are clamped to [0, 1]; NaN becomes 0).
pub fn linear_to_srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Scene-linear pixels as display RGBA bytes (opaque) through `view`, as GPUs and egui
/// take them.
pub fn to_display_rgba8(view: ViewTransform, pixels: &[[f32; 3]]) -> Vec<u8> {
    pixels
        .iter()
        .flat_map(|p| display8(view, *p).into_iter().chain([255]))
        .collect()
}

/// Scene-linear pixels as display RGB bytes through `view` (NaN shows as 0).
pub fn to_display_rgb8(view: ViewTransform, pixels: &[[f32; 3]]) -> Vec<u8> {
    pixels
        .iter()
        .flat_map(|p| display8(view, p.map(|c| if c.is_nan() { 0.0 } else { c })))
        .collect()
}

fn check_finite(path: &Path, values: impl Iterator<Item = f32>) -> Result<(), FileError> {
    let mut values = values;
    if values.any(|v| v.is_nan()) {
        return Err(FileError::NotANumber {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// Writes an 8-bit sRGB PNG of a scene-linear image through `view`.
pub fn write_png(path: &Path, image: &Rgb, view: ViewTransform) -> Result<(), FileError> {
    check_finite(path, image.pixels.iter().flatten().copied())?;
    let bytes = to_display_rgb8(view, &image.pixels);
    write_png8(path, image.width, image.height, &bytes)
}

/// Writes 8-bit RGB bytes as PNG.
pub fn write_png8(path: &Path, width: usize, height: usize, bytes: &[u8]) -> Result<(), FileError> {
    atomically(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            bytes,
            width as u32,
            height as u32,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| FileError::write(path, e))
    })
}

/// How OpenEXR files are written. Every file is ZIP-compressed (16 scanlines a block, as
/// Nuke and the OpenEXR tools write it); `half` stores the picture's channels (those of no
/// layer: `R`, `G`, `B`, `A`) as 16-bit floats instead of 32-bit, clamped to half's ±65 504;
/// a rendered frame's planes are written with it off ([`crate::output::write_frame`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExrOptions {
    pub half: bool,
}

/// One named channel of an OpenEXR file, row-major from the top-left.
pub struct Channel {
    pub name: String,
    pub samples: Vec<f32>,
}

impl Channel {
    pub fn new(name: &str, samples: Vec<f32>) -> Channel {
        Channel {
            name: name.to_string(),
            samples,
        }
    }
}

/// The channels of linear RGB: `R`, `G`, `B`, with `prefix` (e.g. `"stmap."`) before each.
pub fn rgb_channels(prefix: &str, pixels: &[[f32; 3]]) -> Vec<Channel> {
    ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            Channel::new(
                &format!("{prefix}{c}"),
                pixels.iter().map(|p| p[k]).collect(),
            )
        })
        .collect()
}

/// The channels of an STMap: `R = u`, `G = v`, `B = 0`, `A = 1` where the map is defined and
/// all zero where it is not, named with `prefix`.
pub fn stmap_channels(prefix: &str, stmap: &[Option<[f32; 2]>]) -> Vec<Channel> {
    let part = |f: fn(&Option<[f32; 2]>) -> f32| stmap.iter().map(f).collect();
    vec![
        Channel::new(&format!("{prefix}R"), part(|p| p.map_or(0.0, |q| q[0]))),
        Channel::new(&format!("{prefix}G"), part(|p| p.map_or(0.0, |q| q[1]))),
        Channel::new(&format!("{prefix}B"), vec![0.0; stmap.len()]),
        Channel::new(&format!("{prefix}A"), part(|p| p.map_or(0.0, |_| 1.0))),
    ]
}

/// Writes `channels` (each `width × height` samples) as one OpenEXR layer.
pub fn write_exr_channels(
    path: &Path,
    width: usize,
    height: usize,
    channels: Vec<Channel>,
    options: ExrOptions,
) -> Result<(), FileError> {
    use exr::prelude::*;
    check_finite(
        path,
        channels.iter().flat_map(|c| c.samples.iter().copied()),
    )?;
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|c| {
            // Half is for the picture; a layer's planes (`depth.Z`, `stmap.R`) stay float.
            let samples = if options.half && !c.name.contains('.') {
                // Beyond half's range (the sky's depth), its largest finite value, not ∞.
                let max = f16::MAX.to_f32();
                FlatSamples::F16(
                    c.samples
                        .into_iter()
                        .map(|v| f16::from_f32(v.clamp(-max, max)))
                        .collect(),
                )
            } else {
                FlatSamples::F32(c.samples)
            };
            AnyChannel::new(c.name.as_str(), samples)
        })
        .collect();
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (width, height),
        LayerAttributes::default(),
        encoding,
        AnyChannels::sort(list),
    );
    atomically(path, |tmp| {
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| FileError::write(path, e))
    })
}

/// Writes frames of scene-linear RGB (all `width × height`) through `view` as an animated
/// PNG (APNG, shown by every current browser) at `fps`, looping.
pub fn write_apng(
    path: &Path,
    width: usize,
    height: usize,
    frames: &[Vec<[f32; 3]>],
    fps: f64,
    view: ViewTransform,
) -> Result<(), FileError> {
    check_finite(path, frames.iter().flatten().flatten().copied())?;
    let fail = |e: png::EncodingError| FileError::write(path, e);
    atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| FileError::write(path, e))?;
        let mut encoder =
            png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_animated(frames.len() as u32, 0).map_err(fail)?;
        let delay = (1000.0 / fps).round().clamp(1.0, 65_535.0) as u16;
        encoder.set_frame_delay(delay, 1000).map_err(fail)?;
        let mut writer = encoder.write_header().map_err(fail)?;
        for frame in frames {
            writer
                .write_image_data(&to_display_rgb8(view, frame))
                .map_err(fail)?;
        }
        writer.finish().map_err(fail)
    })
}

/// Writes linear RGB as an OpenEXR (`R`, `G`, `B`).
pub fn write_exr(path: &Path, image: &Rgb, options: ExrOptions) -> Result<(), FileError> {
    write_exr_channels(
        path,
        image.width,
        image.height,
        rgb_channels("", &image.pixels),
        options,
    )
}

/// Writes a depth plane as a one-channel (`Z`) OpenEXR.
pub fn write_depth_exr(
    path: &Path,
    width: usize,
    height: usize,
    depth: &[f32],
    options: ExrOptions,
) -> Result<(), FileError> {
    write_exr_channels(
        path,
        width,
        height,
        vec![Channel::new("Z", depth.to_vec())],
        options,
    )
}

/// Writes an STMap as an OpenEXR ([`stmap_channels`] without a prefix).
pub fn write_stmap_exr(
    path: &Path,
    width: usize,
    height: usize,
    stmap: &[Option<[f32; 2]>],
    options: ExrOptions,
) -> Result<(), FileError> {
    write_exr_channels(path, width, height, stmap_channels("", stmap), options)
}

/// Reads an image as linear RGB: OpenEXR and Radiance HDR as stored, PNG/JPEG decoded from
/// sRGB.
pub fn read_image(path: &Path) -> Result<Rgb, FileError> {
    if is_exr(path) {
        let (w, h, px) = read_exr_rgba(path)?;
        return Ok(Rgb {
            width: w,
            height: h,
            pixels: px.into_iter().map(|p| [p[0], p[1], p[2]]).collect(),
        });
    }
    let img = image::open(path).map_err(|e| FileError::read(path, e))?;
    if matches!(
        img,
        image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_)
    ) {
        // Radiance HDR: linear floats as stored.
        let img = img.into_rgb32f();
        return Ok(Rgb {
            width: img.width() as usize,
            height: img.height() as usize,
            pixels: img.pixels().map(|p| p.0).collect(),
        });
    }
    let img = img.to_rgb8();
    Ok(Rgb {
        width: img.width() as usize,
        height: img.height() as usize,
        pixels: img.pixels().map(|p| p.0.map(srgb_to_linear)).collect(),
    })
}

/// Every channel of an OpenEXR file's first layer as `f32` (half and unsigned samples
/// converted), row-major from the top-left, with the layer's width and height.
pub fn read_exr_channels(path: &Path) -> Result<(usize, usize, Vec<Channel>), FileError> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| FileError::read(path, e))?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let channels = layer
        .channel_data
        .list
        .into_iter()
        .map(|c| Channel::new(&c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok((w, h, channels))
}

/// An STMap in memory (see [`crate::warp`] for the convention).
#[derive(Clone, Debug, PartialEq)]
pub struct StMap {
    pub width: usize,
    pub height: usize,
    /// Row-major from the top-left; `None` where undefined.
    pub uv: Vec<Option<[f32; 2]>>,
}

/// Reads an STMap: an OpenEXR with float (half or full) `R` = u and `G` = v, `A = 0` marking
/// undefined pixels. Anything else is refused: 8- or 16-bit images cannot hold sub-pixel
/// positions, and a photograph read as a map warps to garbage.
pub fn read_stmap(path: &Path) -> Result<StMap, FileError> {
    if !is_exr(path) {
        return Err(FileError::read(
            path,
            "field `--stmap`: an STMap is a float OpenEXR (R = u, G = v, A = 0 where undefined), \
             as `mirage render --aov stmap` writes it; this is not an .exr file",
        ));
    }
    let meta =
        exr::meta::MetaData::read_from_file(path, false).map_err(|e| FileError::read(path, e))?;
    let channels = &meta
        .headers
        .first()
        .ok_or_else(|| FileError::read(path, "the EXR has no layer"))?
        .channels
        .list;
    for name in ["R", "G"] {
        match channels.iter().find(|c| c.name.to_string() == name) {
            Some(c) if c.sample_type != exr::meta::attribute::SampleType::U32 => {}
            Some(_) => {
                return Err(FileError::read(
                    path,
                    format!(
                        "field `--stmap`: channel {name} holds integers; an STMap's R and G are floats"
                    ),
                ));
            }
            None => {
                return Err(FileError::read(
                    path,
                    format!("field `--stmap`: no channel {name}; an STMap has R = u and G = v"),
                ));
            }
        }
    }
    let (w, h, px) = read_exr_rgba(path)?;
    let uv = px
        .into_iter()
        .map(|p| (p[3] > 0.0 && p[0].is_finite() && p[1].is_finite()).then_some([p[0], p[1]]))
        .collect();
    Ok(StMap {
        width: w,
        height: h,
        uv,
    })
}

fn is_exr(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

fn read_exr_rgba(path: &Path) -> Result<(usize, usize, Vec<[f32; 4]>), FileError> {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                vec![[0.0f32, 0.0, 0.0, 1.0]; res.width() * res.height()],
            )
        },
        |(w, px), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b, a]
        },
    )
    .map_err(|e| FileError::read(path, e))?;
    let (w, px) = image.layer_data.channel_data.pixels;
    let h = px.len() / w.max(1);
    Ok((w, h, px))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_and_png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let img = Rgb {
            width: 3,
            height: 2,
            pixels: vec![
                [0.0, 0.5, 1.0],
                [2.0, 0.25, 0.1],
                [0.2; 3],
                [0.9; 3],
                [0.0; 3],
                [1.0; 3],
            ],
        };
        let exr = dir.path().join("a.exr");
        write_exr(&exr, &img, ExrOptions::default()).unwrap();
        assert_eq!(
            read_image(&exr).unwrap(),
            img,
            "EXR keeps linear floats exactly"
        );
        let png = dir.path().join("a.png");
        write_png(&png, &img, ViewTransform::Standard).unwrap();
        let back = read_image(&png).unwrap();
        for (a, b) in back
            .pixels
            .iter()
            .flatten()
            .zip(img.pixels.iter().flatten())
        {
            assert!((a - b.min(1.0)).abs() < 0.01, "{a} vs {b}");
        }
        let map = vec![
            Some([0.25, 0.75]),
            None,
            Some([1.0, 0.0]),
            None,
            None,
            Some([0.5, 0.5]),
        ];
        let st = dir.path().join("s.exr");
        write_stmap_exr(&st, 3, 2, &map, ExrOptions::default()).unwrap();
        assert_eq!(
            read_stmap(&st).unwrap(),
            StMap {
                width: 3,
                height: 2,
                uv: map
            }
        );
        let nan = Rgb {
            pixels: vec![[f32::NAN; 3]; 6],
            ..img
        };
        assert!(write_exr(&dir.path().join("n.exr"), &nan, ExrOptions::default()).is_err());
        assert!(!dir.path().join("n.exr").exists());
        let leftovers = std::fs::read_dir(dir.path())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(".mirage-")
            })
            .count();
        assert_eq!(leftovers, 0, "no temporary file survives");
    }
}
