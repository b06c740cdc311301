//! Run-time choice of instruction set for every SIMD copy in raystage: the lane loops (ray
//! bundles, light samples, random numbers, through [`simd_dispatch!`] and [`glue_dispatch!`])
//! and the mesh BVH's traversal. Code is written once as plain loops (`#[inline(always)]`) and
//! compiled again inside `#[target_feature]` wrappers; every copy performs the same IEEE
//! operations in the same order (Rust never contracts `a * b + c` into an FMA), so the answers
//! are bit-identical whichever copy runs.
//!
//! One rule picks the copy, for every crate: the widest [`Isa`] the CPU has, capped by the
//! environment variable `RAYSTAGE_ISA` (`sse2`, `avx2` or `avx512`; a cap above what the CPU
//! has changes nothing). `RAYSTAGE_NO_AVX512` (any value but `0`) is the older spelling of
//! `RAYSTAGE_ISA=avx2`. The environment is read once, at the first query.

use std::ffi::OsStr;
use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction-set level of the SIMD copies, lowest first (so `min` caps a level).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// SSE2 (every x86-64), or plain code off x86-64. `RAYSTAGE_ISA=sse2`.
    Base,
    /// AVX2: 4 f64 lanes. `RAYSTAGE_ISA=avx2`.
    Avx2,
    /// AVX-512 F, DQ, VL and BW: 8 f64 lanes, 32 vector registers and 64-bit integer
    /// multiplies (the hash of the random numbers). `RAYSTAGE_ISA=avx512`.
    Avx512,
}

/// The level [`Isa::current`] found: 0 until detected, else `1 + level`.
static CURRENT: AtomicU8 = AtomicU8::new(0);

impl Isa {
    const ALL: [Isa; 3] = [Isa::Base, Isa::Avx2, Isa::Avx512];

    /// The level the SIMD copies run at: [`Isa::supported`] capped by the environment (module
    /// docs). Detected once, then a relaxed load.
    #[inline]
    #[must_use]
    pub fn current() -> Isa {
        match CURRENT.load(Ordering::Relaxed) {
            1 => Isa::Base,
            2 => Isa::Avx2,
            3 => Isa::Avx512,
            _ => Self::detect(),
        }
    }

    #[cold]
    fn detect() -> Isa {
        let isa = Self::capped(
            Self::supported(),
            std::env::var_os("RAYSTAGE_ISA").as_deref(),
            std::env::var_os("RAYSTAGE_NO_AVX512").as_deref(),
        );
        CURRENT.store(isa as u8 + 1, Ordering::Relaxed);
        isa
    }

    /// The widest level this CPU can run, whatever the environment says (tests of every copy
    /// against the base one use it).
    #[must_use]
    pub fn supported() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            // Every AVX2 CPU has FMA too; the copies use it for `mul_add` (exactly rounded
            // either way, so the results do not change, only the call to a library fma).
            if !(has!("avx2") && has!("fma")) {
                return Isa::Base;
            }
            if has!("avx512f") && has!("avx512dq") && has!("avx512vl") && has!("avx512bw") {
                return Isa::Avx512;
            }
            Isa::Avx2
        }
        #[cfg(not(target_arch = "x86_64"))]
        Isa::Base
    }

    /// The name `RAYSTAGE_ISA` uses for this level.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Isa::Base => "sse2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// `supported` capped by the values of `RAYSTAGE_ISA` and `RAYSTAGE_NO_AVX512` (the
    /// lower cap wins). An unknown `RAYSTAGE_ISA` sets no cap and is reported on stderr once:
    /// a typo must not pass silently for a forced level, nor stop a render.
    fn capped(supported: Isa, isa: Option<&OsStr>, no_avx512: Option<&OsStr>) -> Isa {
        let mut cap = Isa::Avx512;
        if let Some(v) = isa {
            match Self::ALL.into_iter().find(|l| OsStr::new(l.name()) == v) {
                Some(l) => cap = l,
                None => eprintln!(
                    "raystage: ignoring RAYSTAGE_ISA={v:?} (expected sse2, avx2 or avx512)"
                ),
            }
        }
        if no_avx512.is_some_and(|v| v != "0") {
            cap = cap.min(Isa::Avx2);
        }
        supported.min(cap)
    }
}

/// Defines `$name` calling the `#[inline(always)]` lane function `$lanes` with the same
/// arguments, compiled for each [`Isa`]; calls run the copy of [`Isa::current`].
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
                #[target_feature(enable = "avx2,fma,avx512f,avx512dq,avx512vl")]
                fn avx512($($arg: $ty),*) $(-> $ret)? { $lanes($($arg),*) }
                #[target_feature(enable = "avx2,fma")]
                fn avx2($($arg: $ty),*) $(-> $ret)? { $lanes($($arg),*) }
                match $crate::simd::Isa::current() {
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
/// compiled for AVX2 and run when [`Isa::current`] is at least AVX2. For a large body of
/// loops between SIMD kernels (the shade stage's lane loop, the lane path inlined: masks,
/// bookkeeping, copies), which measured faster in 256-bit registers than in
/// [`simd_dispatch!`]'s 512-bit ones, and faster than the SSE2 baseline; the kernels it calls
/// still dispatch to [`Isa::current`].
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
                #[target_feature(enable = "avx2,fma")]
                fn avx2($($arg: $ty),*) $(-> $ret)? { $body($($arg),*) }
                if $crate::simd::Isa::current() != $crate::simd::Isa::Base {
                    // SAFETY: the CPU has AVX2 (detected at run time).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn capped(supported: Isa, isa: Option<&str>, no_avx512: Option<&str>) -> Isa {
        Isa::capped(supported, isa.map(OsStr::new), no_avx512.map(OsStr::new))
    }

    #[test]
    fn the_environment_caps_the_level_and_never_raises_it() {
        use Isa::{Avx2, Avx512, Base};
        assert_eq!(capped(Avx512, None, None), Avx512);
        assert_eq!(capped(Avx512, Some("sse2"), None), Base);
        assert_eq!(capped(Avx512, Some("avx2"), None), Avx2);
        assert_eq!(
            capped(Avx2, Some("avx512"), None),
            Avx2,
            "a cap above the CPU"
        );
        assert_eq!(capped(Base, Some("avx2"), None), Base);
        assert_eq!(capped(Avx512, None, Some("1")), Avx2, "the older spelling");
        assert_eq!(capped(Avx512, None, Some("0")), Avx512);
        assert_eq!(
            capped(Avx512, Some("sse2"), Some("1")),
            Base,
            "the lower cap wins"
        );
        assert_eq!(capped(Avx512, Some("avx512"), Some("1")), Avx2);
        assert_eq!(
            capped(Avx512, Some("AVX2 "), None),
            Avx512,
            "unknown: no cap"
        );
    }

    /// What CI's forced runs rely on: under `RAYSTAGE_ISA=sse2` (or `avx2`) every SIMD copy
    /// in the process is the base (or AVX2) one.
    #[test]
    fn the_current_level_is_the_one_the_environment_forces() {
        let forced = match std::env::var("RAYSTAGE_ISA").as_deref() {
            Ok("sse2") => Some(Isa::Base),
            Ok("avx2") => Some(Isa::Avx2),
            _ => None,
        };
        let no_avx512 = std::env::var("RAYSTAGE_NO_AVX512").is_ok_and(|v| v != "0");
        match forced {
            Some(level) => assert_eq!(Isa::current(), level.min(Isa::supported())),
            None if no_avx512 => assert_eq!(Isa::current(), Isa::supported().min(Isa::Avx2)),
            None => assert_eq!(Isa::current(), Isa::supported()),
        }
        assert!(Isa::current() <= Isa::supported());
        for l in Isa::ALL {
            assert_eq!(capped(Isa::Avx512, Some(l.name()), None), l);
        }
    }
}
