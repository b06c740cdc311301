//! Mitsuba's `dielectric` (to be written).
