//! numpy's legacy random generator (`np.random.seed` / `RandomState`), bit for bit: the MT19937
//! Mersenne Twister seeded with `init_genrand` (what `RandomState.seed(int)` does), doubles with 53
//! random bits as `random_sample` draws them, and `choice(a, p=p)` as a normalised cumulative sum
//! searched with `side='right'`. The authors' abstract simulation draws every jam, verdict and risk
//! bin from one such stream seeded 42.

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER: u32 = 0x8000_0000;
const LOWER: u32 = 0x7fff_ffff;

/// numpy's legacy `RandomState`, the parts the authors' simulation uses.
#[derive(Clone)]
pub struct NpRandom {
    mt: [u32; N],
    i: usize,
}

impl std::fmt::Debug for NpRandom {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NpRandom {{ pos: {} }}", self.i)
    }
}

impl NpRandom {
    /// `np.random.seed(seed)` with an integer seed (`mt19937_seed`, i.e. `init_genrand`).
    pub fn seed(seed: u32) -> Self {
        let mut mt = [0u32; N];
        mt[0] = seed;
        for k in 1..N {
            mt[k] = 1_812_433_253u32
                .wrapping_mul(mt[k - 1] ^ (mt[k - 1] >> 30))
                .wrapping_add(k as u32);
        }
        Self { mt, i: N }
    }

    fn refill(&mut self) {
        for k in 0..N {
            let y = (self.mt[k] & UPPER) | (self.mt[(k + 1) % N] & LOWER);
            let mag = if y & 1 == 1 { MATRIX_A } else { 0 };
            self.mt[k] = self.mt[(k + M) % N] ^ (y >> 1) ^ mag;
        }
        self.i = 0;
    }

    /// The next tempered 32-bit output (`genrand_int32`).
    pub fn next_u32(&mut self) -> u32 {
        if self.i >= N {
            self.refill();
        }
        let mut y = self.mt[self.i];
        self.i += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// `random_sample()`: a double in [0, 1) from two outputs, 27 + 26 bits.
    pub fn random_sample(&mut self) -> f64 {
        let a = self.next_u32() >> 5;
        let b = self.next_u32() >> 6;
        (f64::from(a) * 67_108_864.0 + f64::from(b)) / 9_007_199_254_740_992.0
    }

    /// `choice(len(p), p=p)`: one `random_sample` against `cumsum(p) / cumsum(p)[-1]`, searched
    /// with `side='right'` (the index of the first edge above the draw).
    pub fn choice(&mut self, p: &[f64]) -> usize {
        let mut cdf = Vec::with_capacity(p.len());
        let mut acc = 0.0;
        for &x in p {
            acc += x;
            cdf.push(acc);
        }
        let last = acc;
        for c in &mut cdf {
            *c /= last;
        }
        let u = self.random_sample();
        cdf.iter().take_while(|&&c| c <= u).count().min(p.len() - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Vectors from numpy 2.4: `RandomState(42).random_sample()` ×3, `choice` as noted.
    #[test]
    fn matches_numpy() {
        let mut r = NpRandom::seed(42);
        assert_eq!(r.random_sample(), 0.3745401188473625);
        assert_eq!(r.random_sample(), 0.9507143064099162);
        assert_eq!(r.random_sample(), 0.7319939418114051);
        let mut r = NpRandom::seed(42);
        let draws: Vec<usize> = (0..5).map(|_| r.choice(&[0.08, 0.92])).collect();
        assert_eq!(draws, vec![1, 1, 1, 1, 1]);
        let mut r = NpRandom::seed(42);
        let draws: Vec<usize> = (0..8).map(|_| r.choice(&[0.2; 5])).collect();
        assert_eq!(draws, vec![1, 4, 3, 2, 0, 0, 0, 4]);
        let mut r = NpRandom::seed(7);
        for _ in 0..1000 {
            r.random_sample();
        }
        assert_eq!(r.random_sample(), 0.08378587007198324);
    }
}
