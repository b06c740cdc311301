//! Mitsuba's `fresnel` (to be written).
