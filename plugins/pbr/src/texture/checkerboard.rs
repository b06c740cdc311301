//! Mitsuba's `checkerboard`: `color0` where `floor(u * 2) + floor(v * 2)` is even... see
//! [`Checkerboard`].

use raystage_core::{DVec2, DVec3, Rgb, Transform};
use serde::{Deserialize, Serialize};

use super::ColorTexture;

/// Two colours alternating over the unit square of `uv` (after `to_uv`): `color0` where
/// `u mod 1 < 0.5` and `v mod 1 < 0.5` agree, `color1` where they differ (Mitsuba's
/// `checkerboard`, a 2 x 2 board per unit of uv).
///
/// ```ron
/// Checkerboard(color0: (0.4, 0.4, 0.4), color1: (0.2, 0.2, 0.2), to_uv: [Scale((4, 4, 1))])
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkerboard {
    /// First colour (Mitsuba's default 0.4).
    #[serde(default = "default0")]
    pub color0: Rgb,
    /// Second colour (Mitsuba's default 0.2).
    #[serde(default = "default1")]
    pub color1: Rgb,
    /// Transform of the texture coordinates (applied to `(u, v, 0)`).
    #[serde(default)]
    pub to_uv: Transform,
}

fn default0() -> Rgb {
    Rgb::splat(0.4)
}
fn default1() -> Rgb {
    Rgb::splat(0.2)
}

/// A built checkerboard.
#[derive(Clone, Debug)]
pub struct CheckerboardTexture {
    color0: Rgb,
    color1: Rgb,
    to_uv: glam::DAffine3,
}

impl Checkerboard {
    /// The texture.
    pub fn build(&self) -> Result<CheckerboardTexture, String> {
        Ok(CheckerboardTexture {
            color0: self.color0,
            color1: self.color1,
            to_uv: self.to_uv.try_affine()?,
        })
    }
}

impl ColorTexture for CheckerboardTexture {
    fn eval(&self, uv: DVec2) -> Rgb {
        let p = self.to_uv.transform_point3(DVec3::new(uv.x, uv.y, 0.0));
        let (fu, fv) = (p.x - p.x.floor(), p.y - p.y.floor());
        if (fu < 0.5) == (fv < 0.5) {
            self.color0
        } else {
            self.color1
        }
    }
}
