//! Mitsuba's `conductor` (to be written).
