//! The serde structs of the scene file, spelled exactly as the TOML format spells its tables
//! and keys. Values the checks report on are [`Spanned`], so errors can point at them.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

pub(super) type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    /// Optional only with `[plate]`, whose horizon can give the camera.
    pub(super) camera: Option<S<RawCamera>>,
    pub(super) plate: Option<S<RawPlate>>,
    pub(super) atmosphere: S<RawAtmosphere>,
    #[serde(default)]
    pub(super) pairs: Vec<S<RawPair>>,
    pub(super) world: Option<RawWorld>,
    pub(super) integrator: Option<RawIntegrator>,
    pub(super) solver: Option<RawSolver>,
    pub(super) render: Option<RawRender>,
    #[serde(default)]
    pub(super) meshes: Vec<S<RawMesh>>,
    #[serde(default)]
    pub(super) cameras: Vec<S<RawCamera>>,
    #[serde(default)]
    pub(super) camera_path: Vec<S<RawCameraKey>>,
    #[serde(default)]
    pub(super) segments: Vec<S<RawSegment>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSegment {
    pub(super) name: Option<String>,
    pub(super) source: S<[[f64; 3]; 2]>,
    pub(super) destination: S<[[f64; 3]; 2]>,
    pub(super) samples: Option<S<i64>>,
    pub(super) interpolation: Option<S<String>>,
    #[serde(default)]
    pub(super) keys: Vec<S<RawKey<[[f64; 3]; 2]>>>,
}

/// A key of a pair (`T` a point) or of a segment (`T` its two points).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawKey<T> {
    pub(super) frame: S<i64>,
    pub(super) source: Option<S<T>>,
    pub(super) destination: Option<S<T>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawParamsKey {
    pub(super) frame: S<i64>,
    pub(super) params: BTreeMap<String, S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRender {
    pub(super) builtin: Option<S<String>>,
    pub(super) sun_elevation_deg: Option<S<f64>>,
    pub(super) sun_azimuth_deg: Option<S<f64>>,
    pub(super) moon_elevation_deg: Option<S<f64>>,
    pub(super) moon_azimuth_deg: Option<S<f64>>,
    pub(super) spp: Option<S<i64>>,
    pub(super) fps: Option<S<f64>>,
    pub(super) environment: Option<S<String>>,
    pub(super) environment_rotate_deg: Option<S<f64>>,
    pub(super) environment_intensity: Option<S<f64>>,
    pub(super) water_wind_m_s: Option<S<f64>>,
    pub(super) water_wind_direction_deg: Option<S<f64>>,
    pub(super) exposure_ev: Option<S<f64>>,
    pub(super) view_transform: Option<S<String>>,
    pub(super) turbidity: Option<S<f64>>,
    pub(super) air_density: Option<S<f64>>,
    pub(super) aerosol_density: Option<S<f64>>,
    pub(super) ozone_density: Option<S<f64>>,
    pub(super) ground_material: Option<S<String>>,
    pub(super) ground_color: Option<S<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawScale {
    Uniform(f64),
    Axes([f64; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMesh {
    pub(super) path: S<String>,
    pub(super) translate: Option<S<[f64; 3]>>,
    pub(super) rotate_y_deg: Option<S<f64>>,
    pub(super) scale: Option<S<RawScale>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCameraKey {
    pub(super) frame: S<i64>,
    pub(super) position: S<[f64; 3]>,
    pub(super) look_at: S<[f64; 3]>,
    pub(super) fov_y_deg: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    /// Only in `[[cameras]]`; the `[camera]` table is `main`.
    pub(super) name: Option<S<String>>,
    /// Required unless a track (`from_gltf`, `from_chan`) gives the pose.
    pub(super) position: Option<S<[f64; 3]>>,
    pub(super) look_at: Option<S<[f64; 3]>>,
    pub(super) up: Option<S<[f64; 3]>>,
    pub(super) fov_y_deg: Option<S<f64>>,
    pub(super) width: Option<S<i64>>,
    pub(super) height: Option<S<i64>>,
    pub(super) shift_x: Option<S<f64>>,
    pub(super) shift_y: Option<S<f64>>,
    pub(super) pixel_aspect: Option<S<f64>>,
    pub(super) from_gltf: Option<S<String>>,
    pub(super) gltf_camera: Option<S<String>>,
    pub(super) from_chan: Option<S<String>>,
    pub(super) chan_rotation_order: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAtmosphere {
    pub(super) model: S<String>,
    pub(super) params: Option<BTreeMap<String, S<f64>>>,
    pub(super) profile: Option<S<String>>,
    pub(super) pressure: Option<S<String>>,
    pub(super) layers: Option<S<Vec<S<RawLayer>>>>,
    pub(super) index: Option<S<String>>,
    pub(super) wavelength_nm: Option<S<f64>>,
    pub(super) co2_ppm: Option<S<f64>>,
    pub(super) inversions: Option<S<i64>>,
    pub(super) reference_t_k: Option<S<f64>>,
    pub(super) reference_p_pa: Option<S<f64>>,
    #[serde(default)]
    pub(super) bumps: Vec<S<RawBump>>,
    pub(super) turbulence: Option<S<RawTurbulence>>,
    #[serde(default)]
    pub(super) keys: Vec<S<RawParamsKey>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTurbulence {
    pub(super) strength: S<f64>,
    pub(super) scale_m: Option<S<f64>>,
    pub(super) wind_m_s: Option<S<[f64; 3]>>,
    pub(super) height_m: Option<S<f64>>,
    pub(super) seed: Option<S<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLayer {
    pub(super) base_m: S<f64>,
    pub(super) n: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBump {
    pub(super) center: S<[f64; 3]>,
    pub(super) radius_m: S<f64>,
    pub(super) amplitude: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPair {
    pub(super) name: Option<String>,
    pub(super) source: Option<S<[f64; 3]>>,
    pub(super) destination: Option<S<[f64; 3]>>,
    pub(super) source_px: Option<S<[f64; 2]>>,
    pub(super) destination_px: Option<S<[f64; 2]>>,
    pub(super) interpolation: Option<S<String>>,
    #[serde(default)]
    pub(super) keys: Vec<S<RawKey<[f64; 3]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlate {
    pub(super) image: S<String>,
    pub(super) frame: Option<S<i64>>,
    pub(super) horizon_px: Option<S<f64>>,
    pub(super) camera_height_m: Option<S<f64>>,
    pub(super) fov_y_deg: Option<S<f64>>,
    pub(super) focal_mm: Option<S<f64>>,
    pub(super) sensor_height_mm: Option<S<f64>>,
    pub(super) backdrop_m: Option<S<f64>>,
    #[serde(default)]
    pub(super) cards: Vec<S<RawCard>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCard {
    pub(super) name: Option<String>,
    pub(super) rect_px: S<[f64; 4]>,
    pub(super) distance_m: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorld {
    pub(super) ground: Option<bool>,
    pub(super) earth: Option<S<String>>,
    pub(super) earth_radius_m: Option<S<f64>>,
    pub(super) bounds_min: Option<S<[f64; 3]>>,
    pub(super) bounds_max: Option<S<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawIntegrator {
    pub(super) method: Option<S<String>>,
    pub(super) tolerance: Option<S<f64>>,
    pub(super) step_m: Option<S<f64>>,
    pub(super) max_step_m: Option<S<f64>>,
    pub(super) max_steps: Option<S<i64>>,
    pub(super) s_max_m: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSolver {
    pub(super) method: Option<S<String>>,
    pub(super) cost: Option<S<String>>,
    pub(super) free: Option<S<Vec<String>>>,
    pub(super) converge_m: Option<S<f64>>,
    pub(super) tolerance_m: Option<S<f64>>,
    pub(super) tolerance_px: Option<S<f64>>,
    pub(super) plausible: Option<bool>,
    pub(super) regularization: Option<S<f64>>,
    pub(super) continuity: Option<S<f64>>,
    pub(super) max_iterations: Option<S<i64>>,
    pub(super) max_evaluations: Option<S<i64>>,
    pub(super) time_limit_ms: Option<S<f64>>,
    pub(super) starts: Option<S<i64>>,
    pub(super) bounds: Option<BTreeMap<String, S<[f64; 2]>>>,
}
