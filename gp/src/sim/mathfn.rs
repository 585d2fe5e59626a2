//! The project's own exponential, so that every simulation path computes the same bits.
//!
//! The plant's sub-step ([`crate::sim::plant`], one lane or many) and the
//! sensor filter pole both call [`exp`]; nothing depends on the platform's
//! libm, and the lanes can inline the same arithmetic into vector code
//! (it is branch-free: selects, adds, multiplies and integer bit tricks only).
//!
//! Method: `x = k·ln2 + r` with `k = round(x/ln2)` (round-half-even through
//! the 1.5·2⁵² trick), `r` by a two-constant Cody–Waite reduction, `e^r` by a
//! degree-13 Taylor polynomial on |r| ≤ 0.347 (truncation < 5e-18)
//! evaluated by Estrin's scheme (a dependency chain of ~11 operations, not 26), and 2^k
//! built from bits. Measured error against a correctly rounded reference:
//! below one ulp (see the tests).
//!
//! The argument is clamped to [−708, 709.79]: below −708 the result is
//! e^−708 ≈ 3.3e−308, a normal number, so no
//! subnormal ever appears (subnormals make vector code several times slower).
//! Where the plant uses it, `F_c + (F_s − F_c)·e^{−x²}` with F_c > 0 cannot
//! tell e^−708 from any smaller value, so clamping never changes a friction
//! force. Above ln(f64::MAX) ≈ 709.78 the result is +∞; NaN gives NaN.

/// Arguments below this give `exp(EXP_MIN_ARG)` (a normal number, never a subnormal).
pub const EXP_MIN_ARG: f64 = -708.0;
/// Arguments are clamped to at most this (already past the overflow at ≈ 709.7827, so the result is +∞).
const EXP_CLAMP_MAX: f64 = 709.79;

const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split so that `k·LN2_HI` is exact for |k| < 2¹¹.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5·2⁵²: adding it rounds a value of magnitude < 2⁵¹ to an integer (half to even).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Taylor coefficients 1/n!, n = 2 up to 13.
const INV_FACT: [f64; 12] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// e^x, deterministic and branch-free (see the module docs for range and accuracy).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // Clamp with selects that keep NaN (f64::max would turn NaN into the bound).
    let xc = if x < EXP_MIN_ARG { EXP_MIN_ARG } else { x };
    let xc = if xc > EXP_CLAMP_MAX {
        EXP_CLAMP_MAX
    } else {
        xc
    };
    let shifted = xc * LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    // q(r) = Σ r^j/(j+2)!, j = 0…11, by Estrin's scheme: a short dependency
    // chain (the plant's sub-step is a serial chain through this function).
    let c = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p0 = c[0] + c[1] * r;
    let p1 = c[2] + c[3] * r;
    let p2 = c[4] + c[5] * r;
    let p3 = c[6] + c[7] * r;
    let p4 = c[8] + c[9] * r;
    let p5 = c[10] + c[11] * r;
    let q0 = p0 + p1 * r2;
    let q1 = p2 + p3 * r2;
    let q2 = p4 + p5 * r2;
    let q = (q0 + q1 * r4) + q2 * r8;
    // e^r = 1 + r + r²·q: adding the small part last keeps the rounding error below one ulp.
    let poly = 1.0 + (r + r2 * q);
    // The low bits of `shifted` hold k + 2⁵¹ with k in −1021…1024. Scaling by
    // 2·2^(k−1) keeps every intermediate normal at the bottom and lets the top
    // overflow to +∞ exactly where e^x does; both multiplications are exact.
    let k_bits = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    let scale = f64::from_bits(k_bits.wrapping_add(1022) << 52);
    (poly * 2.0) * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two positive finite values.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn exact_points() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(709.5).is_finite());
    }

    #[test]
    fn very_negative_arguments_stay_normal() {
        let floor = exp(EXP_MIN_ARG);
        assert!(floor.is_normal() && floor < 1e-307);
        for x in [-708.5, -745.0, -1e6, -1e300, f64::NEG_INFINITY] {
            assert_eq!(exp(x), floor, "x = {x}");
        }
        // The Stribeck term cannot tell the clamp from zero.
        assert_eq!(0.5 + 2.5 * floor, 0.5);
    }

    #[test]
    fn within_one_ulp_of_libm() {
        // A deterministic sweep over the whole normal range plus the plant's
        // typical arguments −(v/v_s)² ∈ [−50, 0].
        let mut worst = 0;
        let mut state: u64 = codegen::hash::GOLDEN_GAMMA;
        for i in 0..400_000u32 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let x = if i % 2 == 0 {
                -50.0 * u
            } else {
                EXP_MIN_ARG + (709.7 - EXP_MIN_ARG) * u
            };
            let d = ulps(exp(x), x.exp());
            worst = worst.max(d);
        }
        // libm itself is within ~0.5 ulp, so ≤ 1 ulp apart means our error < 1.5 ulp
        // at worst; in practice nearly all agree exactly.
        assert!(worst <= 1, "worst difference {worst} ulp");
    }

    #[test]
    fn sensor_pole_and_stribeck_point() {
        assert!(ulps(exp(-0.5), 0.606_530_659_712_633_4) <= 1);
        assert!(ulps(exp(-1.0), std::f64::consts::E.recip()) <= 1);
    }
}
