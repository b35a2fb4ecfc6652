//! The shaders' sources, put together from their parts after a prelude of constants generated
//! from the Rust ones — model codes, physical constants, the step schedule, tile sizes — so
//! that each fact has one definition.

use mirage_core::field::apm::{G_M_OVER_R, GLADSTONE_DALE_PER_PA_K, P_REF_PA};
use mirage_core::field::{Bump, Model, Pressure};
use mirage_render::atmosphere::{HAZE_NODES, HAZE_REACH_M, MIE_G};
use mirage_render::render::SKY_DEPTH_M;
use mirage_render::sky::{LIMB_DARKENING, SUN_TABLE, sun_solid_angle};
use mirage_render::view::{self, ViewTransform};
use std::fmt::Write;

/// The field model as the shaders' `Field.model` holds it.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelCode {
    Logistic = 0,
    ApmHydrostatic = 1,
    ApmConstantPressure = 2,
    Gradient = 3,
    Profile = 4,
    Layered = 5,
}

impl ModelCode {
    /// Every code with its name in WGSL.
    const ALL: [(ModelCode, &'static str); 6] = [
        (ModelCode::Logistic, "MODEL_LOGISTIC"),
        (ModelCode::ApmHydrostatic, "MODEL_APM_HYDROSTATIC"),
        (
            ModelCode::ApmConstantPressure,
            "MODEL_APM_CONSTANT_PRESSURE",
        ),
        (ModelCode::Gradient, "MODEL_GRADIENT"),
        (ModelCode::Profile, "MODEL_PROFILE"),
        (ModelCode::Layered, "MODEL_LAYERED"),
    ];

    /// The code of a core model (a new core model does not compile here until it has one).
    /// A model whose `n` comes through the index of real air ([`Model::through_real_air`]),
    /// which the WGSL does not have, is read as a profile tabulated on the CPU
    /// (`GpuField::new`).
    pub fn of(model: &Model) -> ModelCode {
        if model.through_real_air() {
            return ModelCode::Profile;
        }
        match model {
            Model::Logistic => ModelCode::Logistic,
            Model::Apm(a) => match a.pressure {
                Pressure::Hydrostatic => ModelCode::ApmHydrostatic,
                Pressure::Constant => ModelCode::ApmConstantPressure,
            },
            Model::Gradient => ModelCode::Gradient,
            Model::Profile(_) => ModelCode::Profile,
            Model::Layered(_) => ModelCode::Layered,
            Model::Standard(_) => ModelCode::Profile,
        }
    }
}

/// The ground as the straight view's `StraightView.ground` holds it.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroundCode {
    None = 0,
    Plain = 1,
    Road = 2,
    Water = 3,
    /// The patterns over the whole plane, tinted by `plain_color`.
    Asphalt = 4,
    Sand = 5,
    Grass = 6,
}

impl GroundCode {
    const ALL: [(GroundCode, &'static str); 7] = [
        (GroundCode::None, "GROUND_NONE"),
        (GroundCode::Plain, "GROUND_PLAIN"),
        (GroundCode::Road, "GROUND_ROAD"),
        (GroundCode::Water, "GROUND_WATER"),
        (GroundCode::Asphalt, "GROUND_ASPHALT"),
        (GroundCode::Sand, "GROUND_SAND"),
        (GroundCode::Grass, "GROUND_GRASS"),
    ];

    /// The code of a ground pattern.
    pub fn of_pattern(p: mirage_render::materials::Pattern) -> GroundCode {
        use mirage_render::materials::Pattern;
        match p {
            Pattern::Asphalt => GroundCode::Asphalt,
            Pattern::Sand => GroundCode::Sand,
            Pattern::Grass => GroundCode::Grass,
        }
    }
}

/// The view transform as `Sky.view` holds it.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewCode {
    Agx = 0,
    Standard = 1,
}

impl ViewCode {
    const ALL: [(ViewCode, &'static str); 2] = [
        (ViewCode::Agx, "VIEW_AGX"),
        (ViewCode::Standard, "VIEW_STANDARD"),
    ];

    /// The code of a view transform.
    pub fn of(view: ViewTransform) -> ViewCode {
        match view {
            ViewTransform::Agx => ViewCode::Agx,
            ViewTransform::Standard => ViewCode::Standard,
        }
    }
}

/// The march's step schedule: a step is `STEP_FRACTION` of the distance travelled plus
/// `STEP_MIN_M`, at most `STEP_MAX_M` (`step_length` in `ray.wgsl`).
pub const STEP_FRACTION: f32 = 0.05;
pub const STEP_MIN_M: f32 = 1.0;
pub const STEP_MAX_M: f32 = 500.0;
/// Most schedule steps a pixel integrates its own ray.
pub const MAX_STEPS: u32 = 4096;
/// Schedule steps of a table row per dispatch (`paths` in `march.wgsl`): 512 RK4 substeps
/// at the rows' 8, where lavapipe cut single invocations through a tabulated model short
/// after about 1 450.
pub const SEGMENT: u32 = 64;
/// Tile edge of the nearest-depth grid, pixels.
pub const TILE: u32 = 16;
/// Farthest a pixel looks for the nearest depth it could meet, in tiles either side.
pub const TILE_REACH: i32 = 4;
/// Marks a triangle without texture coordinates in its material index (top bit).
pub const NO_UV: u32 = 0x8000_0000;

/// A float as a WGSL literal (Rust's shortest round-trip form is valid WGSL).
fn float(x: f64) -> String {
    format!("{:?}", x as f32)
}

/// `const` declarations of every shared fact, in WGSL.
pub fn prelude() -> String {
    let mut s = String::from("// Generated from mirage-gpu's wgsl.rs: the Rust constants.\n");
    // Writing to a String cannot fail.
    let mut line = |decl: std::fmt::Arguments| {
        let _ = writeln!(s, "{decl}");
    };
    for (m, name) in ModelCode::ALL {
        line(format_args!("const {name}: u32 = {}u;", m as u32));
    }
    for (g, name) in GroundCode::ALL {
        line(format_args!("const {name}: u32 = {}u;", g as u32));
    }
    for (v, name) in ViewCode::ALL {
        line(format_args!("const {name}: u32 = {}u;", v as u32));
    }
    let (agx_x0, agx_y0) = view::agx_fulcrum();
    let (agx_toe, agx_shoulder) = view::agx_widths();
    for (name, value) in [
        ("PI", std::f64::consts::PI),
        ("SKY_DEPTH", SKY_DEPTH_M as f64),
        ("MIN_GRAZING_SIN", mirage_render::render::MIN_GRAZING_SIN),
        ("G_M_OVER_R", G_M_OVER_R),
        ("GLADSTONE_DALE", GLADSTONE_DALE_PER_PA_K),
        ("P_REF", P_REF_PA),
        ("BUMP_CUTOFF_Q", Bump::CUTOFF_Q),
        ("BUMP_REACH", Bump::CUTOFF_Q.sqrt()),
        ("STEP_FRACTION", STEP_FRACTION as f64),
        ("STEP_MIN_M", STEP_MIN_M as f64),
        ("STEP_MAX_M", STEP_MAX_M as f64),
        ("LIMB_DARKENING", LIMB_DARKENING),
        ("MIE_G", MIE_G),
        ("HAZE_REACH_M", HAZE_REACH_M),
        ("AGX_MIN_STOPS", view::AGX_MIN_STOPS),
        ("AGX_MAX_STOPS", view::AGX_MAX_STOPS),
        ("AGX_SLOPE", view::AGX_SLOPE),
        ("AGX_POWER", view::AGX_POWER),
        ("AGX_X0", agx_x0),
        ("AGX_Y0", agx_y0),
        ("AGX_TOE", agx_toe),
        ("AGX_SHOULDER", agx_shoulder),
        ("MID_GREY", view::MID_GREY),
        ("AGX_WHITE", view::agx_white()),
        ("HUE_STOPS", view::HUE_STOPS),
        ("HUE_LEVEL", view::HUE_LEVEL),
        ("WATER_F0", mirage_render::ocean::F0),
        ("GRAVITY", mirage_render::ocean::GRAVITY_M_S2),
        ("FILTER_FOOTPRINTS", mirage_render::ocean::FILTER_FOOTPRINTS),
        ("MIN_REFLECTED_Y", mirage_render::ocean::MIN_REFLECTED_Y),
        ("SUN_SOLID_ANGLE", sun_solid_angle()),
        (
            "TAN_SUN_RADIUS",
            mirage_render::sunlight::SUN_RADIUS_DEG.to_radians().tan(),
        ),
        ("SHADOW_BIAS_M", crate::shadow::BIAS_M),
        ("AGGREGATE_M", mirage_render::materials::AGGREGATE_M),
        ("WEAR_M", mirage_render::materials::WEAR_M),
        ("GRAIN_M", mirage_render::materials::GRAIN_M),
        ("RIPPLE_M", mirage_render::materials::RIPPLE_M),
        ("ASPHALT_ALPHA", mirage_render::materials::ASPHALT_ALPHA),
        ("ASPHALT_F0", mirage_render::materials::ASPHALT_F0),
        (
            "ROAD_HALF_WIDTH_M",
            mirage_render::materials::ROAD_HALF_WIDTH_M,
        ),
        ("BLADE_M", mirage_render::materials::BLADE_M),
        ("CLUMP_M", mirage_render::materials::CLUMP_M),
        ("DRY_SHARE", mirage_render::materials::DRY_SHARE as f64),
    ] {
        line(format_args!("const {name}: f32 = {};", float(value)));
    }
    for (name, rgb) in [
        ("WATER_ALBEDO", mirage_render::world::WATER_ALBEDO),
        ("ASPHALT", mirage_render::materials::ASPHALT),
        ("PAINT", mirage_render::materials::PAINT),
        ("SAND", mirage_render::materials::SAND),
        ("GRASS", mirage_render::materials::GRASS),
        ("DRY_GRASS", mirage_render::materials::DRY_GRASS),
    ] {
        let [r, g, b] = rgb.map(|c| float(c as f64));
        line(format_args!(
            "const {name}: vec3<f32> = vec3<f32>({r}, {g}, {b});"
        ));
    }
    for (name, value) in [
        ("MAX_STEPS", MAX_STEPS),
        ("SEGMENT", SEGMENT),
        ("TILE", TILE),
        ("NO_UV", NO_UV),
    ] {
        line(format_args!("const {name}: u32 = {value}u;"));
    }
    line(format_args!("const TILE_REACH: i32 = {TILE_REACH};"));
    line(format_args!(
        "const HALF_MAX: f32 = {};",
        float(f64::from(half::f16::MAX))
    ));
    line(format_args!("const SUN_TABLE: i32 = {SUN_TABLE};"));
    line(format_args!(
        "const CASCADES: i32 = {};",
        crate::shadow::CASCADES
    ));
    line(format_args!(
        "const SHADOW_SIZE: i32 = {};",
        crate::shadow::SHADOW_SIZE
    ));
    line(format_args!("const HAZE_NODES: i32 = {HAZE_NODES};"));
    // WGSL's matrix constructor takes columns; the Rust matrices are rows.
    for (name, m) in [
        ("AGX_INSET", view::AGX_INSET),
        ("AGX_OUTSET", view::AGX_OUTSET),
    ] {
        let col = |c: usize| {
            let [a, b, d] = [0, 1, 2].map(|r| float(m[r][c]));
            format!("vec3<f32>({a}, {b}, {d})")
        };
        line(format_args!(
            "const {name}: mat3x3<f32> = mat3x3<f32>({}, {}, {});",
            col(0),
            col(1),
            col(2)
        ));
    }
    line(format_args!(
        "const WAVES: i32 = {};",
        mirage_render::ocean::WAVES
    ));
    s
}

fn assemble(parts: &[&str]) -> String {
    std::iter::once(prelude())
        .chain(parts.iter().map(|p| p.to_string()))
        .collect::<Vec<_>>()
        .join("\n")
}

const CAMERA: &str = include_str!("camera.wgsl");
const FIELD: &str = include_str!("field.wgsl");
const RAY: &str = include_str!("ray.wgsl");
const SKY: &str = include_str!("sky.wgsl");
const GROUND: &str = include_str!("ground.wgsl");
const TEXTURE: &str = include_str!("texture.wgsl");
const VIEW: &str = include_str!("view.wgsl");
const SUN_SHADOW: &str = include_str!("sun_shadow.wgsl");

/// `march.wgsl` with what it includes.
pub fn march() -> String {
    assemble(&[
        CAMERA,
        FIELD,
        RAY,
        SKY,
        GROUND,
        SUN_SHADOW,
        include_str!("march.wgsl"),
    ])
}

/// `straight.wgsl` with what it includes.
pub fn straight() -> String {
    assemble(&[
        CAMERA,
        SKY,
        GROUND,
        SUN_SHADOW,
        TEXTURE,
        include_str!("straight.wgsl"),
    ])
}

/// `shadow.wgsl`, the casters' pass.
pub fn shadow() -> String {
    assemble(&[include_str!("shadow.wgsl")])
}

/// `texture_probe.wgsl` with what it includes.
pub fn texture_probe() -> String {
    assemble(&[TEXTURE, include_str!("texture_probe.wgsl")])
}

/// `shading.wgsl` with what it includes.
pub fn shading() -> String {
    assemble(&[CAMERA, SKY, VIEW, GROUND, include_str!("shading.wgsl")])
}

/// `display.wgsl` with what it includes.
pub fn display() -> String {
    assemble(&[VIEW, include_str!("display.wgsl")])
}

/// `probe.wgsl` with what it includes.
pub fn probe() -> String {
    assemble(&[CAMERA, FIELD, RAY, include_str!("probe.wgsl")])
}
