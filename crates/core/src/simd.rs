//! The hot loops compiled twice: for the baseline target (x86-64 is SSE2,
//! two f64 per instruction) and for AVX2 (four), chosen at run time once per
//! process. A binary built on one machine still runs on any other (a
//! cluster's nodes differ); `-C target-cpu=native` is not needed.
//!
//! The AVX2 copies are the same Rust code: LLVM neither fuses a multiply
//! and an add into an FMA nor reorders floating-point sums without being
//! told to, so both copies give the same bits (tested in
//! `engine::tests::simd_copies_agree`).

/// Defines `pub fn $name(args) -> ret` that runs `$body` compiled for AVX2
/// where the CPU has it, else for the baseline. The body may call other
/// `#[inline(always)]` functions and generic closures: they are compiled
/// into each copy.
#[macro_export]
#[doc(hidden)]
macro_rules! simd_fn {
    ($(#[$m:meta])* $vis:vis fn $name:ident $(<$($g:ident : $b:path),*>)? ($($a:ident : $t:ty),* $(,)?) $(-> $r:ty)? $body:block) => {
        $(#[$m])*
        $vis fn $name $(<$($g: $b),*>)? ($($a: $t),*) $(-> $r)? {
            #[inline(always)]
            fn imp $(<$($g: $b),*>)? ($($a: $t),*) $(-> $r)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2 $(<$($g: $b),*>)? ($($a: $t),*) $(-> $r)? { imp($($a),*) }
                if $crate::simd::has_avx2() {
                    // SAFETY: the CPU supports AVX2 (checked at run time).
                    return unsafe { avx2($($a),*) };
                }
            }
            imp($($a),*)
        }
    };
}

/// Whether this CPU runs AVX2 (detected once; `TAUT_NO_AVX2=1` forces the
/// baseline copies, for tests and comparisons).
#[cfg(target_arch = "x86_64")]
pub fn has_avx2() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        std::env::var_os("TAUT_NO_AVX2").is_none() && std::arch::is_x86_feature_detected!("avx2")
    })
}

#[cfg(not(target_arch = "x86_64"))]
pub fn has_avx2() -> bool {
    false
}
