//! Mitsuba's `microfacet` (to be written).
