//! Counters of work done, summed over tiles.

use serde::Serialize;

/// What the pipeline did. Tiles count locally and are summed, so counting costs no atomics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Primary rays from the camera.
    pub camera_rays: u64,
    /// Shadow rays to lights.
    pub shadow_rays: u64,
    /// Reflection rays.
    pub reflection_rays: u64,
    /// Refraction (transmission) rays.
    pub refraction_rays: u64,
    /// Ambient-occlusion rays.
    pub occlusion_rays: u64,
    /// Light samples taken (one per shadow-ray attempt, even when the light faces away).
    pub light_samples: u64,
    /// Texture evaluations (constant colours are folded in at link time and not counted).
    pub texture_lookups: u64,
    /// Samples whose colour was NaN or infinite and was dropped from the pixel mean.
    pub nonfinite_dropped: u64,
    /// BVH nodes visited (counted only with detailed statistics).
    pub bvh_nodes_visited: u64,
    /// Primitive intersection tests (counted only with detailed statistics).
    pub primitive_tests: u64,
    /// Reflection/refraction rays not cast because the sample's ray budget was spent.
    pub budget_cut: u64,
}

impl Counters {
    /// Adds `other` into `self`.
    pub fn add(&mut self, other: &Counters) {
        self.camera_rays += other.camera_rays;
        self.shadow_rays += other.shadow_rays;
        self.reflection_rays += other.reflection_rays;
        self.refraction_rays += other.refraction_rays;
        self.occlusion_rays += other.occlusion_rays;
        self.light_samples += other.light_samples;
        self.texture_lookups += other.texture_lookups;
        self.nonfinite_dropped += other.nonfinite_dropped;
        self.bvh_nodes_visited += other.bvh_nodes_visited;
        self.primitive_tests += other.primitive_tests;
        self.budget_cut += other.budget_cut;
    }

    /// All rays cast, of every kind.
    #[must_use]
    pub fn total_rays(&self) -> u64 {
        self.camera_rays
            + self.shadow_rays
            + self.reflection_rays
            + self.refraction_rays
            + self.occlusion_rays
    }
}
