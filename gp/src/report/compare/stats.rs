//! The statistics of a comparison: the median and range of a metric over
//! one cell's runs, and the two-sided Wilcoxon–Mann–Whitney rank-sum test
//! of a variant against the baseline, exact for every sample size.
//!
//! The exact null distribution of the rank sum is counted by dynamic
//! programming over the pooled sample's (doubled) mid-ranks, so ties, which
//! are common here (D = 0, equal node counts, the same penalized J), are
//! handled without the normal approximation. With the few runs a cell has,
//! an exact p is the only honest one.
//!
//! A comparison makes many tests at once (metrics × variants ×
//! configurations), so some raw p fall below 0.05 by chance alone:
//! [`holm`] (family-wise error) and [`benjamini_hochberg`] (false
//! discovery rate) adjust a family of p-values for that.
//!
//! A share of runs (how many of n reach the paper's J_minPID) comes with
//! its exact Clopper–Pearson interval, [`clopper_pearson`], which holds its
//! coverage at every n, where the normal approximation fails at 0 of 10.

use crate::median::median;

/// The median, minimum and maximum of a sample (`None` when it is empty).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    pub n: usize,
    #[serde(serialize_with = "crate::json_float::finite_or_null")]
    pub median: f64,
    #[serde(serialize_with = "crate::json_float::finite_or_null")]
    pub min: f64,
    #[serde(serialize_with = "crate::json_float::finite_or_null")]
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (NaN values are left out: a case not simulated).
    pub fn of(values: &[f64]) -> Option<Spread> {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
        sorted.sort_by(f64::total_cmp);
        Some(Spread {
            n: sorted.len(),
            median: median(&sorted)?,
            min: *sorted.first()?,
            max: *sorted.last()?,
        })
    }
}

/// The two-sided p-value of the rank-sum test of samples `a` and `b`: the
/// probability, under the hypothesis that all values come from one
/// distribution, of a rank sum of `a` at least as far from its expectation
/// as the one observed. `None` when either sample is empty. NaN values are
/// left out; ±∞ rank like any other value.
pub fn rank_sum_p(a: &[f64], b: &[f64]) -> Option<f64> {
    let a: Vec<f64> = a.iter().copied().filter(|v| !v.is_nan()).collect();
    let b: Vec<f64> = b.iter().copied().filter(|v| !v.is_nan()).collect();
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let ranks = doubled_midranks(&a, &b);
    let (n1, total) = (a.len(), ranks.len());
    // Doubled ranks are integers: 2 × the mid-rank of a tie group.
    let observed: u64 = ranks[..n1].iter().sum();
    let max_sum: u64 = ranks.iter().sum();
    // ways[k][s]: subsets of k of the pooled values whose doubled ranks sum to s.
    let mut ways = vec![vec![0f64; max_sum as usize + 1]; n1 + 1];
    ways[0][0] = 1.0;
    for (seen, &r) in ranks.iter().enumerate() {
        for k in (1..=n1.min(seen + 1)).rev() {
            let (lower, upper) = ways.split_at_mut(k);
            let (from, to) = (&lower[k - 1], &mut upper[0]);
            for s in (r as usize..=max_sum as usize).rev() {
                to[s] += from[s - r as usize];
            }
        }
    }
    let all: f64 = ways[n1].iter().sum();
    // E[sum] = n1 (N + 1) / 2 in ranks, so n1 (N + 1) in doubled ranks.
    let expected = (n1 * (total + 1)) as i64;
    let distance = |s: u64| (s as i64 - expected).abs();
    let far: f64 = ways[n1]
        .iter()
        .enumerate()
        .filter(|&(s, _)| distance(s as u64) >= distance(observed))
        .map(|(_, w)| w)
        .sum();
    Some((far / all).min(1.0))
}

/// The order of `p` from the smallest (ties in their given order).
fn ascending(p: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    order
}

/// Holm's step-down adjusted p-values, in the order of `p`: the k-th
/// smallest p times (m − k + 1), kept non-decreasing, at most 1. Rejecting
/// where the adjusted p is below α holds the chance of any false
/// rejection in the family at α.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut adjusted = vec![0.0; m];
    let mut running = 0f64;
    for (k, &i) in ascending(p).iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// Benjamini–Hochberg adjusted p-values (q-values), in the order of `p`:
/// the k-th smallest p times m / k, kept non-decreasing from the largest
/// down, at most 1. Rejecting where q is below α holds the expected share
/// of false discoveries among the rejections at α.
pub fn benjamini_hochberg(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut adjusted = vec![0.0; m];
    let mut running = 1f64;
    for (k, &i) in ascending(p).iter().enumerate().rev() {
        running = running.min((p[i] * m as f64 / (k + 1) as f64).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

/// P(X ≤ k) for X binomial with `n` trials and success probability `p`
/// in (0, 1), summed in log space so that no term underflows early; libm's
/// `exp` and `log` give the same bits on every CPU.
fn binomial_cdf(k: usize, n: usize, p: f64) -> f64 {
    let (ln_p, ln_q) = (libm::log(p), libm::log1p(-p));
    let mut ln_term = n as f64 * ln_q;
    let mut sum = 0.0;
    for i in 0..=k.min(n) {
        sum += libm::exp(ln_term);
        ln_term += libm::log((n - i) as f64 / (i + 1) as f64) + ln_p - ln_q;
    }
    sum.min(1.0)
}

/// The p in (0, 1) where the decreasing `f` crosses `target`, by bisection
/// to the last bit.
fn bisect_decreasing(f: impl Fn(f64) -> f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The exact (Clopper–Pearson) two-sided 95 % interval of a binomial share
/// with `k` successes in `n` trials: the p whose upper tail P(X ≥ k) is
/// 2.5 % and the p whose lower tail P(X ≤ k) is 2.5 %, with the bounds 0
/// at k = 0 and 1 at k = n. `None` when `n` is 0 or `k` exceeds it.
pub fn clopper_pearson(k: usize, n: usize) -> Option<(f64, f64)> {
    const TAIL: f64 = 0.025;
    if n == 0 || k > n {
        return None;
    }
    // P(X ≥ k) = 1 − P(X ≤ k − 1) grows with p, so 1 − it falls.
    let low = if k == 0 {
        0.0
    } else {
        bisect_decreasing(|p| binomial_cdf(k - 1, n, p), 1.0 - TAIL)
    };
    let high = if k == n {
        1.0
    } else {
        bisect_decreasing(|p| binomial_cdf(k, n, p), TAIL)
    };
    Some((low, high))
}

/// Twice the mid-rank (from 1) of every value of `a` then `b` in the pooled
/// sample: equal values share the mean of their ranks.
fn doubled_midranks(a: &[f64], b: &[f64]) -> Vec<u64> {
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let mut order: Vec<usize> = (0..pooled.len()).collect();
    order.sort_by(|&i, &j| pooled[i].total_cmp(&pooled[j]));
    let mut ranks = vec![0u64; pooled.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && pooled[order[end]] == pooled[order[start]] {
            end += 1;
        }
        // Ranks start + 1 … end; twice their mean is start + 1 + end.
        for &i in &order[start..end] {
            ranks[i] = (start + 1 + end) as u64;
        }
        start = end;
    }
    ranks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_matches_its_closed_forms_and_symmetry() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // 0 of n: the upper bound solves (1 − p)^n = 2.5 %.
        let (lo, hi) = clopper_pearson(0, 10).unwrap();
        assert_eq!(lo, 0.0);
        assert!(close(hi, 1.0 - 0.025f64.powf(0.1)), "{hi}");
        assert!((hi - 0.3085).abs() < 1e-4, "the issue's 31 %: {hi}");
        // 1 of n: the lower bound solves 1 − (1 − p)^n = 2.5 %.
        let (lo, _) = clopper_pearson(1, 20).unwrap();
        assert!(close(lo, 1.0 - 0.975f64.powf(1.0 / 20.0)), "{lo}");
        // n of n mirrors 0 of n, and k of n mirrors n − k of n.
        let (lo, hi) = clopper_pearson(10, 10).unwrap();
        assert_eq!(hi, 1.0);
        assert!(close(lo, 0.025f64.powf(0.1)), "{lo}");
        let (a_lo, a_hi) = clopper_pearson(38, 100).unwrap();
        let (b_lo, b_hi) = clopper_pearson(62, 100).unwrap();
        assert!(close(a_lo, 1.0 - b_hi) && close(a_hi, 1.0 - b_lo));
        // The paper's NA02 share, 38 of 100 (an independent computation).
        assert!((a_lo - 0.284767).abs() < 1e-6 && (a_hi - 0.482539).abs() < 1e-6);
        assert_eq!(clopper_pearson(1, 0), None);
        assert_eq!(clopper_pearson(3, 2), None);
    }

    /// The p-value by enumerating every split of the pooled sample.
    fn brute_force_p(a: &[f64], b: &[f64]) -> f64 {
        let ranks = doubled_midranks(a, b);
        let (n1, n) = (a.len(), ranks.len());
        let expected = (n1 * (n + 1)) as i64;
        let observed: u64 = ranks[..n1].iter().sum();
        let distance = |s: u64| (s as i64 - expected).abs();
        let (mut far, mut all) = (0u64, 0u64);
        for mask in 0u32..(1 << n) {
            if mask.count_ones() as usize != n1 {
                continue;
            }
            let s: u64 = (0..n)
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| ranks[i])
                .sum();
            all += 1;
            far += u64::from(distance(s) >= distance(observed));
        }
        far as f64 / all as f64
    }

    #[test]
    fn complete_separation_of_five_and_five_gives_two_in_252() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [6.0, 7.0, 8.0, 9.0, 10.0];
        let p = rank_sum_p(&a, &b).unwrap();
        assert!((p - 2.0 / 252.0).abs() < 1e-15, "{p}");
        assert_eq!(rank_sum_p(&b, &a), Some(p));
        // Three against two, apart: 2 of the C(5, 3) = 10 splits are as extreme.
        assert_eq!(rank_sum_p(&[1.0, 2.0, 3.0], &[4.0, 5.0]), Some(0.2));
        // A rank sum at its expectation.
        assert_eq!(rank_sum_p(&[1.0, 3.0, 5.0], &[2.0, 4.0]), Some(1.0));
    }

    #[test]
    fn identical_samples_give_one() {
        assert_eq!(rank_sum_p(&[0.0, 0.0, 0.0], &[0.0, 0.0]), Some(1.0));
        assert_eq!(rank_sum_p(&[1.0, 2.0], &[1.0, 2.0]), Some(1.0));
    }

    #[test]
    fn agrees_with_enumeration_with_ties_and_infinities() {
        let cases: [(&[f64], &[f64]); 4] = [
            (&[0.0, 0.0, 3.0, 7.0, 1e6], &[0.0, 2.0, 2.0, 1e6, 1e6]),
            (&[f64::INFINITY, 1.0, 5.0], &[2.0, 3.0, 4.0, 6.0, 7.0, 8.0]),
            (&[4.0, 4.0, 4.0, 1.0], &[4.0, 2.0, 9.0, 9.0, 9.0, 0.5, 4.0]),
            (&[1.5], &[0.5, 2.5, 3.5]),
        ];
        for (a, b) in cases {
            let p = rank_sum_p(a, b).unwrap();
            let expected = brute_force_p(a, b);
            assert!(
                (p - expected).abs() < 1e-12,
                "{a:?} {b:?}: {p} vs {expected}"
            );
        }
    }

    #[test]
    fn empty_samples_and_nan_are_left_out() {
        assert_eq!(rank_sum_p(&[], &[1.0]), None);
        assert_eq!(rank_sum_p(&[f64::NAN], &[1.0]), None);
        assert_eq!(
            rank_sum_p(&[1.0, f64::NAN, 2.0], &[3.0, 4.0]),
            rank_sum_p(&[1.0, 2.0], &[3.0, 4.0])
        );
        assert_eq!(Spread::of(&[f64::NAN]), None);
        let s = Spread::of(&[3.0, f64::NAN, 1.0, 2.0]).unwrap();
        assert_eq!((s.n, s.median, s.min, s.max), (3, 2.0, 1.0, 3.0));
    }

    #[test]
    fn corrections_agree_with_their_definitions() {
        // R: p.adjust(c(0.01, 0.04, 0.03, 0.005), "holm") and "BH".
        let p = [0.01, 0.04, 0.03, 0.005];
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        assert!(
            close(&holm(&p), &[0.03, 0.06, 0.06, 0.02]),
            "{:?}",
            holm(&p)
        );
        assert!(
            close(&benjamini_hochberg(&p), &[0.02, 0.04, 0.04, 0.02]),
            "{:?}",
            benjamini_hochberg(&p)
        );
        // Capped at 1, never below the raw p, Holm never below BH.
        let p = [0.9, 0.008, 0.5, 0.008, 1.0, 0.2];
        let (h, q) = (holm(&p), benjamini_hochberg(&p));
        for i in 0..p.len() {
            assert!(
                p[i] <= q[i] && q[i] <= h[i] && h[i] <= 1.0,
                "{i}: {} {} {}",
                p[i],
                q[i],
                h[i]
            );
        }
        assert_eq!(h[4], 1.0);
        // 88 tests of 5 runs against 5: the smallest p, 2/252, survives neither.
        let mut p = vec![0.5; 88];
        p[..6].fill(2.0 / 252.0);
        assert!(benjamini_hochberg(&p)[0] > 0.05 && holm(&p)[0] > 0.05);
        assert!(holm(&[]).is_empty() && benjamini_hochberg(&[]).is_empty());
        assert_eq!(holm(&[0.03]), vec![0.03]);
    }

    #[test]
    fn larger_samples_stay_exact_and_fast() {
        // 40 against 40: C(80, 40) ≈ 1.1e23 splits, counted, not enumerated.
        let a: Vec<f64> = (0..40).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..40).map(|i| i as f64 + 0.5).collect();
        let p = rank_sum_p(&a, &b).unwrap();
        // The normal approximation gives about 0.89 for this shift of half a rank.
        assert!(p > 0.8 && p <= 1.0, "{p}");
    }
}
