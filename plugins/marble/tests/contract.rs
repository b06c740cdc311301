//! The texture contract (`raystage-testing`) for marble: every seed, octave count, scale and
//! turbulence, its colours always between the two it is given.

use proptest::prelude::*;
use raystage_core::Rgb;
use raystage_marble::marble::MAX_OCTAVES;
use raystage_marble::{Marble, MarbleTexture};
use raystage_testing::TextureContract;

fn colour() -> impl Strategy<Value = Rgb> {
    (0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0).prop_map(|(r, g, b)| Rgb::new(r, g, b))
}

#[test]
fn marble() {
    let marbles = (
        colour(),
        colour(),
        -2.0f64..2.0,
        0.0f64..10.0,
        1u32..=MAX_OCTAVES,
        any::<u32>(),
    )
        .prop_map(|(color, color2, scale, turbulence, octaves, seed)| {
            let m = Marble {
                color,
                color2,
                scale: 10f64.powf(scale),
                turbulence,
                octaves,
                seed,
            };
            (m, MarbleTexture::new(m))
        });
    TextureContract::of_cases(marbles, |c: &(Marble, MarbleTexture)| &c.1)
        .range(|(m, _)| (m.color.min(m.color2), m.color.max(m.color2)))
        .run();
}
