//! Mitsuba's `roughconductor` (to be written).
