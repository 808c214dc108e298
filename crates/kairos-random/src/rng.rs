//! SplitMix64: a small deterministic generator, so every run and every machine checks the
//! same random configurations and cells.

/// SplitMix64 state: the seed, advanced on every draw.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// A seed for stream `index` of a family seeded by `seed` (one SplitMix64 output of the
/// pair): nearby indices give unrelated seeds, and the result depends on nothing else.
pub fn mix(seed: u64, index: u64) -> u64 {
    let mut z = seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::Rng;

    #[test]
    fn the_stream_is_splitmix64() {
        // The first outputs of SplitMix64 from seed 0 (the reference implementation's
        // 64-bit words 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4), as 53-bit fractions.
        let mut rng = Rng(0);
        assert_eq!(
            rng.uniform(),
            (0xe220_a839_7b1d_cdaf_u64 >> 11) as f64 / (1u64 << 53) as f64
        );
        assert_eq!(
            rng.uniform(),
            (0x6e78_9e6a_a1b9_65f4_u64 >> 11) as f64 / (1u64 << 53) as f64
        );
    }
}
