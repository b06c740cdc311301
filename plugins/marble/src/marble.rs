//! The marble component and the texture built from it.

use std::f64::consts::TAU;

use raystage_core::validate::{InField, Invalid, check_color, check_non_negative, check_positive};
use raystage_core::{DVec3, Rgb, SurfaceHit, Texture, Validate};
use serde::{Deserialize, Serialize};

use crate::Perlin;

/// Most octaves a marble may sum: beyond 16 the finest one is 2^-16 of `scale`, far below any
/// pixel, and costs time for nothing.
pub const MAX_OCTAVES: u32 = 16;

/// Marble texture component: bands along world x, one period every `scale` units, bent by
/// `turbulence` times the turbulence of seeded Perlin noise. It is a solid texture: it reads
/// the 3-D hit point, so it looks the same on every shape (and on a torus, a sphere and a
/// plane side by side the veins run through all of them).
///
/// The colour is `color + f (color2 - color)` with
/// `f = (1 + sin(2 pi x / scale + turbulence * turb(p / scale))) / 2` in [0, 1].
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1),
///   "Marble": (color: (0.15, 0.1, 0.1), color2: (0.95, 0.93, 0.88), scale: 2,
///              turbulence: 4, octaves: 6, seed: 1) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Marble {
    /// Colour of the veins (`f = 0`).
    pub color: Rgb,
    /// Colour between the veins (`f = 1`).
    pub color2: Rgb,
    /// Band period in world units, > 0 (default 1).
    #[serde(default = "one")]
    pub scale: f64,
    /// How strongly the noise bends the bands, >= 0 (default 5; 0 gives straight bands).
    #[serde(default = "five")]
    pub turbulence: f64,
    /// Noise octaves summed, 1..=16 (default 6): more gives finer detail.
    #[serde(default = "six")]
    pub octaves: u32,
    /// Seed of the noise's permutation (default 0): another seed, another stone.
    #[serde(default)]
    pub seed: u32,
}

fn one() -> f64 {
    1.0
}
fn five() -> f64 {
    5.0
}
fn six() -> u32 {
    6
}

impl Validate for Marble {
    fn validate(&self) -> Result<(), Invalid> {
        check_color("marble color", self.color).in_field("color")?;
        check_color("marble color2", self.color2).in_field("color2")?;
        check_positive("marble scale", self.scale).in_field("scale")?;
        check_non_negative("marble turbulence", self.turbulence).in_field("turbulence")?;
        if !(1..=MAX_OCTAVES).contains(&self.octaves) {
            return Err(Invalid::field(
                "octaves",
                format!(
                    "marble octaves must be in 1..={MAX_OCTAVES}, got {}",
                    self.octaves
                ),
            ));
        }
        Ok(())
    }
}

/// A [`Marble`] ready to evaluate: the component plus its noise table (built once per
/// entity by the `gather-marble` stage, not per hit).
#[derive(Clone, Debug)]
pub struct MarbleTexture {
    marble: Marble,
    noise: Perlin,
}

impl MarbleTexture {
    /// The texture for `marble`.
    #[must_use]
    pub fn new(marble: Marble) -> Self {
        Self {
            marble,
            noise: Perlin::new(marble.seed),
        }
    }

    /// The blend factor `f` in [0, 1] at the world point `p` (0.5 where `p` is not finite).
    #[must_use]
    pub fn factor(&self, p: DVec3) -> f64 {
        let m = &self.marble;
        let q = p / m.scale;
        let phase = TAU * q.x + m.turbulence * self.noise.turbulence(q, m.octaves.min(MAX_OCTAVES));
        let f = 0.5 * (1.0 + phase.sin());
        // sin of a non-finite phase is NaN: give a neutral value instead of a NaN pixel.
        if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.5
        }
    }
}

impl Texture for MarbleTexture {
    fn eval(&self, hit: &SurfaceHit) -> Rgb {
        let f = self.factor(hit.p);
        self.marble.color + (self.marble.color2 - self.marble.color) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use raystage_core::UvKind;

    fn marble(seed: u32) -> Marble {
        Marble {
            color: Rgb::new(0.1, 0.05, 0.0),
            color2: Rgb::new(0.9, 0.9, 0.8),
            scale: 2.0,
            turbulence: 5.0,
            octaves: 6,
            seed,
        }
    }

    fn at(p: DVec3) -> SurfaceHit {
        SurfaceHit {
            p,
            p_error: DVec3::ZERO,
            n: DVec3::Z,
            shading_n: DVec3::Z,
            uv: raystage_core::DVec2::ZERO,
            uv_kind: UvKind::None,
        }
    }

    fn points() -> impl Iterator<Item = DVec3> {
        (0..5000).map(|i| {
            let f = f64::from(i);
            DVec3::new(f * 0.0137 - 30.0, (f * 0.71).sin() * 7.0, f * 0.0031)
        })
    }

    #[test]
    fn deterministic_values() {
        let a = MarbleTexture::new(marble(3));
        let b = MarbleTexture::new(marble(3));
        for p in points() {
            assert_eq!(a.eval(&at(p)), b.eval(&at(p)));
        }
        // Pinned: a change to the noise or the pattern shows up here.
        let f = a.factor(DVec3::new(0.3, 0.7, 1.1));
        assert!((f - PINNED).abs() < 1e-12, "factor {f:.17}");
    }

    const PINNED: f64 = 0.355_057_843_025_985_1;

    #[test]
    fn output_lies_between_the_two_colours() {
        let t = MarbleTexture::new(marble(1));
        let (lo, hi) = (marble(1).color, marble(1).color2);
        let (mut fmin, mut fmax) = (1.0f64, 0.0f64);
        for p in points() {
            let f = t.factor(p);
            assert!((0.0..=1.0).contains(&f));
            fmin = fmin.min(f);
            fmax = fmax.max(f);
            let c = t.eval(&at(p));
            assert!(c.cmpge(lo.min(hi) - 1e-15).all() && c.cmple(lo.max(hi) + 1e-15).all());
        }
        // And it uses the range: a pattern, not a flat colour.
        assert!(fmin < 0.05 && fmax > 0.95, "f in [{fmin}, {fmax}]");
    }

    #[test]
    fn nearby_points_give_nearby_colours() {
        let t = MarbleTexture::new(marble(2));
        let mut worst: f64 = 0.0;
        for p in points() {
            let d = DVec3::new(1e-6, -1e-6, 1e-6);
            let delta = (t.eval(&at(p + d)) - t.eval(&at(p))).abs().max_element();
            worst = worst.max(delta);
        }
        // Gradient bound ~ (2 pi + turbulence * octaves * |grad noise|) / scale: << 1e-3 here.
        assert!(worst < 1e-3, "largest change over 1.7e-6 units: {worst}");
    }

    #[test]
    fn seed_changes_the_pattern() {
        let (a, b) = (MarbleTexture::new(marble(1)), MarbleTexture::new(marble(2)));
        let differ = points()
            .filter(|&p| (a.factor(p) - b.factor(p)).abs() > 0.1)
            .count();
        assert!(differ > 1000, "only {differ} of 5000 points differ");
    }

    #[test]
    fn non_finite_points_give_a_colour() {
        let t = MarbleTexture::new(marble(0));
        for p in [DVec3::NAN, DVec3::splat(f64::INFINITY), DVec3::splat(1e18)] {
            assert!(t.eval(&at(p)).is_finite());
        }
    }

    #[test]
    fn validation_errors() {
        assert!(marble(0).validate().is_ok());
        let err = |m: Marble| m.validate().unwrap_err().message;
        assert!(
            err(Marble {
                scale: 0.0,
                ..marble(0)
            })
            .contains("scale")
        );
        assert!(
            err(Marble {
                scale: f64::NAN,
                ..marble(0)
            })
            .contains("scale")
        );
        assert!(
            err(Marble {
                turbulence: -1.0,
                ..marble(0)
            })
            .contains("turbulence")
        );
        assert!(
            err(Marble {
                octaves: 0,
                ..marble(0)
            })
            .contains("octaves")
        );
        assert!(
            err(Marble {
                octaves: 17,
                ..marble(0)
            })
            .contains("octaves")
        );
        assert!(
            err(Marble {
                color: Rgb::new(-1.0, 0.0, 0.0),
                ..marble(0)
            })
            .contains("color")
        );
    }

    #[test]
    fn parses_from_ron_with_defaults() {
        let m: Marble = ron::from_str("(color: (0, 0, 0), color2: (1, 1, 1))").unwrap();
        assert_eq!((m.scale, m.turbulence, m.octaves, m.seed), (1.0, 5.0, 6, 0));
        assert!(ron::from_str::<Marble>("(color: (0, 0, 0), color2: (1, 1, 1), turb: 1)").is_err());
    }
}
