//! Mitsuba's `thindielectric` (to be written).
