//! What the BSDF tests share: building BSDFs from their components and the contract's view
//! of them.

#![allow(dead_code)]

use std::sync::Arc;

use raystage_core::{DVec2, DVec3, Rgb};
use raystage_pbr::bsdf::{BsdfComponent, BuildContext};
use raystage_pbr::texture::TextureCache;
use raystage_pbr::{Bsdf, ShadingPoint};
use raystage_testing::{BsdfUnderTest, Sampled};

/// A component's BSDF (after validating it, as the scene loader does).
pub fn build(c: &impl BsdfComponent) -> Arc<dyn Bsdf> {
    c.validate().expect("valid component");
    let mut textures = TextureCache::default();
    c.build(&mut BuildContext {
        textures: &mut textures,
    })
    .expect("builds")
}

/// A BSDF at the default shading point, as the contract sees it.
pub struct At(pub Arc<dyn Bsdf>);

impl BsdfUnderTest for At {
    fn sample(&self, wi: DVec3, u1: f64, u2: DVec2) -> Option<Sampled> {
        self.0
            .sample(&ShadingPoint::default(), wi, u1, u2)
            .map(|s| Sampled {
                wo: s.wo,
                pdf: s.pdf,
                weight: s.weight,
                eta: s.eta,
                delta: s.delta,
            })
    }

    fn eval(&self, wi: DVec3, wo: DVec3) -> Rgb {
        self.0.eval(&ShadingPoint::default(), wi, wo)
    }

    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.0.pdf(&ShadingPoint::default(), wi, wo)
    }
}

/// The unit direction at `theta_deg` from the normal and azimuth `phi` (radians).
pub fn dir(theta_deg: f64, phi: f64) -> DVec3 {
    let t = theta_deg.to_radians();
    DVec3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos())
}
