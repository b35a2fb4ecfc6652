//! Berger et al. 1990: the air as stacked layers of constant index.
//!
//! Layer `i` spans `[base_i, base_(i+1))`; the lowest layer also extends downwards and the
//! highest upwards. Within a layer rays are straight; at an interface they refract by Snell's
//! law or reflect totally (see [`crate::path`]). The layer indices are the parameters
//! `n_0, n_1, …` (lowest first), so the solvers can fit the old model too.
//!
//! # References
//! - M. Berger, T. Trout, N. Levit, "Ray tracing mirages", IEEE CG&A 10(3), 1990.

use super::{FieldError, ParamSpec};
use crate::real::Real;

/// Layer bases and the default index of each layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Layered {
    bases_m: Vec<f64>,
    default_n: Vec<f64>,
}

impl Layered {
    /// Layers from `(base_m, n)` pairs, bases strictly increasing.
    pub fn new(layers: &[(f64, f64)]) -> Result<Layered, FieldError> {
        let invalid = |message: String| FieldError {
            param: None,
            message,
        };
        if layers.is_empty() {
            return Err(invalid("at least one layer is needed".into()));
        }
        if let Some(w) = layers
            .windows(2)
            .position(|w| w[1].0 <= w[0].0 || w[1].0.is_nan())
        {
            return Err(invalid(format!(
                "layer {} base must be above layer {}'s",
                w + 1,
                w
            )));
        }
        if let Some((i, l)) = layers
            .iter()
            .enumerate()
            .find(|(_, l)| l.1 <= 0.0 || !l.1.is_finite())
        {
            return Err(invalid(format!(
                "layer {i} index {} must be positive and finite",
                l.1
            )));
        }
        Ok(Layered {
            bases_m: layers.iter().map(|l| l.0).collect(),
            default_n: layers.iter().map(|l| l.1).collect(),
        })
    }

    pub(super) fn specs(&self) -> Vec<ParamSpec> {
        self.default_n
            .iter()
            .enumerate()
            .map(|(i, &n)| ParamSpec::new(&format!("n_{i}"), n, 1.0, 1.001, 1e-4))
            .collect()
    }

    /// Heights of the interfaces between layers (every base but the lowest).
    pub fn interfaces(&self) -> &[f64] {
        &self.bases_m[1..]
    }

    /// Which layer holds height `h`.
    pub fn layer_at(&self, h: f64) -> usize {
        self.interfaces().partition_point(|&b| b <= h)
    }

    pub(super) fn index<T: Real>(&self, p: &[T], h: f64) -> T {
        p[self.layer_at(h)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_cover_all_heights() {
        let l = Layered::new(&[(0.0, 1.0002), (1.0, 1.0003), (5.0, 1.00029)]).unwrap();
        let p = [1.0002, 1.0003, 1.00029];
        assert_eq!(l.index(&p, -3.0), 1.0002);
        assert_eq!(l.index(&p, 0.99), 1.0002);
        assert_eq!(l.index(&p, 1.0), 1.0003);
        assert_eq!(l.index(&p, 1e4), 1.00029);
        assert!(Layered::new(&[(1.0, 1.0), (1.0, 1.0)]).is_err());
    }
}
