//! Large per-pixel buffers (the film, the quantised image, the error estimate's sums) are
//! [`raystage_core::PageBuf`]s: zeroed memory that nothing writes before the render does, in
//! whole huge pages on Linux ([`PageBuf::zeroed`]; the module docs of
//! [`raystage_core::pages`] say why). The engine names them `PixelBuf` where they hold
//! pixels.

pub use raystage_core::pages::{PageBuf, ZeroBits};

/// A per-pixel buffer: the one huge-page array type, [`PageBuf`].
pub type PixelBuf<T> = PageBuf<T>;
