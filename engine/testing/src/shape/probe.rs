//! The random parameters of a case besides the shape: where to aim, from how far, with
//! which direction lengths, limits and lanes.

use std::fmt::Debug;

use proptest::prelude::*;
use raystage_core::{DVec2, DVec3, LANES};

/// The random parameters of one case besides the shape.
#[derive(Clone)]
pub(super) struct Probe {
    /// Surface parameter of the sampled point.
    pub(super) u: DVec2,
    /// Start of the along-normal rays, as a fraction of the clearance.
    pub(super) approach: f64,
    /// Direction length of the rays.
    pub(super) len: f64,
    /// Direction from which the oblique ray comes.
    pub(super) view: DVec3,
    /// Its origin's distance, in sizes of the shape.
    pub(super) view_dist: f64,
    /// Tangential tilts of the spawned rays.
    pub(super) tilt: [DVec3; 2],
    /// Free rays: origin offset (in sizes), unit direction, `t_max` (in sizes) or none.
    pub(super) rays: Vec<(DVec3, DVec3, Option<f64>)>,
    /// Per-lane offsets of the bundle and packet rays.
    pub(super) jitter: Vec<DVec3>,
    /// Per-lane offsets of the packet origins.
    pub(super) jitter2: Vec<DVec3>,
    /// Spread of the lanes, in sizes.
    pub(super) spread: f64,
    /// Where the bundle starts: 0 far away, 1 and 2 spawned off the hit to either side, 3
    /// near the surface.
    pub(super) origin: u8,
    /// Lane directions scattered rather than aimed at the point.
    pub(super) scattered: bool,
    /// `t_max` of the lane queries: 0 unbounded, 1 shadow rays to points, else in sizes.
    pub(super) t_max: (u8, f64),
    /// Lanes in the bundle.
    pub(super) len_lanes: usize,
    /// Lanes settled before the shadow query.
    pub(super) pre: Vec<bool>,
    /// Lanes whose surfaces are asked for, and which of them with texture coordinates.
    pub(super) mask: Vec<bool>,
    pub(super) uv: Vec<bool>,
}

impl Debug for Probe {
    /// Compact: lane masks as strings of 0 and 1.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mask = |m: &[bool]| {
            m.iter()
                .map(|&b| if b { '1' } else { '0' })
                .collect::<String>()
        };
        f.debug_struct("Probe")
            .field("u", &self.u)
            .field("approach", &self.approach)
            .field("len", &self.len)
            .field("view", &self.view)
            .field("view_dist", &self.view_dist)
            .field("tilt", &self.tilt)
            .field("rays", &self.rays)
            .field("jitter", &self.jitter)
            .field("jitter2", &self.jitter2)
            .field("spread", &self.spread)
            .field("origin", &self.origin)
            .field("scattered", &self.scattered)
            .field("t_max", &self.t_max)
            .field("len_lanes", &self.len_lanes)
            .field("pre", &mask(&self.pre))
            .field("mask", &mask(&self.mask))
            .field("uv", &mask(&self.uv))
            .finish()
    }
}

fn unit() -> impl Strategy<Value = DVec3> {
    (-1.0f64..=1.0, 0.0f64..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

fn cube() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn lanes_of(weight: f64) -> impl Strategy<Value = Vec<bool>> {
    proptest::collection::vec(proptest::bool::weighted(weight), LANES)
}

pub(super) fn probe() -> impl Strategy<Value = Probe> {
    let free_ray = (
        unit(),
        -2.0f64..1.0,
        unit(),
        proptest::option::of(0.05f64..10.0),
    )
        .prop_map(|(o, e, d, t)| (o * 10f64.powf(e), d, t));
    let shots = (
        (0.0f64..1.0, 0.0f64..1.0).prop_map(|(a, b)| DVec2::new(a, b)),
        0.01f64..0.5,
        -3.0f64..3.0,
        unit(),
        -2.0f64..2.0,
        [cube(), cube()],
        proptest::collection::vec(free_ray, 4),
    );
    let lanes = (
        proptest::collection::vec(cube(), LANES),
        proptest::collection::vec(cube(), LANES),
        prop_oneof![Just(1e-6), Just(1e-3), Just(0.05), Just(1.0)],
        0u8..4,
        proptest::bool::ANY,
        (0u8..3, 0.05f64..10.0),
        1usize..=LANES,
        lanes_of(0.2),
        lanes_of(0.7),
        lanes_of(0.5),
    );
    (shots, lanes).prop_map(
        |(
            (u, approach, len, view, view_dist, tilt, rays),
            (jitter, jitter2, spread, origin, scattered, t_max, len_lanes, pre, mask, uv),
        )| Probe {
            u,
            approach,
            len: 10f64.powf(len),
            view,
            view_dist: 10f64.powf(view_dist),
            tilt,
            rays,
            jitter,
            jitter2,
            spread,
            origin,
            scattered,
            t_max,
            len_lanes,
            pre,
            mask,
            uv,
        },
    )
}
