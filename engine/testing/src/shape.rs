//! The shape contract: what every [`Shape`] must do, checked on rays built around points the
//! test samples on the surface (pbrt-style: aim at a known point, check what comes back).
//!
//! Each case draws a shape from the test's strategy and a point `q` on it (the test's
//! sampler, with its normal `n` and clearance `c`), then checks:
//!
//! 1. **Aimed rays hit.** Rays along `n` from a distance below `c`, in front and behind, hit
//!    `q` at the right `t` (in units of the un-normalised direction, for lengths 1e-3 to 1e3),
//!    with the normal the sampler gives (not flipped towards the ray) and the sampler's
//!    `sub`-primitive; a ray from any direction aimed at `q` hits no farther than `q` (misses
//!    only within the grazing limit).
//! 2. **Hit points are as good as their error bounds.** A hit point is within its `p_error`
//!    of the surface (along the sampled normal; with [`ShapeContract::distance`], by the exact
//!    distance), on the ray, inside `bounds()` (padded by `p_error`).
//! 3. **Spawned rays do not re-hit.** From `offset_ray_origin(p, p_error, n, w)`, rays to
//!    either side do not hit the surface within `1e-4 c` (for a flat shape, `c` is infinite:
//!    no hit at all).
//! 4. **The queries agree.** `occluded` is `intersect(..).is_some()`; `intersect_counted`
//!    equals `intersect`; `t_max` only cuts (`intersect(ray, next_up(t))` gives `t` again,
//!    `intersect(ray, t)` nothing); bundles and packets (`intersect_*`, `occluded_*`,
//!    `surface_lanes`) give exactly the per-ray answers, lanes past `len` untouched; a cone
//!    or segment group that `misses_cone` / `misses_segments` culls has no hit.
//! 5. **Surface data is sane.** `p`, `p_error >= 0`, unit `n` and `shading_n` (on `n`'s
//!    side), finite `uv`; `surface_geometry` gives `surface`'s geometry bit for bit.
//! 6. **Bad rays miss.** NaN origins or directions, zero directions, NaN or non-positive
//!    `t_max`: no hit, no panic, in every query.
//! 7. **Closed shapes are watertight** ([`ShapeContract::closed`]): every ray from an
//!    interior point hits.

mod lanes;
mod probe;
mod rays;

use std::fmt::Debug;

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use raystage_core::{DVec2, DVec3, Ray, Shape};

use probe::{Probe, probe};
use rays::Cx;

/// A point on a shape's surface, as the test's sampler gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The point, exact up to the rounding of computing it.
    pub p: DVec3,
    /// Unit geometric normal at `p`, oriented as the shape reports it in [`SurfaceHit::n`].
    pub n: DVec3,
    /// A length within which the rest of the surface stays clear of `p`: nothing else lies
    /// within it along `n` or `-n`, and it is at most the surface's radius of curvature
    /// near `p` (a sphere: its radius; a torus: the smaller of its tube radius and hole).
    /// Infinite (the default) for a flat shape, which a ray leaving it can never hit again.
    pub clearance: f64,
    /// The [`ShapeHit::sub`] a hit at `p` must report (shapes of several parts), if checked.
    pub sub: Option<u32>,
}

impl SurfacePoint {
    /// The point `p` with unit normal `n`, infinite clearance, `sub` not checked.
    #[must_use]
    pub fn new(p: DVec3, n: DVec3) -> Self {
        Self {
            p,
            n,
            clearance: f64::INFINITY,
            sub: None,
        }
    }

    /// With clearance `c` (see [`SurfacePoint::clearance`]).
    #[must_use]
    pub fn clearance(self, c: f64) -> Self {
        Self {
            clearance: c,
            ..self
        }
    }

    /// With the sub-primitive `sub` that a hit at the point must report.
    #[must_use]
    pub fn sub_primitive(self, sub: u32) -> Self {
        Self {
            sub: Some(sub),
            ..self
        }
    }
}

type Sampler<C> = Box<dyn Fn(&C, DVec2) -> Option<SurfacePoint>>;
type Distance<C> = Box<dyn Fn(&C, DVec3) -> f64>;
type Inside<C> = Box<dyn Fn(&C) -> DVec3>;

/// The shape contract over cases of type `C` (usually the shape itself), each holding a
/// shape `S`. Build it with [`ShapeContract::new`] or [`ShapeContract::of_cases`], adjust
/// it, then [`ShapeContract::run`] it from a `#[test]`.
pub struct ShapeContract<C, S> {
    cases: BoxedStrategy<C>,
    shape: fn(&C) -> &S,
    sample: Sampler<C>,
    distance: Option<Distance<C>>,
    inside: Option<Inside<C>>,
    tolerance: f64,
    grazing: f64,
    min_len: f64,
    n_cases: u32,
}

fn itself<S>(s: &S) -> &S {
    s
}

impl<S: Shape + Debug> ShapeContract<S, S> {
    /// The contract for the shapes of `shapes`, with `sample(shape, u)` giving the point of
    /// the surface at parameter `u` in `[0, 1)^2` (or `None` where `u` has none, such as
    /// outside a concave polygon: the case is then drawn again). Every `u` should be
    /// reachable with a point well inside the surface: not on an edge, where an aimed ray
    /// may legitimately miss.
    pub fn new(
        shapes: impl Strategy<Value = S> + 'static,
        sample: impl Fn(&S, DVec2) -> Option<SurfacePoint> + 'static,
    ) -> Self {
        Self::of_cases(shapes, itself, sample)
    }
}

impl<C: Debug + 'static, S: Shape> ShapeContract<C, S> {
    /// The contract over test cases that hold a shape and what the sampler needs besides
    /// (a mesh's world-space triangles): `shape` picks the shape out of a case.
    pub fn of_cases(
        cases: impl Strategy<Value = C> + 'static,
        shape: fn(&C) -> &S,
        sample: impl Fn(&C, DVec2) -> Option<SurfacePoint> + 'static,
    ) -> Self {
        Self {
            cases: cases.boxed(),
            shape,
            sample: Box::new(sample),
            distance: None,
            inside: None,
            tolerance: 1e-9,
            grazing: 1e-3,
            min_len: 0.0,
            n_cases: crate::DEFAULT_CASES,
        }
    }

    /// Also checks every hit point against `distance(case, p)`, the (signed or absolute)
    /// distance of `p` to the surface computed independently of the shape's code: it must
    /// be within twice the length of `p_error` (plus a few ulps for its own rounding).
    #[must_use]
    pub fn distance(mut self, distance: impl Fn(&C, DVec3) -> f64 + 'static) -> Self {
        self.distance = Some(Box::new(distance));
        self
    }

    /// The surface is closed, with `inside(case)` a point strictly inside it: every ray from
    /// there must hit (no ray slips through between parts, as between a mesh's triangles).
    #[must_use]
    pub fn closed(mut self, inside: impl Fn(&C) -> DVec3 + 'static) -> Self {
        self.inside = Some(Box::new(inside));
        self
    }

    /// Relative accuracy of `t` and of hit points, as a fraction of the largest coordinate
    /// or size involved (default 1e-9; a shape intersected in `f32`, as meshes are, needs
    /// about 1e-5).
    #[must_use]
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Cosine of incidence below which a ray aimed at a surface point may miss it (default
    /// 1e-3: at grazing angles the rounding of the ray's origin moves it off the point).
    #[must_use]
    pub fn grazing(mut self, cos: f64) -> Self {
        self.grazing = cos;
        self
    }

    /// Rays' directions are at least `ratio` times the shape's size long (default 0: any
    /// length from 1e-3 to 1e3). For shapes whose self-intersection bound grows as the
    /// direction shrinks (meshes: see `plugins/shapes/tests/contract.rs`); a limitation to
    /// state, not a default to copy.
    #[must_use]
    pub fn min_direction_length(mut self, ratio: f64) -> Self {
        self.min_len = ratio;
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
        let strategy = (self.cases.clone(), probe());
        crate::run_cases(file, self.n_cases, &strategy, |(case, probe)| {
            self.check(&case, &probe)
        });
    }

    fn check(&self, case: &C, probe: &Probe) -> Result<(), TestCaseError> {
        let shape = (self.shape)(case);
        let Some(sp) = (self.sample)(case, probe.u) else {
            return Err(TestCaseError::reject("the sampler gave no point"));
        };
        prop_assert!(
            sp.p.is_finite() && (sp.n.length() - 1.0).abs() < 1e-9 && sp.clearance > 0.0,
            "the test's sampler gave a bad point: {sp:?}"
        );
        let cx = Cx::new(self, case, shape, &sp)?;
        let mut probe = probe.clone();
        probe.len = probe.len.max(self.min_len * cx.size);
        let probe = &probe;
        cx.bad_rays()?;
        let front = cx.along_normal(probe, 1.0)?;
        cx.along_normal(probe, -1.0)?;
        cx.aimed_from(probe)?;
        for &(offset, dir, t_max) in &probe.rays {
            let o = sp.p + offset * cx.size;
            let t_max = t_max.map_or(f64::INFINITY, |f| f * cx.size / probe.len);
            cx.queries(&Ray::new(o, dir * probe.len), t_max)?;
        }
        cx.lanes(probe, &front)?;
        if let Some(inside) = &self.inside {
            cx.watertight(inside(case), probe)?;
        }
        Ok(())
    }
}
