//! The [`IndexField`] from `[atmosphere]`: the model, its own keys, and the bumps.

use super::SceneError;
use super::raw::{RawAtmosphere, RawBump, RawTurbulence, S};
use super::validate::Ctx;
use crate::air::{IndexFormula, Light, WAVELENGTH_RANGE_NM};
use crate::field::{
    Apm, Bump, IndexField, Layered, MAX_INVERSIONS, Model, Pressure, Profile, Standard, Turbulence,
};
use std::path::Path;

/// A model a scene file can name.
struct ModelEntry {
    name: &'static str,
    /// The `[atmosphere]` keys only this model takes.
    keys: &'static [&'static str],
    build: fn(&Ctx<'_>, &RawAtmosphere, &Path) -> Result<Model, SceneError>,
}

/// The models in the order errors list them: the one place scene files' model names are
/// read ([`Model::name`] writes them back).
const MODELS: &[ModelEntry] = &[
    ModelEntry {
        name: "logistic",
        keys: &[],
        build: |_, _, _| Ok(Model::Logistic),
    },
    ModelEntry {
        name: "apm",
        keys: &["pressure", "index", "wavelength_nm", "co2_ppm"],
        build: |ctx, atm, _| ctx.apm(atm),
    },
    ModelEntry {
        name: "profile",
        keys: &["profile", "index", "wavelength_nm", "co2_ppm"],
        build: |ctx, atm, base_dir| ctx.profile(atm, base_dir),
    },
    ModelEntry {
        name: "layered",
        keys: &["layers"],
        build: |ctx, atm, _| ctx.layered(atm),
    },
    ModelEntry {
        name: "gradient",
        keys: &[],
        build: |_, _, _| Ok(Model::Gradient),
    },
    ModelEntry {
        name: "standard",
        keys: &["index", "wavelength_nm", "co2_ppm", "inversions"],
        build: |ctx, atm, _| ctx.standard(atm),
    },
    ModelEntry {
        name: AUTO,
        keys: &["index", "wavelength_nm", "co2_ppm"],
        // The first of the models it tries ([`Ctx::fields`] gives them all).
        build: |_, _, _| Ok(Model::Logistic),
    },
];

/// The model name that tries [`auto_models`] in turn.
pub(super) const AUTO: &str = "auto";

/// The models `model = "auto"` tries, in order of the layers they bend light with: the
/// thesis's logistic field, then the standard atmosphere's surface layer under one inversion
/// and under two.
fn auto_models(light: Light) -> Vec<Model> {
    std::iter::once(Model::Logistic)
        .chain(
            (1..=MAX_INVERSIONS).map(|inversions| Model::Standard(Standard { light, inversions })),
        )
        .collect()
}

impl Ctx<'_> {
    /// The fields `[atmosphere]` describes: its model's, or with `model = "auto"` each of
    /// [`auto_models`]; `base_dir` resolves a profile's path.
    pub(super) fn fields(
        &self,
        atm: &RawAtmosphere,
        base_dir: &Path,
    ) -> Result<Vec<IndexField>, SceneError> {
        let field = self.field(atm, base_dir)?;
        if atm.model.get_ref() != AUTO {
            return Ok(vec![field]);
        }
        let light = self.light(atm, Light::default())?;
        Ok(auto_models(light)
            .into_iter()
            .map(|model| IndexField {
                model,
                ..field.clone()
            })
            .collect())
    }

    /// The field `[atmosphere]` describes; `base_dir` resolves a profile's path.
    fn field(&self, atm: &RawAtmosphere, base_dir: &Path) -> Result<IndexField, SceneError> {
        let model = self.pick(&atm.model, "atmosphere.model", MODELS, |m| m.name)?;
        for (key, span) in [
            ("profile", atm.profile.as_ref().map(|p| p.span())),
            ("pressure", atm.pressure.as_ref().map(|p| p.span())),
            ("layers", atm.layers.as_ref().map(|p| p.span())),
            ("index", atm.index.as_ref().map(|p| p.span())),
            (
                "wavelength_nm",
                atm.wavelength_nm.as_ref().map(|p| p.span()),
            ),
            ("co2_ppm", atm.co2_ppm.as_ref().map(|p| p.span())),
            ("inversions", atm.inversions.as_ref().map(|p| p.span())),
        ] {
            if let Some(span) = span
                && !model.keys.contains(&key)
            {
                return Err(self.err(
                    span,
                    &format!("atmosphere.{key}"),
                    format!("does not apply to model `{}`", model.name),
                ));
            }
        }
        let mut field = IndexField::new((model.build)(self, atm, base_dir)?);
        field.bumps = self.bumps(&atm.bumps)?;
        field.turbulence = match &atm.turbulence {
            Some(t) => Some(self.turbulence(t.get_ref())?),
            None => None,
        };
        Ok(field)
    }

    /// `[atmosphere.turbulence]`: defaults scale 0.5 m, no wind, height 1 m, seed 0.
    fn turbulence(&self, t: &RawTurbulence) -> Result<Turbulence, SceneError> {
        let at = |k: &str| format!("atmosphere.turbulence.{k}");
        let within = |v: &S<f64>, key: &str, lo: f64, hi: f64, what: &str| {
            self.bounded(v, &at(key), (lo, hi), |x| {
                format!("{x} is outside [{lo}, {hi}] ({what})")
            })
        };
        let strength = within(&t.strength, "strength", 0.0, 1e-4, "rms Δn of air")?;
        let scale_m = match &t.scale_m {
            Some(v) => within(v, "scale_m", 1e-3, 1e4, "metres")?,
            None => 0.5,
        };
        let height_m = match &t.height_m {
            Some(v) => within(v, "height_m", 1e-3, 1e5, "metres")?,
            None => 1.0,
        };
        let wind_m_s = match &t.wind_m_s {
            Some(v) => {
                let w = self.point(v, &at("wind_m_s"))?;
                if w.norm() > 200.0 {
                    return Err(self.err(
                        v.span(),
                        &at("wind_m_s"),
                        format!(
                            "{:.1} m/s is faster than any wind (200 m/s at most)",
                            w.norm()
                        ),
                    ));
                }
                w.into()
            }
            None => [0.0; 3],
        };
        let seed = match &t.seed {
            Some(v) if *v.get_ref() < 0 => {
                return Err(self.err(v.span(), &at("seed"), "must be 0 or more".into()));
            }
            Some(v) => *v.get_ref() as u64,
            None => 0,
        };
        Ok(Turbulence::new(strength, scale_m, wind_m_s, height_m, seed))
    }

    fn apm(&self, atm: &RawAtmosphere) -> Result<Model, SceneError> {
        let pressure = match &atm.pressure {
            Some(p)
                if self.choice(p, "atmosphere.pressure", &["hydrostatic", "constant"])?
                    == "constant" =>
            {
                Pressure::Constant
            }
            _ => Pressure::Hydrostatic,
        };
        let mut apm = Apm::new(pressure);
        apm.light = self.light(atm, apm.light)?;
        Ok(Model::Apm(apm))
    }

    fn standard(&self, atm: &RawAtmosphere) -> Result<Model, SceneError> {
        let light = self.light(atm, Light::default())?;
        let inversions = match &atm.inversions {
            Some(v) => self.count(v, "atmosphere.inversions", MAX_INVERSIONS as i64)? as usize,
            None => 1,
        };
        Ok(Model::Standard(Standard { light, inversions }))
    }

    /// `index`, `wavelength_nm` and `co2_ppm` over `light`.
    fn light(&self, atm: &RawAtmosphere, mut light: Light) -> Result<Light, SceneError> {
        if let Some(f) = &atm.index {
            light.formula = self
                .pick(f, "atmosphere.index", &IndexFormula::NAMES, |n| n.0)?
                .1;
        }
        if let Some(v) = &atm.wavelength_nm {
            let (lo, hi) = WAVELENGTH_RANGE_NM;
            light.wavelength_nm = self.bounded(v, "atmosphere.wavelength_nm", (lo, hi), |nm| {
                format!("{nm} nm is outside {lo}–{hi} nm, where the index formulas hold")
            })?;
        }
        if let Some(v) = &atm.co2_ppm {
            light.co2_ppm = self.bounded(v, "atmosphere.co2_ppm", (0.0, 10_000.0), |ppm| {
                format!("{ppm} ppm is outside 0–10 000 ppm")
            })?;
        }
        Ok(light)
    }

    fn profile(&self, atm: &RawAtmosphere, base_dir: &Path) -> Result<Model, SceneError> {
        let file = atm.profile.as_ref().ok_or_else(|| {
            self.err(
                atm.model.span(),
                "atmosphere.profile",
                "model `profile` needs `profile = \"FILE.csv\"`".into(),
            )
        })?;
        let path = base_dir.join(file.get_ref());
        let profile = Profile::load(&path).map_err(|e| SceneError {
            file: e.file,
            line: e.line as usize,
            column: 0,
            field: e.field,
            message: e.message,
        })?;
        let Some(light) = profile.light() else {
            if let Some((key, span)) = [
                ("index", atm.index.as_ref().map(|v| v.span())),
                (
                    "wavelength_nm",
                    atm.wavelength_nm.as_ref().map(|v| v.span()),
                ),
                ("co2_ppm", atm.co2_ppm.as_ref().map(|v| v.span())),
            ]
            .into_iter()
            .find_map(|(k, s)| Some((k, s?)))
            {
                return Err(self.err(
                    span,
                    &format!("atmosphere.{key}"),
                    format!(
                        "`{key}` applies to a temperature profile; {} gives `n` itself",
                        file.get_ref()
                    ),
                ));
            }
            return Ok(Model::Profile(profile));
        };
        let light = self.light(atm, light)?;
        Ok(Model::Profile(profile.with_light(light).unwrap_or(profile)))
    }

    fn layered(&self, atm: &RawAtmosphere) -> Result<Model, SceneError> {
        let layers = atm.layers.as_ref().ok_or_else(|| {
            self.err(
                atm.model.span(),
                "atmosphere.layers",
                "model `layered` needs `[[atmosphere.layers]]` with base_m and n".into(),
            )
        })?;
        let mut values = Vec::new();
        for (i, l) in layers.get_ref().iter().enumerate() {
            let l = l.get_ref();
            values.push((
                self.finite(&l.base_m, &format!("atmosphere.layers[{i}].base_m"))?,
                self.positive(&l.n, &format!("atmosphere.layers[{i}].n"))?,
            ));
        }
        Ok(Model::Layered(Layered::new(&values).map_err(|e| {
            self.err(layers.span(), "atmosphere.layers", e.message)
        })?))
    }

    fn bumps(&self, raw: &[S<RawBump>]) -> Result<Vec<Bump>, SceneError> {
        let mut bumps = Vec::new();
        for (i, b) in raw.iter().enumerate() {
            let rb = b.get_ref();
            let at = |k: &str| format!("atmosphere.bumps[{i}].{k}");
            let amplitude = self.finite(&rb.amplitude, &at("amplitude"))?;
            let bound = Bump::AMPLITUDE_BOUND;
            if amplitude.abs() > bound {
                return Err(self.err(
                    rb.amplitude.span(),
                    &at("amplitude"),
                    format!("{amplitude:e} is outside [−{bound}, {bound}] (Δn of air)"),
                ));
            }
            bumps.push(Bump {
                center: self.point(&rb.center, &at("center"))?,
                radius_m: self.positive(&rb.radius_m, &at("radius_m"))?,
                amplitude,
            });
        }
        Ok(bumps)
    }
}

#[cfg(test)]
mod tests {
    use super::MODELS;
    use crate::scene::Scene;
    use std::path::Path;

    /// The names read here and [`crate::field::Model::name`] must not drift apart.
    #[test]
    fn every_model_name_builds_the_model_of_that_name() {
        let examples = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples"));
        for m in MODELS {
            let extra = match m.keys.first() {
                Some(&"profile") => "profile = \"plume-sounding.csv\"",
                Some(&"layers") => "[[atmosphere.layers]]\nbase_m = 0.0\nn = 1.00028",
                _ => "",
            };
            let text = format!(
                "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\n\
                 fov_y_deg = 3.0\nwidth = 64\nheight = 32\n\
                 [atmosphere]\nmodel = \"{}\"\n{extra}\n",
                m.name
            );
            let scene = Scene::parse(&text, "models.toml", examples).unwrap();
            if m.name == super::AUTO {
                let tried: Vec<String> = scene.auto.iter().map(|c| c.field.model.label()).collect();
                assert_eq!(tried, ["logistic", "standard", "standard, 2 inversions"]);
                assert_eq!(scene.field.model.name(), "logistic");
            } else {
                assert_eq!(scene.field.model.name(), m.name);
                assert!(scene.auto.is_empty());
            }
        }
    }

    #[test]
    fn apm_and_standard_take_the_index_of_real_air() {
        use crate::air::IndexFormula;
        use crate::field::Model;
        let scene = |model: &str| {
            let text = format!(
                "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\n\
                 fov_y_deg = 3.0\nwidth = 64\nheight = 32\n\
                 [atmosphere]\nmodel = \"{model}\"\nindex = \"edlen\"\nwavelength_nm = 633.0\n"
            );
            Scene::parse(&text, "air.toml", Path::new(".")).unwrap()
        };
        let light = |m: &Model| match m {
            Model::Apm(a) => a.light,
            Model::Standard(s) => s.light,
            _ => panic!("not a model with air"),
        };
        for model in ["apm", "standard"] {
            let l = light(&scene(model).field.model);
            assert_eq!((l.formula, l.wavelength_nm), (IndexFormula::Edlen, 633.0));
        }
    }
}
