//! Mitsuba's `envmap` emitter (to be written: equirectangular EXR/HDR/PFM images,
//! importance sampled by luminance).
