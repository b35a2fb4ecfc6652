//! Keyframes: values keyed at frames and read between them, for pairs, segments and fixed
//! field parameters that move over a shot (`[[pairs.keys]]`, `[[segments.keys]]`,
//! `[[atmosphere.keys]]`).
//!
//! A track holds its owner's own value before its first key and its last key's after the
//! last; between two keys it is read `linear`ly or `smooth`ly. Smooth is the Catmull–Rom
//! spline in frames: a cubic Hermite through every key whose tangent at a key is the slope
//! between its neighbours, `(p[k+1] − p[k−1]) / (f[k+1] − f[k−1])` (one-sided at the first
//! and last key), so unevenly spaced keys keep an even speed.

use serde::Serialize;

/// How a track is read between keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    #[default]
    Linear,
    /// Catmull–Rom in frames (see the module's docs).
    Smooth,
}

impl Interpolation {
    /// Every interpolation with its name in scene files.
    pub const ALL: [(Interpolation, &'static str); 2] = [
        (Interpolation::Linear, "linear"),
        (Interpolation::Smooth, "smooth"),
    ];
}

/// Values keyed at frames, in increasing frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track<const N: usize> {
    pub keys: Vec<(i64, [f64; N])>,
    pub interpolation: Interpolation,
}

impl<const N: usize> Track<N> {
    /// The first and last keyed frames; `None` without keys.
    pub fn span(&self) -> Option<(i64, i64)> {
        Some((self.keys.first()?.0, self.keys.last()?.0))
    }

    /// Keys `value` at `frame`, replacing a key there, keeping the frames in order.
    pub fn set_key(&mut self, frame: i64, value: [f64; N]) {
        let k = self.keys.partition_point(|(f, _)| *f < frame);
        match self.keys.get_mut(k) {
            Some(key) if key.0 == frame => key.1 = value,
            _ => self.keys.insert(k, (frame, value)),
        }
    }

    /// The value at `frame`: `own` before the first key (and without keys), the last key's
    /// after the last, interpolated between.
    pub fn at(&self, frame: i64, own: [f64; N]) -> [f64; N] {
        let keys = &self.keys;
        let Some(&(first, _)) = keys.first() else {
            return own;
        };
        if frame < first {
            return own;
        }
        let i = keys.partition_point(|k| k.0 <= frame);
        let Some(&(f1, p1)) = keys.get(i) else {
            return keys[keys.len() - 1].1;
        };
        let (f0, p0) = keys[i - 1];
        let dt = (f1 - f0) as f64;
        let u = (frame - f0) as f64 / dt;
        match self.interpolation {
            Interpolation::Linear => std::array::from_fn(|j| p0[j] + u * (p1[j] - p0[j])),
            Interpolation::Smooth => {
                let slope = |k: usize| -> [f64; N] {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(keys.len() - 1));
                    let span = (keys[b].0 - keys[a].0) as f64;
                    std::array::from_fn(|j| (keys[b].1[j] - keys[a].1[j]) / span)
                };
                let (m0, m1) = (slope(i - 1), slope(i));
                let (u2, u3) = (u * u, u * u * u);
                let h = [
                    2.0 * u3 - 3.0 * u2 + 1.0,
                    u3 - 2.0 * u2 + u,
                    -2.0 * u3 + 3.0 * u2,
                    u3 - u2,
                ];
                std::array::from_fn(|j| {
                    h[0] * p0[j] + h[1] * dt * m0[j] + h[2] * p1[j] + h[3] * dt * m1[j]
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Keys at frames 10, 20 and 40 with values 0, 10 and 0 (worked by hand).
    fn track(interpolation: Interpolation) -> Track<1> {
        Track {
            keys: vec![(10, [0.0]), (20, [10.0]), (40, [0.0])],
            interpolation,
        }
    }

    #[test]
    fn a_key_set_at_a_frame_replaces_the_key_there_and_keeps_frames_in_order() {
        let mut t = track(Interpolation::Linear);
        t.set_key(20, [3.0]);
        t.set_key(15, [1.0]);
        t.set_key(50, [2.0]);
        assert_eq!(
            t.keys,
            vec![
                (10, [0.0]),
                (15, [1.0]),
                (20, [3.0]),
                (40, [0.0]),
                (50, [2.0])
            ]
        );
    }

    #[test]
    fn linear_tracks_hold_outside_and_interpolate_between_keys() {
        let t = track(Interpolation::Linear);
        assert_eq!(t.at(5, [7.0]), [7.0]);
        assert_eq!(t.at(10, [7.0]), [0.0]);
        assert_eq!(t.at(15, [7.0]), [5.0]);
        assert_eq!(t.at(30, [7.0]), [5.0]);
        assert_eq!(t.at(99, [7.0]), [0.0]);
        assert_eq!(Track::<1>::default().at(3, [7.0]), [7.0]);
        assert_eq!(t.span(), Some((10, 40)));
    }

    /// Tangents: at 10 one-sided (10 − 0)/10 = 1, at 20 (0 − 0)/30 = 0, at 40 (0 − 10)/20 =
    /// −0.5. Half-way from 10 to 20 (u = ½, Δt = 10) the Hermite basis is (½, ⅛, ½, −⅛):
    /// ½·0 + ⅛·10·1 + ½·10 − ⅛·10·0 = 6.25; at 30 (u = ½, Δt = 20): ½·10 + 0 + 0 −
    /// ⅛·20·(−0.5) = 6.25.
    #[test]
    fn smooth_tracks_pass_the_keys_with_catmull_rom_slopes() {
        let t = track(Interpolation::Smooth);
        for (f, v) in [(10, 0.0), (20, 10.0), (40, 0.0), (15, 6.25), (30, 6.25)] {
            assert!((t.at(f, [7.0])[0] - v).abs() < 1e-12, "frame {f}");
        }
    }
}
