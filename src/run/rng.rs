//! The one source of randomness: a seeded PCG generator with documented sampling.
//!
//! Every random number of a run comes from a [`RunRng`], seeded once per repetition from
//! the suite seed and the run's identity (see [`crate::suite::seed`]). The sampling
//! methods are written here rather than taken from `rand`'s distributions so that the
//! mapping from generator output to numbers is fixed by this crate, platform-independent,
//! and cannot change under a dependency update:
//!
//! * [`RunRng::uniform`] is `(next_u64 >> 11) * 2^-53`, a double in `[0, 1)`;
//! * [`RunRng::below`] is Lemire's nearly-divisionless method, unbiased, in `[0, n)`;
//! * [`RunRng::normal`] is the Box-Muller transform of two uniforms (cosine branch only).

use rand_pcg::Pcg64Mcg;
use rand_pcg::rand_core::{Rng, SeedableRng};

/// The generator of one repetition (PCG, 128-bit MCG state, XSL-RR 64-bit output).
#[derive(Clone, Debug)]
pub struct RunRng(Pcg64Mcg);

impl RunRng {
    /// A generator from 16 seed bytes (little-endian 128-bit state).
    pub fn from_seed(seed: [u8; 16]) -> Self {
        RunRng(Pcg64Mcg::from_seed(seed))
    }

    /// A generator from a `u64`, for tests and benchmarks.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut bytes = [0u8; 16];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        bytes[8..].copy_from_slice(&(!seed).to_le_bytes());
        Self::from_seed(bytes)
    }

    /// The next raw 64-bit output.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// A uniform double in `[0, 1)` with 53 random bits.
    #[inline(always)]
    pub fn uniform(&mut self) -> f64 {
        Self::uniform_of(self.next_u64())
    }

    /// The uniform double that [`RunRng::uniform`] makes of the raw output `x`: its top
    /// 53 bits over `2^53`.
    #[inline(always)]
    pub fn uniform_of(x: u64) -> f64 {
        (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// `true` with probability `p` (`p <= 0` never, `p >= 1` always).
    #[inline(always)]
    pub fn bernoulli(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// A standard normal draw: `sqrt(-2 ln(1 - u1)) * cos(2 pi u2)` from two uniforms
    /// (`1 - u1` is in `(0, 1]`, so the logarithm is finite).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A uniform integer in `[0, n)`; `n` must be positive.
    #[inline(always)]
    pub fn below(&mut self, n: usize) -> usize {
        debug_assert!(n > 0);
        let n = n as u64;
        let mut m = (self.next_u64() as u128) * (n as u128);
        let mut low = m as u64;
        if low < n {
            let threshold = n.wrapping_neg() % n;
            while low < threshold {
                m = (self.next_u64() as u128) * (n as u128);
                low = m as u64;
            }
        }
        (m >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_in_unit_interval_and_below_is_in_range() {
        let mut r = RunRng::seed_from_u64(7);
        let mut counts = [0usize; 5];
        for _ in 0..50_000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            counts[r.below(5)] += 1;
        }
        // each bucket expects 10 000; 5 standard deviations is about 450
        for c in counts {
            assert!((c as i64 - 10_000).abs() < 450, "{counts:?}");
        }
    }

    #[test]
    fn normal_has_mean_zero_and_unit_variance() {
        let mut r = RunRng::seed_from_u64(11);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.normal();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // standard errors: 1/sqrt(n) ~ 0.0022 for the mean, sqrt(2/n) ~ 0.0032 for the variance
        assert!(mean.abs() < 0.012, "{mean}");
        assert!((var - 1.0).abs() < 0.016, "{var}");
    }

    #[test]
    fn same_seed_same_stream() {
        let mut a = RunRng::seed_from_u64(42);
        let mut b = RunRng::seed_from_u64(42);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }
}
