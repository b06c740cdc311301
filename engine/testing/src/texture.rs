//! The texture contract: what every [`Texture`] must do, checked on surface hits of every
//! mapping (including cell edges, huge and non-finite coordinates).
//!
//! For each case (a texture from the test's strategy and [`LANES`] surface hits):
//!
//! 1. **`eval` is finite** for every hit, even one with NaN or infinite coordinates (a NaN
//!    colour would poison the pixel), and within [`TextureContract::range`] when given.
//! 2. **`eval` is deterministic**: the same hit gives the same bits again.
//! 3. **`eval_lanes` equals `eval` lane by lane**, bit for bit, for lanes of mixed mappings,
//!    and leaves the lanes outside its mask untouched.

use std::fmt::Debug;

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use raystage_core::{
    DVec2, DVec3, LANES, LaneMask, Lanes3, Rgb, SurfaceHit, SurfaceLanes, Texture, UvKind,
};

type Range<C> = Box<dyn Fn(&C) -> (Rgb, Rgb)>;

/// The texture contract over cases of type `C` (usually the texture itself), each holding a
/// texture `T`. Build it with [`TextureContract::new`] or [`TextureContract::of_cases`],
/// adjust it, then [`TextureContract::run`] it from a `#[test]`.
pub struct TextureContract<C, T> {
    cases: BoxedStrategy<C>,
    texture: fn(&C) -> &T,
    hits: BoxedStrategy<SurfaceHit>,
    range: Option<Range<C>>,
    n_cases: u32,
}

fn itself<T>(t: &T) -> &T {
    t
}

impl<T: Texture + Debug> TextureContract<T, T> {
    /// The contract for the textures of `textures`, on [`surface_hits`].
    pub fn new(textures: impl Strategy<Value = T> + 'static) -> Self {
        Self::of_cases(textures, itself)
    }
}

impl<C: Debug + 'static, T: Texture> TextureContract<C, T> {
    /// The contract over test cases that hold a texture and what the checks need besides
    /// (the component it was built from): `texture` picks the texture out of a case.
    pub fn of_cases(cases: impl Strategy<Value = C> + 'static, texture: fn(&C) -> &T) -> Self {
        Self {
            cases: cases.boxed(),
            texture,
            hits: surface_hits().boxed(),
            range: None,
            n_cases: crate::DEFAULT_CASES,
        }
    }

    /// Evaluates on the hits of `hits` instead of [`surface_hits`] (bad hits are added
    /// either way).
    #[must_use]
    pub fn hits(mut self, hits: impl Strategy<Value = SurfaceHit> + 'static) -> Self {
        self.hits = hits.boxed();
        self
    }

    /// Also checks that every colour lies in the box `range(case) = (lo, hi)`, per channel
    /// (up to a few ulps of rounding).
    #[must_use]
    pub fn range(mut self, range: impl Fn(&C) -> (Rgb, Rgb) + 'static) -> Self {
        self.range = Some(Box::new(range));
        self
    }

    /// Number of cases (default [`crate::DEFAULT_CASES`]).
    #[must_use]
    pub fn cases(mut self, n: u32) -> Self {
        self.n_cases = n;
        self
    }

    /// Runs the contract; panics with the smallest failing case. Call it from a `#[test]`:
    /// failures are saved in `<test file>.proptest-regressions` and replayed first.
    #[track_caller]
    pub fn run(self) {
        let file = std::panic::Location::caller().file();
        let strategy = (
            self.cases.clone(),
            proptest::collection::vec(self.hits.clone(), LANES),
            proptest::collection::vec(proptest::bool::weighted(0.7), LANES),
            0usize..BAD.len() * 4,
        );
        crate::run_cases(file, self.n_cases, &strategy, |(case, hits, mask, bad)| {
            let mut hits = hits;
            // One lane with a non-finite coordinate, under each mapping in turn.
            hits[bad % LANES] = bad_hit(bad);
            let mut lanes: LaneMask = [false; LANES];
            lanes.copy_from_slice(&mask);
            self.check(&case, &hits, &lanes)
        });
    }

    fn check(&self, case: &C, hits: &[SurfaceHit], mask: &LaneMask) -> Result<(), TestCaseError> {
        let t = (self.texture)(case);
        let range = self.range.as_ref().map(|r| r(case));
        let mut want = [Rgb::ZERO; LANES];
        for (l, h) in hits.iter().enumerate() {
            let c = t.eval(h);
            prop_assert!(c.is_finite(), "eval gave {c} at {h:?}");
            prop_assert!(
                bits(t.eval(h)) == bits(c),
                "eval is not deterministic at {h:?}"
            );
            if let Some((lo, hi)) = range {
                let slack = 4.0 * f64::EPSILON * lo.abs().max(hi.abs());
                prop_assert!(
                    c.cmpge(lo - slack).all() && c.cmple(hi + slack).all(),
                    "eval gave {c}, outside {lo} ..= {hi}, at {h:?}"
                );
            }
            want[l] = c;
        }
        let mut s = SurfaceLanes::default();
        for (l, h) in hits.iter().enumerate() {
            s.set(l, h);
        }
        let sentinel = |l: usize| -1.0 - l as f64;
        let mut out: Lanes3 = [[0.0; LANES]; 3];
        for ch in &mut out {
            for (l, v) in ch.iter_mut().enumerate() {
                *v = sentinel(l);
            }
        }
        t.eval_lanes(&s, mask, &mut out);
        for l in 0..LANES {
            let got = Rgb::new(out[0][l], out[1][l], out[2][l]);
            if mask[l] {
                prop_assert!(
                    bits(got) == bits(want[l]),
                    "eval_lanes lane {l} gave {got}, eval {} at {:?}",
                    want[l],
                    hits[l]
                );
            } else {
                prop_assert!(
                    bits(got) == bits(Rgb::splat(sentinel(l))),
                    "eval_lanes wrote lane {} outside its mask",
                    l
                );
            }
        }
        Ok(())
    }
}

fn bits(c: Rgb) -> [u64; 3] {
    c.to_array().map(f64::to_bits)
}

const BAD: [f64; 4] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300];

const KINDS: [UvKind; 4] = [
    UvKind::None,
    UvKind::Spherical,
    UvKind::Planar,
    UvKind::Barycentric,
];

/// Hit `i` of the bad ones: a non-finite or huge value in the point and the coordinates.
fn bad_hit(i: usize) -> SurfaceHit {
    let v = BAD[i % BAD.len()];
    SurfaceHit {
        p: DVec3::new(v, 0.5, -0.5),
        n: DVec3::Z,
        shading_n: DVec3::Z,
        uv: DVec2::new(0.5, v),
        uv_kind: KINDS[(i / BAD.len()) % KINDS.len()],
        ..SurfaceHit::default()
    }
}

/// A coordinate as textures meet them: ordinary values, cell edges (multiples of powers of
/// two and tenths, and their neighbouring floats), values near zero, huge values.
fn coordinate() -> impl Strategy<Value = f64> {
    let edge = (
        -64i32..64,
        prop_oneof![Just(1.0), Just(0.5), Just(0.1), Just(0.25)],
    )
        .prop_map(|(k, s)| f64::from(k) * s);
    prop_oneof![
        4 => -10.0f64..10.0,
        2 => edge.clone(),
        1 => edge.clone().prop_map(f64::next_up),
        1 => edge.prop_map(f64::next_down),
        1 => -1e-3f64..1e-3,
        1 => (-1.0f64..1.0, 5i32..16).prop_map(|(x, e)| x * 10f64.powi(e)),
    ]
}

/// Surface hits of every mapping: points from [`coordinate`], `uv` in each mapping's range
/// (spherical angles in `[0, 1)` x `[0, 1]`, planar world coordinates, barycentric
/// fractions slightly past `[0, 1]`), unit normals.
pub fn surface_hits() -> impl Strategy<Value = SurfaceHit> {
    let p = (coordinate(), coordinate(), coordinate()).prop_map(|(x, y, z)| DVec3::new(x, y, z));
    let fraction = prop_oneof![
        4 => 0.0f64..1.0,
        1 => Just(0.0),
        1 => Just(1.0),
        1 => -0.01f64..1.01,
    ];
    let n = (-1.0f64..=1.0, 0.0f64..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    });
    (
        p,
        0usize..4,
        fraction.clone(),
        fraction,
        coordinate(),
        coordinate(),
        n,
    )
        .prop_map(|(p, kind, a, b, x, y, n)| {
            let uv_kind = KINDS[kind];
            let uv = match uv_kind {
                UvKind::None => DVec2::ZERO,
                UvKind::Spherical => {
                    DVec2::new(a.clamp(0.0, 1.0 - f64::EPSILON), b.clamp(0.0, 1.0))
                }
                UvKind::Planar => DVec2::new(x, y),
                UvKind::Barycentric => DVec2::new(a, b),
            };
            SurfaceHit {
                p,
                p_error: DVec3::ZERO,
                n,
                shading_n: n,
                uv,
                uv_kind,
            }
        })
}
