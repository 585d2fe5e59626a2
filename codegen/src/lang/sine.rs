//! A port of the sine of `S` for two lanes at once, choosing among
//! candidate results with masks, with the same bits as [`ops::sin`].
//!
//! [`ops::sin`] is `libm::sin` (musl's `__sin`, `__cos` and `__rem_pio2`),
//! which every result of the project depends on to the last bit. A compiled
//! pair function of the late corpus calls it 13 times a cycle (the census
//! of `gp/examples/floor.rs`), and there it costs more than its arithmetic: the quadrant (`n & 3`) and the range of
//! the argument are unpredictable branches, and `rem_pio2` is a call of its
//! own. [`sin_pair`] computes the same IEEE operations in the same order for
//! both lanes of an SSE2 vector and chooses among the candidate results with
//! masks, which is exact, so every lane it answers gives libm's bits:
//!
//! - `|x| < 2^-26`: `x` itself; `|x| ≤ π/4` (high word ≤ `0x3fe921fb`):
//!   `__sin(x, 0, 0)`; infinities and NaN: `x - x`.
//! - `π/4 < |x| ≤ 9π/4`: `__rem_pio2`'s fixed multiples `n = ±1…±4`, chosen
//!   by the same high-word thresholds; `9π/4 < |x| < 2^20·π/2`: `n =
//!   rint(x·2/π)` as musl rounds it. Both take one round of `x - n·pio2_1 -
//!   n·pio2_1t`; musl writes the fixed multiples as that round with `n`
//!   constant-folded (`x + 2·pio2_1` for `n = -2` is `x - (-2)·pio2_1`, the
//!   same IEEE operation). A medium argument whose remainder lost more
//!   than 16 bits takes musl's second round too (computed when a lane
//!   needs it, chosen where musl takes it). Then `__sin(y0, y1, 1)` or `__cos(y0, y1)` and
//!   the sign, by `n & 3`, both computed and one chosen.
//!
//! Every other lane is left to `libm::sin` itself, so its bits are libm's
//! by construction: `|x| ≥ 2^20·π/2` (the slow reduction), the high words
//! where `__rem_pio2` switches to its medium case near π/2, π, 3π/2 and 2π,
//! and medium arguments so close to a multiple of π/2 that musl takes a
//! third reduction round (`ex - ey > 49` after the second). These are
//! rare, so the branch to them is well predicted. The tests compare with `libm::sin` on special
//! values, every exponent, dense sweeps around multiples of π/2 and the huge
//! arguments; the port follows the `libm` version in `Cargo.lock` (0.2.16),
//! and those tests fail if a new version computes other bits.
//!
//! Other targets than x86-64 use `libm::sin` lane by lane.
//!
//! **Not used by the JIT, because it measured slower** (docs/perf.md, "The
//! compiled controller at its floor"). libm's common path is already close
//! to the latency floor of the algorithm (reduction, then a polynomial of
//! about ten dependent operations: 20–25 ns a sine on the EPYC-25), and
//! the port pays for the candidates it computes and chooses among (both
//! kernels, the classification of the argument, the selections): with
//! every sine of the pair functions through it, one call for both lanes,
//! the late corpus ran at 435–468 against 487–506 evaluations/s for libm
//! (a first, wholly branch-free version: 387–414 against 447–483). It
//! stays as the bit-exact, tested statement of what a faster sine must
//! compute; `cargo run --release -p gp --example floor` measures it.

use crate::lang::ops;

/// `[sin(x[0]), sin(x[1])]` with the bits of [`ops::sin`].
#[inline]
pub fn sin_pair(x: [f64; 2]) -> [f64; 2] {
    imp::sin_pair(x)
}

/// `sin(x)` with the bits of [`ops::sin`], through [`sin_pair`] (a scalar
/// costs what a pair costs).
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_pair([x, x])[0]
}

/// The `extern "C"` form of [`sin`] that compiled single-tree functions call.
pub extern "C" fn sin_extern(x: f64) -> f64 {
    sin(x)
}

/// The vector type compiled pair functions pass to [`sin_pair_extern`]
/// (an `f64x2` in one SSE register).
#[cfg(target_arch = "x86_64")]
pub type F64x2 = core::arch::x86_64::__m128d;

/// The `extern "C"` form of [`sin_pair`] that compiled pair functions call:
/// one `f64x2` in, one out, in `xmm0`.
#[cfg(target_arch = "x86_64")]
#[allow(
    improper_ctypes_definitions,
    reason = "an __m128d is passed in xmm0 under System V, as Cranelift passes an f64x2; the JIT tests call it"
)]
pub extern "C" fn sin_pair_extern(x: F64x2) -> F64x2 {
    // SAFETY: SSE2 is part of the x86-64 baseline.
    unsafe { imp::sin_vector(x) }
}

/// The lane-by-lane form for targets without the SSE2 port.
#[cfg(not(target_arch = "x86_64"))]
mod imp {
    use super::ops;

    #[inline]
    pub(super) fn sin_pair(x: [f64; 2]) -> [f64; 2] {
        x.map(ops::sin)
    }
}

#[cfg(target_arch = "x86_64")]
mod imp {
    use core::arch::x86_64::*;

    use super::ops;

    // musl's constants as the bit patterns its comments give (libm's
    // `rem_pio2.rs`, `k_sin.rs`, `k_cos.rs`).
    const TO_INT: f64 = 1.5 / f64::EPSILON;
    const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
    const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
    const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
    const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
    const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
    const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
    const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
    const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
    const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
    const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
    const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
    const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
    const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
    const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
    const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
    const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

    #[inline]
    pub(super) fn sin_pair(x: [f64; 2]) -> [f64; 2] {
        // SAFETY: SSE2 is part of the x86-64 baseline; loads and stores go
        // through arrays of two f64.
        unsafe {
            let y = sin_vector(_mm_loadu_pd(x.as_ptr()));
            let mut out = [0.0; 2];
            _mm_storeu_pd(out.as_mut_ptr(), y);
            out
        }
    }

    /// Shorthands for the vector operations, so the formulas read like musl's.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn splat(c: f64) -> __m128d {
        _mm_set1_pd(c)
    }
    #[inline]
    #[target_feature(enable = "sse2")]
    fn add(a: __m128d, b: __m128d) -> __m128d {
        _mm_add_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "sse2")]
    fn sub(a: __m128d, b: __m128d) -> __m128d {
        _mm_sub_pd(a, b)
    }
    #[inline]
    #[target_feature(enable = "sse2")]
    fn mul(a: __m128d, b: __m128d) -> __m128d {
        _mm_mul_pd(a, b)
    }
    /// `if mask { a } else { b }` lane by lane, `mask` all ones or all zeros per lane.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn choose(mask: __m128i, a: __m128d, b: __m128d) -> __m128d {
        let mask = _mm_castsi128_pd(mask);
        _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b))
    }
    /// The high 32-bit word of each lane, in the low word of the lane (the
    /// high word 0), like musl's `(bits >> 32) as u32`.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn high_word(x: __m128d) -> __m128i {
        _mm_srli_epi64::<32>(_mm_castpd_si128(x))
    }
    /// A per-lane mask from a 32-bit comparison made in each lane's low word.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn widen(low_word_mask: __m128i) -> __m128i {
        _mm_shuffle_epi32::<0b10_10_00_00>(low_word_mask)
    }
    /// `a > b` on the low words (both below 2^31, so signed is unsigned).
    #[inline]
    #[target_feature(enable = "sse2")]
    fn above(a: __m128i, b: i32) -> __m128i {
        widen(_mm_cmpgt_epi32(a, _mm_set1_epi32(b)))
    }
    /// `a == b` on the low words.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn equal(a: __m128i, b: i32) -> __m128i {
        widen(_mm_cmpeq_epi32(a, _mm_set1_epi32(b)))
    }

    /// The terms both forms of musl's `__sin` share: `(z, v, r)`.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn sin_terms(x: __m128d) -> (__m128d, __m128d, __m128d) {
        let z = mul(x, x);
        let w = mul(z, z);
        // S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
        let r = add(
            add(splat(S2), mul(z, add(splat(S3), mul(z, splat(S4))))),
            mul(mul(z, w), add(splat(S5), mul(z, splat(S6)))),
        );
        (z, mul(z, x), r)
    }

    /// musl's `__sin(x, y, 1)`.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn k_sin(x: __m128d, y: __m128d) -> __m128d {
        let (z, v, r) = sin_terms(x);
        // x - ((z * (0.5 * y - v * r) - y) - v * S1)
        let inner = sub(mul(splat(0.5), y), mul(v, r));
        sub(x, sub(sub(mul(z, inner), y), mul(v, splat(S1))))
    }

    /// musl's `__sin(x, 0, 0)`.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn k_sin_unreduced(x: __m128d) -> __m128d {
        let (z, v, r) = sin_terms(x);
        // x + v * (S1 + z * r)
        add(x, mul(v, add(splat(S1), mul(z, r))))
    }

    /// musl's `__cos(x, y)`.
    #[inline]
    #[target_feature(enable = "sse2")]
    fn k_cos(x: __m128d, y: __m128d) -> __m128d {
        let z = mul(x, x);
        let w = mul(z, z);
        // z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
        let r = add(
            mul(z, add(splat(C1), mul(z, add(splat(C2), mul(z, splat(C3)))))),
            mul(
                mul(w, w),
                add(splat(C4), mul(z, add(splat(C5), mul(z, splat(C6))))),
            ),
        );
        let hz = mul(splat(0.5), z);
        let w = sub(splat(1.0), hz);
        // w + (((1.0 - w) - hz) + (z * r - x * y))
        add(
            w,
            add(sub(sub(splat(1.0), w), hz), sub(mul(z, r), mul(x, y))),
        )
    }

    /// `libm::sin` of both lanes of `x` (see the module docs).
    #[inline]
    #[target_feature(enable = "sse2")]
    pub(super) fn sin_vector(x: __m128d) -> __m128d {
        let (y, lanes) = fast_path(x);
        if lanes == 0 {
            y
        } else {
            libm_lanes(x, y, lanes)
        }
    }

    /// The lanes of `x` this port answers in `y`, and a bit per lane (bit i
    /// for lane i) that libm must answer instead.
    #[inline]
    #[target_feature(enable = "sse2")]
    pub(super) fn fast_path(x: __m128d) -> (__m128d, i32) {
        let word = high_word(x);
        let sign = _mm_srli_epi32::<31>(word);
        let ix = _mm_and_si128(word, _mm_set1_epi32(0x7fff_ffff));
        let small = _mm_xor_si128(above(ix, 0x3fe9_21fb), _mm_set1_epi32(-1));
        let tiny = _mm_xor_si128(above(ix, 0x3e4f_ffff), _mm_set1_epi32(-1));
        let unreduced = |y| choose(tiny, x, choose(small, k_sin_unreduced(x), y));
        // Both lanes below π/4: no reduction (a branch on the magnitude, as
        // musl's, but one for two lanes).
        let small_lanes = _mm_movemask_pd(_mm_castsi128_pd(small));
        if small_lanes == 0b11 {
            return (unreduced(x), 0);
        }

        // The reduced argument: the fixed multiples n = ±1…±4 below
        // 9π/4, rint(x·2/π) above, as `__rem_pio2` picks them.
        let rounded = add(mul(x, splat(INV_PIO2)), splat(TO_INT));
        let medium_n = sub(rounded, splat(TO_INT));
        let fixed_n = choose(
            above(ix, 0x400f_6a7a),
            choose(above(ix, 0x4015_fdbc), splat(4.0), splat(3.0)),
            choose(above(ix, 0x4002_d97c), splat(2.0), splat(1.0)),
        );
        let negative = widen(_mm_cmpeq_epi32(sign, _mm_set1_epi32(1)));
        let fixed_n = choose(negative, _mm_xor_pd(fixed_n, splat(-0.0)), fixed_n);
        let medium = above(ix, 0x401c_463b);
        let n = choose(medium, medium_n, fixed_n);
        let r = sub(x, mul(n, splat(PIO2_1)));
        let w = mul(n, splat(PIO2_1T));
        let y0 = sub(r, w);
        // musl's second round, for medium arguments whose first-round
        // remainder lost more than 16 bits (most of them above 2^16).
        let ex = _mm_srli_epi32::<20>(ix);
        let lost = |y0| {
            let ey = _mm_and_si128(_mm_srli_epi32::<20>(high_word(y0)), _mm_set1_epi32(0x7ff));
            _mm_sub_epi32(ex, ey)
        };
        let second_round = _mm_and_si128(medium, above(lost(y0), 16));
        // Taken by large arguments only, so a branch keeps it off the
        // common path's dependency chain.
        let (r, w, y0, third_round) = if _mm_movemask_pd(_mm_castsi128_pd(second_round)) == 0 {
            (r, w, y0, _mm_setzero_si128())
        } else {
            let w2 = mul(n, splat(PIO2_2));
            let r2 = sub(r, w2);
            let w2 = sub(mul(n, splat(PIO2_2T)), sub(sub(r, r2), w2));
            let y0_2 = sub(r2, w2);
            let third_round = _mm_and_si128(second_round, above(lost(y0_2), 49));
            (
                choose(second_round, r2, r),
                choose(second_round, w2, w),
                choose(second_round, y0_2, y0),
                third_round,
            )
        };
        let y1 = sub(sub(r, y0), w);

        // n & 3 from the bits of n + 1.5·2^52 (exact for |n| < 2^51).
        let quadrant = _mm_castpd_si128(add(n, splat(TO_INT)));
        let odd = widen(_mm_cmpeq_epi32(
            _mm_and_si128(quadrant, _mm_set1_epi32(1)),
            _mm_set1_epi32(1),
        ));
        let flip = widen(_mm_cmpeq_epi32(
            _mm_and_si128(quadrant, _mm_set1_epi32(2)),
            _mm_set1_epi32(2),
        ));
        let kernel = choose(odd, k_cos(y0, y1), k_sin(y0, y1));
        let reduced = choose(flip, _mm_xor_pd(kernel, splat(-0.0)), kernel);

        let not_finite = above(ix, 0x7fef_ffff);
        let y = if small_lanes == 0 {
            reduced
        } else {
            unreduced(reduced)
        };
        let y = choose(not_finite, sub(x, x), y);

        // Lanes libm computes otherwise: huge, the cancellation words of
        // the fixed multiples, medium arguments needing a second round.
        let beyond = above(ix, 0x4139_21fa);
        let huge = _mm_andnot_si128(not_finite, beyond);
        let fixed = _mm_andnot_si128(medium, above(ix, 0x3fe9_21fb));
        let near_multiple = _mm_or_si128(
            _mm_and_si128(
                _mm_xor_si128(above(ix, 0x400f_6a7a), _mm_set1_epi32(-1)),
                equal(_mm_and_si128(ix, _mm_set1_epi32(0xfffff)), 0x921fb),
            ),
            _mm_or_si128(equal(ix, 0x4012_d97c), equal(ix, 0x4019_21fb)),
        );
        let third_round = _mm_andnot_si128(beyond, third_round);
        let elsewhere = _mm_or_si128(
            huge,
            _mm_or_si128(_mm_and_si128(fixed, near_multiple), third_round),
        );
        (y, _mm_movemask_pd(_mm_castsi128_pd(elsewhere)))
    }

    /// `y` with the lanes set in `lanes` (bit i for lane i) replaced by
    /// `libm::sin` of `x`'s.
    #[cold]
    #[inline(never)]
    fn libm_lanes(x: __m128d, y: __m128d, lanes: i32) -> __m128d {
        let mut xs = [0.0; 2];
        let mut ys = [0.0; 2];
        // SAFETY: arrays of two f64.
        unsafe {
            _mm_storeu_pd(xs.as_mut_ptr(), x);
            _mm_storeu_pd(ys.as_mut_ptr(), y);
        }
        for lane in 0..2 {
            if lanes & (1 << lane) != 0 {
                ys[lane] = ops::sin(xs[lane]);
            }
        }
        // SAFETY: an array of two f64.
        unsafe { _mm_loadu_pd(ys.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    //! Bit-identity with `libm::sin`, lane by lane: the hard requirement
    //! of this port (every committed result depends on these bits).

    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// Checks both lanes of every pair of `xs` taken side by side (and each
    /// alone), so a lane's answer never depends on its neighbour's path.
    fn check(xs: &[f64]) {
        for pair in xs.chunks(2) {
            let x = [pair[0], *pair.last().expect("a chunk")];
            let got = sin_pair(x);
            for lane in 0..2 {
                let want = libm::sin(x[lane]);
                assert_eq!(
                    got[lane].to_bits(),
                    want.to_bits(),
                    "sin({:e} = {:#018x}) in lane {lane}: {:#018x}, libm {:#018x}",
                    x[lane],
                    x[lane].to_bits(),
                    got[lane].to_bits(),
                    want.to_bits()
                );
            }
        }
        for &x in xs {
            assert_eq!(sin(x).to_bits(), libm::sin(x).to_bits(), "sin({x:e})");
        }
    }

    /// The high words where musl's branches change, each with its neighbours.
    const THRESHOLDS: [u32; 10] = [
        0x0010_0000, // subnormal
        0x3e50_0000, // |x| < 2^-26
        0x3fe9_21fb, // π/4
        0x4002_d97c, // 3π/4
        0x400f_6a7a, // 5π/4
        0x4012_d97c, // 3π/2
        0x4015_fdbc, // 7π/4
        0x4019_21fb, // 2π
        0x401c_463b, // 9π/4
        0x4139_21fb, // 2^20·π/2: the slow reduction
    ];

    #[test]
    fn special_values_give_libms_bits() {
        let mut xs = vec![
            0.0,
            f64::from_bits(1),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            f64::MIN_POSITIVE,
            f64::EPSILON,
            1.0,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            3.0 * std::f64::consts::FRAC_PI_2,
            std::f64::consts::TAU,
            1e6,
            1e22,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001), // signalling NaN
            f64::from_bits(0x7ff8_dead_beef_0001), // NaN with a payload
        ];
        xs.extend(xs.clone().iter().map(|x| -x));
        for word in THRESHOLDS.iter().flat_map(|&t| t - 2..=t + 2) {
            for low in [0, 1, 0x8000_0000, 0xffff_fffe, 0xffff_ffff] {
                let bits = (u64::from(word) << 32) | low;
                xs.push(f64::from_bits(bits));
                xs.push(-f64::from_bits(bits));
            }
        }
        // Every high word whose low 20 bits are musl's cancellation pattern.
        for top in 0..0x402u32 {
            let bits = ((u64::from(top) << 20) | 0x921fb) << 32;
            xs.extend([f64::from_bits(bits), -f64::from_bits(bits | 0x1234_5678)]);
        }
        check(&xs);
        assert_eq!(sin(-0.0).to_bits(), (-0.0f64).to_bits());
    }

    /// Around every multiple k·π/2 up to 2^20·π/2, where the fast reduction
    /// ends: the nearest doubles, and points at 2^-j relative distance,
    /// where musl's second and third reduction rounds start.
    #[test]
    fn dense_sweep_around_multiples_of_half_pi() {
        let mut xs = Vec::with_capacity(64);
        for k in 1..=(1u32 << 20) + 8 {
            xs.clear();
            let center = f64::from(k) * std::f64::consts::FRAC_PI_2;
            let bits = center.to_bits();
            for d in 0..4 {
                xs.extend([f64::from_bits(bits + d), f64::from_bits(bits - d - 1)]);
            }
            // Fewer far points for most k keeps the sweep to seconds.
            let far = if k % 64 == 0 || k < 4096 {
                1..=52
            } else {
                17..=20
            };
            for j in far {
                let offset = center * 2f64.powi(-j);
                xs.extend([center + offset, center - offset]);
            }
            let both: Vec<f64> = xs.iter().flat_map(|&x| [x, -x]).collect();
            check(&both);
        }
    }

    /// Random arguments of every exponent, both signs, and huge ones.
    #[test]
    fn random_arguments_of_every_exponent() {
        let mut rng = StdRng::seed_from_u64(0x5e17_0028);
        let mut xs = Vec::with_capacity(2 * 1024);
        for exponent in 0..=0x7ffu64 {
            xs.clear();
            for _ in 0..1024 {
                let mantissa = rng.random::<u64>() & 0x000f_ffff_ffff_ffff;
                let sign = rng.random::<u64>() & (1 << 63);
                xs.push(f64::from_bits(sign | (exponent << 52) | mantissa));
            }
            check(&xs);
        }
        // Uniform in the ranges controllers see, and beyond the fast reduction.
        for (low, high) in [(-10.0, 10.0), (-1e3, 1e3), (-2e6, 2e6), (1e6, 1e300)] {
            let xs: Vec<f64> = (0..100_000).map(|_| rng.random_range(low..high)).collect();
            check(&xs);
        }
    }

    /// The port answers almost every argument a controller produces itself
    /// (otherwise the tests above would test libm against itself).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_fast_path_answers_almost_every_argument() {
        use core::arch::x86_64::_mm_set1_pd;
        let mut rng = StdRng::seed_from_u64(28);
        for (low, high) in [(-1.0, 1.0), (-10.0, 10.0), (-1e5, 1e5)] {
            let elsewhere = (0..100_000)
                .filter(|_| {
                    let x = rng.random_range(low..high);
                    // SAFETY: SSE2 is part of the x86-64 baseline.
                    unsafe { imp::fast_path(_mm_set1_pd(x)).1 != 0 }
                })
                .count();
            assert!(
                elsewhere < 100,
                "{elsewhere} of 100000 in {low}..{high} left to libm"
            );
        }
    }

    /// A lane that libm must answer beside one this port answers, in both orders.
    #[test]
    fn mixed_lanes_keep_their_own_bits() {
        let fast = [0.5, -2.0, 7.0, 1e5, f64::NAN, -0.0];
        let slow = [
            1e7,
            -1e300,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::PI,
        ];
        for &a in &fast {
            for &b in &slow {
                check(&[a, b, b, a, b, b]);
            }
        }
    }
}
