//! The daylight sky from the physics of the air: Rayleigh scattering by molecules, Mie
//! scattering and absorption by aerosols, ozone absorption, over a round Earth, in the
//! spectral bands of [`crate::spectrum`], single and multiple scattering.
//!
//! Precomputed per scene into small tables, as Hillaire (2020) does:
//! - [`Columns`]: the column densities of the three constituents from any altitude toward
//!   any zenith angle to the top of the atmosphere (Bruneton & Neyret's parametrization), so
//!   the transmittance toward the sun anywhere in the air is a lookup and a few exponentials;
//! - [`MultipleScattering`]: Hillaire's `Ψ_ms(r, μ_s)`, the radiance that all orders of
//!   scattering above the first add, isotropic, as a function of altitude and sun zenith;
//! - a sky-view table ([`Atmosphere::sky_view`]): the radiance toward every direction from
//!   the ground, marched through the air with the two tables above;
//! - [`Haze`]: aerial perspective along a near-horizontal path of any length, from the same
//!   coefficients.
//!
//! The Earth's radius here is the atmosphere's ([`BOTTOM_M`]), whatever the scene's earth:
//! a flat-Earth scene still has a round sky, whose horizon glow comes from grazing paths
//! hundreds of kilometres long.
//!
//! # References
//! - S. Hillaire, "A scalable and production ready sky and atmosphere rendering technique",
//!   EGSR 2020 (the multiple-scattering table and the sky-view parametrization).
//! - E. Bruneton, F. Neyret, "Precomputed atmospheric scattering", EGSR 2008; E. Bruneton,
//!   "precomputed_atmospheric_scattering" (2017): the transmittance parametrization, the
//!   ozone profile.
//! - L. G. Henyey, J. L. Greenstein, ApJ 93 (1941): the aerosols' phase function.
//! - J. E. Hansen, L. D. Travis, Space Sci. Rev. 16 (1974): Rayleigh optical depth.
//! - A. J. Preetham et al. (1999): aerosol optical depth from turbidity (Ångström's law).
//! - Blender 5.0, `intern/sky/source/sky_multiple_scattering.cpp`: the aerosols' and the
//!   ozone's amounts at density 1 and the aerosols' scale height, so that a sky of
//!   Blender's densities is mirage's of the same [`Densities`].

use crate::spectrum::{self, BANDS, Spectrum};
use crate::sunlight::SUN_RADIUS_DEG;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// The Earth's radius under the atmosphere, m.
pub const BOTTOM_M: f64 = 6_360_000.0;
/// The top of the atmosphere, m from the Earth's centre.
pub const TOP_M: f64 = 6_460_000.0;
/// Scale height of the molecules, m.
pub const RAYLEIGH_SCALE_M: f64 = 8_000.0;
/// Scale height of the aerosols, m (Blender's multiple-scattering sky's).
pub const MIE_SCALE_M: f64 = 730.0;
/// The aerosols' asymmetry parameter (Henyey–Greenstein's `g`).
pub const MIE_G: f64 = 0.8;
/// The aerosols' scattering and absorption per metre at the ground at 560 nm, at aerosol
/// density 1: Blender 5.0's multiple-scattering sky's (its cross sections times its base
/// density, 1.3681·10²⁰ m⁻³; vertical optical depth 0.018, a very clear day).
pub const MIE_SCATTERING_560: f64 = 2.423e-5;
pub const MIE_ABSORPTION_560: f64 = 6.32e-7;
/// Ångström's exponents of the aerosols' scattering and absorption (fitted to Blender's
/// cross sections at 430 and 630 nm).
pub const ANGSTROM_SCATTERING: f64 = 1.08;
pub const ANGSTROM_ABSORPTION: f64 = 4.07;
/// The ozone column at ozone density 1, Dobson units (Blender's mean column).
pub const OZONE_DU: f64 = 334.5;
/// Molecules per m² in one Dobson unit.
pub const DOBSON_M2: f64 = 2.687e20;
/// The distant ground's albedo, for the light it sends back up into the air.
pub const EARTH_ALBEDO: f64 = 0.3;
/// The viewer's height above the ground for the sky and the haze, m.
pub const VIEW_HEIGHT_M: f64 = 2.0;

/// Henyey–Greenstein's phase function at `cos` of the scattering angle, sr⁻¹: the aerosols'
/// in Blender's multiple-scattering sky, so that the glow about the sun is the same.
pub fn mie_phase(cos: f64) -> f64 {
    let g2 = MIE_G * MIE_G;
    (1.0 - g2) / (4.0 * PI * (1.0 + g2 - 2.0 * MIE_G * cos).powf(1.5))
}

/// Rayleigh's phase function at `cos` of the scattering angle, sr⁻¹.
pub fn rayleigh_phase(cos: f64) -> f64 {
    3.0 / (16.0 * PI) * (1.0 + cos * cos)
}

/// Scattering and extinction coefficients of clear air, per metre at their densest.
#[derive(Clone, Debug, PartialEq)]
pub struct Air {
    /// Molecules' scattering at sea level (no absorption).
    pub rayleigh: Spectrum,
    /// Aerosols' scattering and extinction at sea level.
    pub mie_scattering: Spectrum,
    pub mie_extinction: Spectrum,
    /// Ozone's absorption at its densest (25 km).
    pub ozone: Spectrum,
}

/// The vertical optical depth of molecules at `nm` (Hansen & Travis, sea level).
pub fn rayleigh_optical_depth(nm: f64) -> f64 {
    let l2 = (nm * 1e-3).powi(2);
    0.008_569 / (l2 * l2) * (1.0 + 0.0113 / l2 + 0.000_13 / (l2 * l2))
}

/// How much of each constituent the air holds, as multiples of Blender 5.0's
/// multiple-scattering sky's defaults (its `air_density`, `aerosol_density` and
/// `ozone_density`, whose 1 is a very clear day): `[render] air_density`, `aerosol_density`
/// and `ozone_density`, carried to DCCs in the exported glTF's `extras`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Densities {
    pub air: f64,
    pub aerosol: f64,
    pub ozone: f64,
}

impl Default for Densities {
    fn default() -> Densities {
        Densities {
            air: 1.0,
            aerosol: 1.0,
            ozone: 1.0,
        }
    }
}

impl Densities {
    /// The aerosol density whose vertical optical depth at 550 nm is Preetham's for Linke's
    /// `turbidity` (`β·0.55^−1.3`, `β = 0.04608·T − 0.04586`: 2 very clear, 3 a clear day,
    /// 6 hazy), the rest at their defaults.
    pub fn of_turbidity(turbidity: f64) -> Densities {
        let beta = (0.046_083_65 * turbidity - 0.045_860_25).max(0.0);
        Densities {
            aerosol: beta * 0.55f64.powf(-1.3) / aerosol_optical_depth(550.0, 1.0),
            ..Densities::default()
        }
    }
}

/// The aerosols' vertical optical depth at `nm` at aerosol density `density`.
pub fn aerosol_optical_depth(nm: f64, density: f64) -> f64 {
    let x = nm / 560.0;
    density
        * MIE_SCALE_M
        * (MIE_SCATTERING_560 * x.powf(-ANGSTROM_SCATTERING)
            + MIE_ABSORPTION_560 * x.powf(-ANGSTROM_ABSORPTION))
}

impl Air {
    /// Air holding `d` of each constituent ([`Densities`]).
    pub fn new(d: &Densities) -> Air {
        let band = |f: &dyn Fn(f64) -> f64| std::array::from_fn(|i| f(spectrum::band_centre_nm(i)));
        let mie_scattering =
            band(&|nm| d.aerosol * MIE_SCATTERING_560 * (nm / 560.0).powf(-ANGSTROM_SCATTERING));
        Air {
            rayleigh: band(&|nm| d.air * rayleigh_optical_depth(nm) / RAYLEIGH_SCALE_M),
            mie_scattering,
            mie_extinction: band(&|nm| aerosol_optical_depth(nm, d.aerosol) / MIE_SCALE_M),
            ozone: band(&|nm| {
                // A tent from 10 to 40 km holding the column: its peak density is the
                // column over its 15 km mean width.
                d.ozone * spectrum::ozone_cross_section(nm) * OZONE_DU * DOBSON_M2 / 15_000.0
            }),
        }
    }

    /// The optical depth of column densities `c` (m at each constituent's densest).
    pub fn optical_depth(&self, c: [f64; 3]) -> Spectrum {
        std::array::from_fn(|i| {
            self.rayleigh[i] * c[0] + self.mie_extinction[i] * c[1] + self.ozone[i] * c[2]
        })
    }

    /// The extinction per metre at altitude `h_m`.
    pub fn extinction(&self, h_m: f64) -> Spectrum {
        self.optical_depth(densities(h_m))
    }
}

/// Relative densities of molecules, aerosols and ozone at altitude `h_m`.
pub fn densities(h_m: f64) -> [f64; 3] {
    let ozone = if h_m < 25_000.0 {
        h_m / 15_000.0 - 2.0 / 3.0
    } else {
        -h_m / 15_000.0 + 8.0 / 3.0
    };
    [
        (-h_m / RAYLEIGH_SCALE_M).exp(),
        (-h_m / MIE_SCALE_M).exp(),
        ozone.clamp(0.0, 1.0),
    ]
}

/// Distance from radius `r` along `mu` (cosine from the zenith) to the top of the
/// atmosphere.
fn to_top(r: f64, mu: f64) -> f64 {
    (-r * mu + (r * r * (mu * mu - 1.0) + TOP_M * TOP_M).max(0.0).sqrt()).max(0.0)
}

/// Distance from `r` along `mu` to the ground, if the ray meets it.
fn to_ground(r: f64, mu: f64) -> Option<f64> {
    let disc = r * r * (mu * mu - 1.0) + BOTTOM_M * BOTTOM_M;
    (mu < 0.0 && disc >= 0.0).then(|| (-r * mu - disc.sqrt()).max(0.0))
}

/// The radius and zenith cosine a distance `t` along `(r, mu)`, and the sun's zenith cosine
/// there for a ray at `nu` (cosine) to a sun of zenith cosine `mu_s` at the start.
fn along(r: f64, mu: f64, mu_s: f64, nu: f64, t: f64) -> (f64, f64, f64) {
    let r1 = (t * t + 2.0 * r * mu * t + r * r).sqrt().max(BOTTOM_M);
    (
        r1,
        ((r * mu + t) / r1).clamp(-1.0, 1.0),
        ((r * mu_s + t * nu) / r1).clamp(-1.0, 1.0),
    )
}

/// Column densities toward the top of the atmosphere, tabulated over altitude and zenith
/// angle with Bruneton & Neyret's parametrization (dense near the horizon).
#[derive(Clone, Debug)]
pub struct Columns {
    texels: Vec<[f64; 3]>,
}

const COLUMNS_MU: usize = 128;
const COLUMNS_R: usize = 32;
const COLUMN_STEPS: usize = 256;

/// `H`, the distance to the top along the horizon from the ground.
fn horizon_to_top() -> f64 {
    (TOP_M * TOP_M - BOTTOM_M * BOTTOM_M).sqrt()
}

impl Columns {
    /// The table, each texel integrated by the midpoint rule on steps that grow away from
    /// its start (where the air is densest).
    pub fn new() -> Columns {
        let h = horizon_to_top();
        let texels = (0..COLUMNS_MU * COLUMNS_R)
            .into_par_iter()
            .map(|k| {
                let (xm, xr) = (
                    (k % COLUMNS_MU) as f64 / (COLUMNS_MU - 1) as f64,
                    (k / COLUMNS_MU) as f64 / (COLUMNS_R - 1) as f64,
                );
                let rho = h * xr;
                let r = (rho * rho + BOTTOM_M * BOTTOM_M).sqrt();
                let (d_min, d_max) = (TOP_M - r, rho + h);
                let d = d_min + xm * (d_max - d_min);
                let mu = if d == 0.0 {
                    1.0
                } else {
                    ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
                };
                column(r, mu, d)
            })
            .collect();
        Columns { texels }
    }

    /// The column densities from `r` along `mu` to the top (the ray assumed clear of the
    /// ground), bilinear in the table.
    pub fn at(&self, r: f64, mu: f64) -> [f64; 3] {
        let h = horizon_to_top();
        let r = r.clamp(BOTTOM_M, TOP_M);
        let rho = (r * r - BOTTOM_M * BOTTOM_M).max(0.0).sqrt();
        let d = to_top(r, mu);
        let (d_min, d_max) = (TOP_M - r, rho + h);
        let xm = ((d - d_min) / (d_max - d_min)).clamp(0.0, 1.0);
        let xr = (rho / h).clamp(0.0, 1.0);
        let (x, y) = (xm * (COLUMNS_MU - 1) as f64, xr * (COLUMNS_R - 1) as f64);
        let (i, j) = (
            (x as usize).min(COLUMNS_MU - 2),
            (y as usize).min(COLUMNS_R - 2),
        );
        let (fx, fy) = (x - i as f64, y - j as f64);
        let t = |i: usize, j: usize| self.texels[j * COLUMNS_MU + i];
        std::array::from_fn(|c| {
            let top = t(i, j)[c] * (1.0 - fx) + t(i + 1, j)[c] * fx;
            let bottom = t(i, j + 1)[c] * (1.0 - fx) + t(i + 1, j + 1)[c] * fx;
            top * (1.0 - fy) + bottom * fy
        })
    }
}

impl Default for Columns {
    fn default() -> Columns {
        Columns::new()
    }
}

/// The column densities along `d` metres from `r` at zenith cosine `mu`.
fn column(r: f64, mu: f64, d: f64) -> [f64; 3] {
    let mut c = [0.0; 3];
    for k in 0..COLUMN_STEPS {
        let (a, b) = (
            k as f64 / COLUMN_STEPS as f64,
            (k + 1) as f64 / COLUMN_STEPS as f64,
        );
        let (t0, t1) = (a * a * d, b * b * d);
        let t = 0.5 * (t0 + t1);
        let h = (t * t + 2.0 * r * mu * t + r * r).sqrt() - BOTTOM_M;
        let rho = densities(h);
        (0..3).for_each(|q| c[q] += rho[q] * (t1 - t0));
    }
    c
}

/// Smooth step from 0 at `a` to 1 at `b`.
fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The air and its tables.
#[derive(Clone, Debug)]
pub struct Atmosphere {
    pub air: Air,
    pub columns: Columns,
    pub multiple: MultipleScattering,
    /// The sun's extraterrestrial spectral irradiance, W/(m²·nm).
    pub sun: Spectrum,
    /// [`spectrum::band_weights`].
    pub weights: [[f64; 3]; BANDS],
}

impl Atmosphere {
    /// The atmosphere of `densities` (see [`Air::new`]) and its tables.
    pub fn new(densities: &Densities) -> Atmosphere {
        let air = Air::new(densities);
        let columns = Columns::new();
        let multiple = MultipleScattering::new(&air, &columns);
        Atmosphere {
            air,
            columns,
            multiple,
            sun: spectrum::solar_spectrum(),
            weights: spectrum::band_weights(),
        }
    }

    /// The transmittance from `r` along `mu` to space: zero where the ray meets the ground.
    pub fn to_space(&self, r: f64, mu: f64) -> Spectrum {
        if to_ground(r, mu).is_some() {
            return [0.0; BANDS];
        }
        self.air
            .optical_depth(self.columns.at(r, mu))
            .map(|t| (-t).exp())
    }

    /// The transmittance of sunlight at `r` from a sun of zenith cosine `mu_s`, the disk's
    /// share above the horizon included.
    pub fn sunlight(&self, r: f64, mu_s: f64) -> Spectrum {
        let sin_h = BOTTOM_M / r;
        let cos_h = -(1.0 - sin_h * sin_h).max(0.0).sqrt();
        let seen = smoothstep(
            -sin_h * SUN_RADIUS_DEG.to_radians(),
            sin_h * SUN_RADIUS_DEG.to_radians(),
            mu_s - cos_h,
        );
        let t = self.air.optical_depth(self.columns.at(r, mu_s));
        t.map(|t| (-t).exp() * seen)
    }

    /// A spectral quantity times the sun's spectrum, as linear Rec.709.
    pub fn sunlit_rgb(&self, s: &Spectrum) -> [f64; 3] {
        spectrum::to_rgb(&self.weights, &std::array::from_fn(|i| s[i] * self.sun[i]))
    }

    /// The sky's radiance (nits, Rec.709) from [`VIEW_HEIGHT_M`] toward elevation `e` with
    /// a sun at elevation `e_s`, `phi` radians from the sun in azimuth; the sun's disk
    /// itself not included.
    pub fn sky_radiance(&self, e: f64, e_s: f64, phi: f64) -> [f64; 3] {
        let r = BOTTOM_M + VIEW_HEIGHT_M;
        let mu = e.sin();
        let mu_s = e_s.sin();
        let nu = e.cos() * e_s.cos() * phi.cos() + mu * mu_s;
        let l = self.in_scattered(r, mu, mu_s, nu, None, 40);
        self.sunlit_rgb(&l)
    }

    /// The light scattered toward the start of the ray from `r` along `mu` (per unit of the
    /// sun's irradiance), to the top or the ground or `length` metres, in `steps` steps; a
    /// sun of zenith cosine `mu_s` at `nu` (cosine) from the ray.
    fn in_scattered(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        length: Option<f64>,
        steps: usize,
    ) -> Spectrum {
        let end = to_ground(r, mu).unwrap_or_else(|| to_top(r, mu));
        let d = length.map_or(end, |l| l.min(end));
        let (pr, pm) = (rayleigh_phase(nu), mie_phase(nu));
        let mut view = [1.0; BANDS];
        let mut l = [0.0; BANDS];
        for k in 0..steps {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let (t0, t1) = (a * a * d, b * b * d);
            let (r1, _, mu_s1) = along(r, mu, mu_s, nu, 0.5 * (t0 + t1));
            let rho = densities(r1 - BOTTOM_M);
            let sun = self.sunlight(r1, mu_s1);
            let psi = self.multiple.at(r1, mu_s1);
            let dt = t1 - t0;
            for i in 0..BANDS {
                let (sr, sm) = (
                    self.air.rayleigh[i] * rho[0],
                    self.air.mie_scattering[i] * rho[1],
                );
                let ext = self.air.rayleigh[i] * rho[0]
                    + self.air.mie_extinction[i] * rho[1]
                    + self.air.ozone[i] * rho[2];
                let source = sr * (pr * sun[i] + psi[i]) + sm * (pm * sun[i] + psi[i]);
                // The step's source integrated exactly over its own extinction.
                let through = (-ext * dt).exp();
                l[i] += view[i] * source * if ext > 0.0 { (1.0 - through) / ext } else { dt };
                view[i] *= through;
            }
        }
        l
    }

    /// The sky-view table: radiance toward each direction from the ground for a sun at
    /// elevation `e_s` (radians).
    pub fn sky_view(&self, e_s: f64) -> SkyView {
        let texels = (0..SKY_VIEW.0 * SKY_VIEW.1)
            .into_par_iter()
            .map(|k| {
                let (u, v) = (
                    (k % SKY_VIEW.0) as f64 / (SKY_VIEW.0 - 1) as f64,
                    (k / SKY_VIEW.0) as f64 / (SKY_VIEW.1 - 1) as f64,
                );
                let c = self.sky_radiance(SkyView::elevation(v), e_s, SkyView::azimuth(u));
                c.map(|c| c.max(0.0) as f32)
            })
            .collect();
        SkyView { texels }
    }

    /// Aerial perspective for a sun of zenith cosine `mu_s` (see [`Haze`]).
    pub fn haze(&self, mu_s: f64) -> Haze {
        let r = BOTTOM_M + VIEW_HEIGHT_M;
        let sun = self.sunlight(r, mu_s);
        let psi = self.multiple.at(r, mu_s);
        let rho = densities(VIEW_HEIGHT_M);
        let ext: Spectrum = self.air.extinction(VIEW_HEIGHT_M);
        let white = self.sunlit_rgb(&[1.0; BANDS]);
        let rows = std::array::from_fn(|k| {
            let d = Haze::distance(k);
            let grown: Spectrum = std::array::from_fn(|i| {
                if ext[i] > 0.0 {
                    (1.0 - (-ext[i] * d).exp()) / ext[i]
                } else {
                    d
                }
            });
            let f = |c: &dyn Fn(usize) -> f64| self.sunlit_rgb(&std::array::from_fn(c));
            let through = f(&|i| (-ext[i] * d).exp());
            let rayleigh = f(&|i| self.air.rayleigh[i] * rho[0] * sun[i] * grown[i]);
            let mie = f(&|i| self.air.mie_scattering[i] * rho[1] * sun[i] * grown[i]);
            let multiple = f(&|i| {
                (self.air.rayleigh[i] * rho[0] + self.air.mie_scattering[i] * rho[1])
                    * psi[i]
                    * grown[i]
            });
            let v4 = |c: [f64; 3]| [c[0] as f32, c[1] as f32, c[2] as f32, 0.0];
            [
                v4(std::array::from_fn(|c| through[c] / white[c])),
                v4(rayleigh),
                v4(mie),
                v4(multiple),
            ]
        });
        Haze { rows }
    }
}

/// Hillaire's multiple-scattering table: `Ψ_ms(r, μ_s)`, per unit of the sun's irradiance.
#[derive(Clone, Debug)]
pub struct MultipleScattering {
    texels: Vec<Spectrum>,
}

const MS_MU: usize = 32;
const MS_R: usize = 16;
const MS_DIRECTIONS: usize = 64;
const MS_STEPS: usize = 24;

impl MultipleScattering {
    /// The table: for each altitude and sun, the second order `L₂` gathered isotropically
    /// over [`MS_DIRECTIONS`] directions (the ground's bounce of [`EARTH_ALBEDO`]
    /// included) and the share `f_ms` the air scatters back, summed as the series
    /// `L₂ / (1 − f_ms)` (Hillaire's Eq. 5–9).
    pub fn new(air: &Air, columns: &Columns) -> MultipleScattering {
        // A Fibonacci sphere: directions of equal solid angle.
        let golden = PI * (3.0 - 5f64.sqrt());
        let dirs: Vec<[f64; 3]> = (0..MS_DIRECTIONS)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / MS_DIRECTIONS as f64;
                let s = (1.0 - z * z).sqrt();
                let a = golden * k as f64;
                [s * a.cos(), z, s * a.sin()]
            })
            .collect();
        let t = |r: f64, mu: f64| -> Spectrum {
            air.optical_depth(columns.at(r, mu)).map(|t| (-t).exp())
        };
        let texels = (0..MS_MU * MS_R)
            .into_par_iter()
            .map(|k| {
                let mu_s = -1.0 + 2.0 * (k % MS_MU) as f64 / (MS_MU - 1) as f64;
                let r = BOTTOM_M + (TOP_M - BOTTOM_M) * (k / MS_MU) as f64 / (MS_R - 1) as f64;
                let r = r.clamp(BOTTOM_M + 1.0, TOP_M - 1.0);
                let sun_dir = [(1.0 - mu_s * mu_s).max(0.0).sqrt(), mu_s, 0.0];
                let (mut l2, mut f) = ([0.0; BANDS], [0.0; BANDS]);
                let iso = 1.0 / (4.0 * PI);
                for d in &dirs {
                    let mu = d[1];
                    let nu = d[0] * sun_dir[0] + d[1] * sun_dir[1] + d[2] * sun_dir[2];
                    let ground = to_ground(r, mu);
                    let len = ground.unwrap_or_else(|| to_top(r, mu));
                    let mut view = [1.0; BANDS];
                    for s in 0..MS_STEPS {
                        let (t0, t1) = (
                            len * s as f64 / MS_STEPS as f64,
                            len * (s + 1) as f64 / MS_STEPS as f64,
                        );
                        let (r1, _, mu_s1) = along(r, mu, mu_s, nu, 0.5 * (t0 + t1));
                        let rho = densities(r1 - BOTTOM_M);
                        let sun = if to_ground(r1, mu_s1).is_some() {
                            [0.0; BANDS]
                        } else {
                            t(r1, mu_s1)
                        };
                        for i in 0..BANDS {
                            let scat = air.rayleigh[i] * rho[0] + air.mie_scattering[i] * rho[1];
                            let ext = air.rayleigh[i] * rho[0]
                                + air.mie_extinction[i] * rho[1]
                                + air.ozone[i] * rho[2];
                            let through = (-ext * (t1 - t0)).exp();
                            let grown = if ext > 0.0 {
                                (1.0 - through) / ext
                            } else {
                                t1 - t0
                            };
                            l2[i] += view[i] * scat * sun[i] * iso * grown;
                            f[i] += view[i] * scat * grown;
                            view[i] *= through;
                        }
                    }
                    if let Some(g) = ground {
                        // The ground's Lambertian bounce of the sun where the ray lands.
                        let (r1, _, mu_s1) = along(r, mu, mu_s, nu, g);
                        if mu_s1 > 0.0 {
                            let sun = t(r1, mu_s1);
                            for i in 0..BANDS {
                                l2[i] += view[i] * sun[i] * mu_s1 * EARTH_ALBEDO / PI;
                            }
                        }
                    }
                }
                // The mean over the sphere of the isotropic gather.
                let n = MS_DIRECTIONS as f64;
                std::array::from_fn(|i| {
                    let (l, fm) = (l2[i] / n, f[i] / n);
                    l / (1.0 - fm.min(0.99))
                })
            })
            .collect();
        MultipleScattering { texels }
    }

    /// `Ψ_ms` at radius `r` for a sun of zenith cosine `mu_s`, bilinear.
    pub fn at(&self, r: f64, mu_s: f64) -> Spectrum {
        let x = ((mu_s + 1.0) * 0.5 * (MS_MU - 1) as f64).clamp(0.0, (MS_MU - 1) as f64);
        let y =
            ((r - BOTTOM_M) / (TOP_M - BOTTOM_M) * (MS_R - 1) as f64).clamp(0.0, (MS_R - 1) as f64);
        let (i, j) = ((x as usize).min(MS_MU - 2), (y as usize).min(MS_R - 2));
        let (fx, fy) = (x - i as f64, y - j as f64);
        let t = |i: usize, j: usize| &self.texels[j * MS_MU + i];
        std::array::from_fn(|b| {
            let top = t(i, j)[b] * (1.0 - fx) + t(i + 1, j)[b] * fx;
            let bottom = t(i, j + 1)[b] * (1.0 - fx) + t(i + 1, j + 1)[b] * fx;
            top * (1.0 - fy) + bottom * fy
        })
    }
}

/// The sky-view table's size (azimuth from the sun, elevation).
pub const SKY_VIEW: (usize, usize) = (96, 128);

/// The sky's radiance from the ground, by azimuth from the sun (`0..π`, denser toward the
/// sun: `φ = π·u²`) and elevation (`−π/2..π/2`, denser toward the horizon:
/// `e = ±(π/2)·(2v − 1)²`, Hillaire's mapping).
#[derive(Clone, Debug, PartialEq)]
pub struct SkyView {
    /// Rows from the nadir up.
    pub texels: Vec<[f32; 3]>,
}

impl SkyView {
    fn elevation(v: f64) -> f64 {
        let l = 2.0 * v - 1.0;
        l.signum() * l * l * FRAC_PI_2
    }

    fn azimuth(u: f64) -> f64 {
        PI * u * u
    }

    /// The radiance toward elevation `e` at `phi` (radians, either side) from the sun's
    /// azimuth, bilinear.
    pub fn at(&self, e: f64, phi: f64) -> [f32; 3] {
        let (w, h) = SKY_VIEW;
        let l = (e / FRAC_PI_2).clamp(-1.0, 1.0);
        let v = 0.5 * (1.0 + l.signum() * l.abs().sqrt());
        let phi = phi.rem_euclid(2.0 * PI);
        let phi = if phi > PI { 2.0 * PI - phi } else { phi };
        let u = (phi / PI).sqrt();
        let (x, y) = (u * (w - 1) as f64, v * (h - 1) as f64);
        let (i, j) = ((x as usize).min(w - 2), (y as usize).min(h - 2));
        let (fx, fy) = ((x - i as f64) as f32, (y - j as f64) as f32);
        let t = |i: usize, j: usize| self.texels[j * w + i];
        std::array::from_fn(|c| {
            let lo = t(i, j)[c] * (1.0 - fx) + t(i + 1, j)[c] * fx;
            let hi = t(i, j + 1)[c] * (1.0 - fx) + t(i + 1, j + 1)[c] * fx;
            lo * (1.0 - fy) + hi * fy
        })
    }
}

/// Nodes of the haze table.
pub const HAZE_NODES: usize = 32;
/// The longest path the haze table covers, m (longer ones are the last node's).
pub const HAZE_REACH_M: f64 = 200_000.0;

/// Aerial perspective along a near-horizontal path from the viewer: at each of
/// [`HAZE_NODES`] distances (`d = reach·(k/(N−1))²`), the transmittance of a sunlit white
/// surface in each channel and the in-scattered radiance split by phase function
/// (`L = L_surface·T + A·P_R(ν) + B·P_M(ν) + C`, ν the cosine between the path and the
/// sun), as four RGB rows padded to four floats (the GPU's layout).
#[derive(Clone, Debug, PartialEq)]
pub struct Haze {
    pub rows: [[[f32; 4]; 4]; HAZE_NODES],
}

impl Haze {
    /// The distance of node `k`, m.
    pub fn distance(k: usize) -> f64 {
        HAZE_REACH_M * (k as f64 / (HAZE_NODES - 1) as f64).powi(2)
    }

    /// `color` seen `length_m` away along a path at `cos_sun` (cosine) from the sun.
    pub fn apply(&self, color: [f32; 3], length_m: f64, cos_sun: f64) -> [f32; 3] {
        let x = ((length_m / HAZE_REACH_M).max(0.0).sqrt() * (HAZE_NODES - 1) as f64)
            .min((HAZE_NODES - 1) as f64);
        let k = (x as usize).min(HAZE_NODES - 2);
        let f = (x - k as f64) as f32;
        let row = |q: usize, c: usize| self.rows[k][q][c] * (1.0 - f) + self.rows[k + 1][q][c] * f;
        let (pr, pm) = (rayleigh_phase(cos_sun) as f32, mie_phase(cos_sun) as f32);
        std::array::from_fn(|c| color[c] * row(0, c) + row(1, c) * pr + row(2, c) * pm + row(3, c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transmittance_matches_the_optical_depths() {
        let atmosphere = Atmosphere::new(&Densities::of_turbidity(3.0));
        let r = BOTTOM_M;
        // Straight up: the columns are the scale heights (less what lies above the top).
        let c = atmosphere.columns.at(r, 1.0);
        let h = TOP_M - BOTTOM_M;
        assert!(
            (c[0] / (RAYLEIGH_SCALE_M * (1.0 - (-h / RAYLEIGH_SCALE_M).exp())) - 1.0).abs() < 2e-3,
            "{c:?}"
        );
        assert!((c[1] / MIE_SCALE_M - 1.0).abs() < 2e-3, "{c:?}");
        // The ozone tent holds its 15 km.
        assert!((c[2] / 15_000.0 - 1.0).abs() < 2e-3, "{c:?}");
        // At 550 nm: Rayleigh τ ≈ 0.097, aerosols (T = 3) β·0.55^-1.3 = 0.201, ozone
        // 334.5 DU × σ.
        let i = (0..BANDS)
            .min_by_key(|&i| (spectrum::band_centre_nm(i) - 550.0).abs() as i64)
            .unwrap_or(0);
        let nm = spectrum::band_centre_nm(i);
        let want = rayleigh_optical_depth(nm)
            + (0.046_083_65 * 3.0 - 0.045_860_25) * (nm * 1e-3).powf(-1.3)
            + spectrum::ozone_cross_section(nm) * OZONE_DU * DOBSON_M2;
        let got = -atmosphere.to_space(r, 1.0)[i].ln();
        assert!((got / want - 1.0).abs() < 5e-3, "{got} {want}");
        // Slant paths follow the air mass: at 60° from the zenith about 2 (sec θ on a
        // nearly flat atmosphere), toward the horizon ~38 for the molecules (Kasten–Young).
        let slant = atmosphere.columns.at(r, 0.5)[0] / atmosphere.columns.at(r, 1.0)[0];
        assert!((slant - 2.0).abs() < 0.01, "{slant}");
        let horizon = atmosphere.columns.at(r + 1.0, 0.0)[0] / atmosphere.columns.at(r, 1.0)[0];
        assert!((33.0..42.0).contains(&horizon), "{horizon}");
        // Below the horizon, no light reaches space.
        assert_eq!(atmosphere.to_space(r + 10.0, -0.2), [0.0; BANDS]);
    }

    #[test]
    fn single_scattering_of_thin_air_is_the_phase_function_times_the_optical_depth() {
        // In the optically thin limit, looking straight up with the sun overhead, the
        // single-scattered radiance is τ_s·P(1)·E (multiple scattering aside, which is
        // second order in τ). The bluest band has the thickest air, so test a red one.
        let atmosphere = Atmosphere::new(&Densities::of_turbidity(2.0));
        let i = BANDS - 1;
        let r = BOTTOM_M + 1.0;
        let l = atmosphere.in_scattered(r, 1.0, 1.0, 1.0, None, 200)[i];
        let tau_r = atmosphere.air.rayleigh[i] * RAYLEIGH_SCALE_M;
        let tau_m = atmosphere.air.mie_scattering[i] * MIE_SCALE_M;
        let single = tau_r * rayleigh_phase(1.0) + tau_m * mie_phase(1.0);
        assert!(l > single * 0.8 && l < single * 1.25, "{l} vs {single}");
        // The phase functions integrate to 1 over the sphere.
        let n = 4000;
        let (mut pr, mut pm) = (0.0, 0.0);
        for k in 0..n {
            let c = -1.0 + 2.0 * (k as f64 + 0.5) / n as f64;
            pr += rayleigh_phase(c) * 2.0 * PI * 2.0 / n as f64;
            pm += mie_phase(c) * 2.0 * PI * 2.0 / n as f64;
        }
        assert!(
            (pr - 1.0).abs() < 1e-4 && (pm - 1.0).abs() < 2e-3,
            "{pr} {pm}"
        );
    }

    #[test]
    fn the_sky_is_blue_above_reddens_at_sunset_and_glows_in_twilight() {
        let atmosphere = Atmosphere::new(&Densities::of_turbidity(2.5));
        let deg = |d: f64| d.to_radians();
        // A high sun: the zenith is blue, the horizon opposite the sun paler and brighter.
        let zenith = atmosphere.sky_radiance(deg(90.0), deg(45.0), PI);
        assert!(zenith[2] > 1.5 * zenith[0], "{zenith:?}");
        let horizon = atmosphere.sky_radiance(deg(2.0), deg(45.0), PI);
        let y = |c: [f64; 3]| (0..3).map(|k| spectrum::LUMINANCE[k] * c[k]).sum::<f64>();
        assert!(y(horizon) > y(zenith), "{horizon:?} {zenith:?}");
        assert!(horizon[2] / horizon[0] < zenith[2] / zenith[0]);
        // A clear sky's zenith in daylight: a few thousand nits (2–8 kcd/m² measured at
        // 30–60° suns).
        assert!((1.5e3..1.2e4).contains(&y(zenith)), "{}", y(zenith));
        // At sunset the sky beside the sun is orange (red over blue), and blue/red rises
        // upward.
        let low = atmosphere.sky_radiance(deg(1.0), deg(0.5), 0.1);
        assert!(low[0] > 1.5 * low[2], "{low:?}");
        let ratio = |e: f64| {
            let c = atmosphere.sky_radiance(deg(e), deg(0.5), 0.5);
            c[2] / c[0]
        };
        assert!(ratio(5.0) < ratio(20.0) && ratio(20.0) < ratio(60.0));
        assert!(ratio(60.0) > 1.5, "{}", ratio(60.0));
        // The sun 6° down: the sky above still glows (twilight), far dimmer than by day.
        let twilight = atmosphere.sky_radiance(deg(30.0), deg(-6.0), 0.0);
        assert!(
            y(twilight) > 0.1 && y(twilight) < 1e-2 * y(zenith),
            "{twilight:?}"
        );
    }

    #[test]
    fn haze_fades_toward_the_horizon_sky() {
        let atmosphere = Atmosphere::new(&Densities::of_turbidity(3.0));
        let haze = atmosphere.haze(deg_sin(30.0));
        // No path, no haze.
        let c = haze.apply([0.2, 0.3, 0.4], 0.0, 0.5);
        assert!(
            (0..3).all(|k| (c[k] - [0.2, 0.3, 0.4][k]).abs() < 1e-6),
            "{c:?}"
        );
        // Blue fades first (the molecules scatter it most); a far black surface takes the
        // colour of the horizon sky in that direction within a factor of two.
        let through = |d: f64| {
            let (white, black) = (haze.apply([1.0; 3], d, 0.0), haze.apply([0.0; 3], d, 0.0));
            [0, 1, 2].map(|k| white[k] - black[k])
        };
        let near = through(2_000.0);
        assert!(near[2] < near[0] && near[0] < 1.0, "{near:?}");
        // Beer–Lambert: the transmittance over twice the path is (nearly) its square (the
        // channels mix bands, the blue most, so not exactly).
        let twice = through(4_000.0);
        assert!(
            (0..3).all(|k| (twice[k] / (near[k] * near[k]) - 1.0).abs() < 0.03),
            "{twice:?} {near:?}"
        );
        let far = haze.apply([0.0; 3], 150_000.0, -0.5);
        let sky = atmosphere.sky_radiance(0.0, 30f64.to_radians(), 2.0);
        for k in 0..3 {
            assert!(
                far[k] as f64 > 0.5 * sky[k] && (far[k] as f64) < 2.0 * sky[k],
                "{far:?} {sky:?}"
            );
        }
    }

    fn deg_sin(d: f64) -> f64 {
        d.to_radians().sin()
    }
}
