//! Mitsuba's `checkerboard`: see [`Checkerboard`].
//!
//! Checked against Mitsuba 3.9.1 by evaluating `checkerboard` at uv in every quadrant, on
//! the lines u, v = 0.5 and 1, at negative uv and with a scaling `to_uv`: `color0` on
//! `[0, 0.5] x [0, 0.5]` (the lines 0.5 included) and `[0.5, 1) x [0.5, 1)`, repeating
//! with period 1 (`u - floor(u)`, so -0.25 behaves as 0.75).

use raystage_core::{DVec2, DVec3, Rgb, Transform};
use serde::{Deserialize, Serialize};

use super::ColorTexture;

/// Two colours alternating over the unit square of `uv` (after `to_uv`): `color0` where
/// `u - floor(u) > 0.5` and `v - floor(v) > 0.5` agree, `color1` where they differ
/// (Mitsuba's `checkerboard`, a 2 x 2 board per unit of uv).
///
/// ```ron
/// reflectance: Checkerboard((color0: (0.4, 0.4, 0.4), color1: (0.2, 0.2, 0.2),
///                            to_uv: [Scale((4, 4, 1))]))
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
        // Strict `>`: the lines at 0.5 belong to the lower halves, as in Mitsuba.
        if (fu > 0.5) == (fv > 0.5) {
            self.color0
        } else {
            self.color1
        }
    }
}

#[cfg(test)]
mod tests {
    use raystage_core::TransformStep;

    use super::*;

    fn board() -> CheckerboardTexture {
        Checkerboard {
            color0: Rgb::new(1.0, 0.0, 0.0),
            color1: Rgb::new(0.0, 0.0, 1.0),
            to_uv: Transform::default(),
        }
        .build()
        .unwrap()
    }

    /// The values Mitsuba 3.9.1 returned for `checkerboard` (color0 red, color1 blue).
    #[test]
    fn matches_mitsuba_probes() {
        let t = board();
        let red = [
            (0.25, 0.25),
            (0.75, 0.75),
            (1.25, 0.25),
            (-0.25, -0.25),
            (0.5, 0.25),
            (0.25, 0.5),
            (0.5, 0.5),
            (0.0, 0.0),
            (1.0, 0.25),
            (-0.5, 0.25),
            (0.4999, 0.4999),
        ];
        let blue = [
            (0.75, 0.25),
            (0.25, 0.75),
            (-0.25, 0.25),
            (0.50001, 0.25),
            (0.25, 0.50001),
            (0.999, 0.25),
            (-0.49999, 0.25),
        ];
        for (u, v) in red {
            assert_eq!(
                t.eval(DVec2::new(u, v)),
                Rgb::new(1.0, 0.0, 0.0),
                "({u}, {v})"
            );
        }
        for (u, v) in blue {
            assert_eq!(
                t.eval(DVec2::new(u, v)),
                Rgb::new(0.0, 0.0, 1.0),
                "({u}, {v})"
            );
        }
    }

    #[test]
    fn to_uv_scales_the_board() {
        // Mitsuba with to_uv = scale(4, 2): 0.4 at (0.1, 0.1) and (0.3, 0.1), 0.2 at
        // (0.2, 0.1) and (0.1, 0.3).
        let t = Checkerboard {
            color0: default0(),
            color1: default1(),
            to_uv: Transform(vec![TransformStep::Scale(DVec3::new(4.0, 2.0, 1.0))]),
        }
        .build()
        .unwrap();
        let at = |u, v| t.eval(DVec2::new(u, v)).x;
        assert_eq!(at(0.1, 0.1), 0.4);
        assert_eq!(at(0.3, 0.1), 0.4);
        assert_eq!(at(0.2, 0.1), 0.2);
        assert_eq!(at(0.1, 0.3), 0.2);
    }
}
