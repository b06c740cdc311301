//! The fixed order of pipeline phases.

use std::fmt;

/// Phases run in this order; inside a phase, stages run in registration order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    /// Copy components out of the World into flat tables (world stage).
    Extract,
    /// Link tables, build acceleration structures (world stage).
    Accelerate,
    /// Make camera rays (tile stage).
    Generate,
    /// Find closest hits (tile stage).
    Cast,
    /// Compute sample colours (tile stage).
    Shade,
    /// Reduce samples to pixels (tile stage).
    Resolve,
    /// Quantise, dither, write (world stage).
    Output,
}

impl Phase {
    /// Every phase, in run order.
    pub const ALL: [Phase; 7] = [
        Phase::Extract,
        Phase::Accelerate,
        Phase::Generate,
        Phase::Cast,
        Phase::Shade,
        Phase::Resolve,
        Phase::Output,
    ];

    /// Tile phases run once per image tile, in parallel; the others once per frame.
    #[must_use]
    pub fn is_tile(self) -> bool {
        matches!(
            self,
            Phase::Generate | Phase::Cast | Phase::Shade | Phase::Resolve
        )
    }

    /// Lower-case name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Phase::Extract => "extract",
            Phase::Accelerate => "accelerate",
            Phase::Generate => "generate",
            Phase::Cast => "cast",
            Phase::Shade => "shade",
            Phase::Resolve => "resolve",
            Phase::Output => "output",
        }
    }
}

impl raystage_pipeline::PhaseOrder for Phase {
    const ALL: &'static [Phase] = &Phase::ALL;
    fn name(self) -> &'static str {
        Phase::name(self)
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
