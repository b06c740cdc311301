//! Run-time choice of SIMD width for the lane loops (ray bundles, light samples, random
//! numbers). Lane loops are written once as plain fixed-length loops (`#[inline(always)]`) and
//! compiled again inside `#[target_feature]` wrappers; every copy performs the same IEEE
//! operations in the same order (Rust never contracts `a * b + c` into an FMA), so the answers
//! are bit-identical whichever copy runs.

use std::sync::atomic::{AtomicU8, Ordering};

/// The widest instruction set the lane loops may use on this CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// SSE2 (every x86-64) or not x86.
    Base,
    /// AVX2: 4 f64 lanes.
    Avx2,
    /// AVX-512 F/DQ/VL: 8 f64 lanes and 64-bit integer multiplies (the hash of the random
    /// numbers). `RAYSTAGE_NO_AVX512=1` keeps to AVX2.
    Avx512,
}

static ISA: AtomicU8 = AtomicU8::new(0);

/// The detected [`Isa`] (detected once, then a relaxed load).
#[inline]
#[must_use]
pub fn isa() -> Isa {
    match ISA.load(Ordering::Relaxed) {
        1 => Isa::Base,
        2 => Isa::Avx2,
        3 => Isa::Avx512,
        _ => detect(),
    }
}

#[cold]
fn detect() -> Isa {
    let isa = detect_uncached();
    ISA.store(
        match isa {
            Isa::Base => 1,
            Isa::Avx2 => 2,
            Isa::Avx512 => 3,
        },
        Ordering::Relaxed,
    );
    isa
}

fn detect_uncached() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if !has!("avx2") {
            return Isa::Base;
        }
        let off = std::env::var_os("RAYSTAGE_NO_AVX512").is_some_and(|v| v != "0");
        if !off && has!("avx512f") && has!("avx512dq") && has!("avx512vl") {
            return Isa::Avx512;
        }
        Isa::Avx2
    }
    #[cfg(not(target_arch = "x86_64"))]
    Isa::Base
}

/// Defines `$name` calling the `#[inline(always)]` lane function `$lanes` with the same
/// arguments, compiled for the widest [`Isa`] available.
///
/// ```ignore
/// raystage_core::simd_dispatch!(pub fn fill(out: &mut [f64; 16], k: u64) => fill_lanes);
/// ```
#[macro_export]
macro_rules! simd_dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $lanes:path) => {
        $(#[$m])*
        #[inline]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,avx512f,avx512dq,avx512vl")]
                fn avx512($($arg: $ty),*) $(-> $ret)? { $lanes($($arg),*) }
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? { $lanes($($arg),*) }
                match $crate::simd::isa() {
                    // SAFETY: the CPU has these features (detected at run time).
                    $crate::simd::Isa::Avx512 => return unsafe { avx512($($arg),*) },
                    // SAFETY: as above.
                    $crate::simd::Isa::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::simd::Isa::Base => {}
                }
            }
            $lanes($($arg),*)
        }
    };
}

/// Defines `$name` calling the `#[inline(always)]` function `$body` with the same arguments,
/// compiled for AVX2 where the CPU has it. For a large body of loops between SIMD kernels
/// (the shade stage's lane loop, the lane path inlined: masks, bookkeeping, copies), which
/// measured faster in 256-bit registers than in [`simd_dispatch!`]'s 512-bit ones, and
/// faster than the SSE2 baseline; the kernels it calls still dispatch to their widest.
///
/// ```ignore
/// raystage_core::glue_dispatch!(fn run(frame: &FrameContext<'_>, tile: &mut Tile) => run_body);
/// ```
#[macro_export]
macro_rules! glue_dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $body:path) => {
        $(#[$m])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? { $body($($arg),*) }
                if $crate::simd::isa() != $crate::simd::Isa::Base {
                    // SAFETY: the CPU has AVX2 (detected at run time).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
