//! Counter-based RNG shared by the CPU paths and the WGSL kernels.
//!
//! Every random number in a simulation is a pure function of
//! `(key, entity, step, purpose)`: no state is carried, so any backend, any
//! thread order and any resumed run draws exactly the same numbers. The WGSL
//! twin is `shaders/common/rng.wgsl`; both use only 32-bit integer maths
//! (the `lowbias32` hash by C. Wellons), so they agree bit for bit, and a test
//! compares them on the software adapter.
//!
//! Floats: `uniform` takes the top 24 bits of the hash, so it is an exact
//! multiple of 2^-24 in [0, 1). `normal_approx` is the Irwin-Hall sum of four
//! uniforms rescaled to unit variance: it uses no transcendental function, so
//! the GPU reproduces it exactly (it is bounded to +-3.46 sigma, which the
//! plume's random walk does not mind). Host-only code (the GA) may use
//! [`normal_box_muller`] for true Gaussian tails.

/// Purposes: each stream of random numbers in the project has its own tag so
/// that no two streams ever share draws. WGSL receives every one of them as a
/// `P_<NAME>` constant generated from [`purpose::ALL`] (`gpu::shaders`).
pub mod purpose {
    /// Wind model: Ornstein-Uhlenbeck innovations (host only).
    pub const WIND_OU: u32 = 1;
    /// Wind model: phase of the cross-wind shear mode (host only).
    pub const WIND_PHASE: u32 = 2;
    /// Eddy field innovations per wind-grid node (x, y).
    pub const EDDY_X: u32 = 3;
    pub const EDDY_Y: u32 = 4;
    /// Random toroid: new x after leaving through top/bottom, new y after left/right.
    pub const TOROID_X: u32 = 5;
    pub const TOROID_Y: u32 = 6;
    /// Run plans: start positions and headings (host only).
    pub const START_X: u32 = 7;
    pub const START_Y: u32 = 8;
    pub const START_PSI: u32 = 9;
    /// Filament initial jitter at release (x, y use purpose*4 + 0..3 inside normal_approx).
    pub const FIL_INIT_X: u32 = 16;
    pub const FIL_INIT_Y: u32 = 17;
    /// Filament random walk per step.
    pub const FIL_WALK_X: u32 = 18;
    pub const FIL_WALK_Y: u32 = 19;
    /// Host streams ([`super::Draws`]: the GA, the bootstrap): high and low
    /// bits of a 53-bit uniform.
    pub const DRAWS_HI: u32 = 0x6a09;
    pub const DRAWS_LO: u32 = 0x6a0a;
    /// Random genomes for benches and tests (host only).
    pub const RANDOM_GENOME: u32 = 0xbe9c;

    /// Every purpose with its name: the source of the WGSL `P_*` constants.
    pub const ALL: [(&str, u32); 16] = [
        ("WIND_OU", WIND_OU),
        ("WIND_PHASE", WIND_PHASE),
        ("EDDY_X", EDDY_X),
        ("EDDY_Y", EDDY_Y),
        ("TOROID_X", TOROID_X),
        ("TOROID_Y", TOROID_Y),
        ("START_X", START_X),
        ("START_Y", START_Y),
        ("START_PSI", START_PSI),
        ("FIL_INIT_X", FIL_INIT_X),
        ("FIL_INIT_Y", FIL_INIT_Y),
        ("FIL_WALK_X", FIL_WALK_X),
        ("FIL_WALK_Y", FIL_WALK_Y),
        ("DRAWS_HI", DRAWS_HI),
        ("DRAWS_LO", DRAWS_LO),
        ("RANDOM_GENOME", RANDOM_GENOME),
    ];
}

/// The keys of the studies in `examples/`: each study draws its run plans
/// from its named key here, so no study carries a number of its own and
/// every key in use outside the protocol is listed in one place. The
/// values are those the studies were run with (the numbers `docs/` quotes
/// from them were drawn under these keys).
pub mod study {
    /// `ih_check`: the champion's runs from random starts on the test
    /// scenario.
    pub const IH_CHECK: u32 = 0x1a2b_3c4d;
    /// `park_study`: each champion's runs from random starts on the test
    /// scenario.
    pub const PARK: u32 = 0x9a4c_0001;
    /// `stall_study scripted`: the scripted controllers' training runs.
    pub const SCRIPTED: u32 = 0x5c21;

    /// `identification_study`: the champion's runs from random starts on
    /// the test scenario.
    pub fn identification() -> u32 {
        super::key_from_seed(1)
    }

    /// `selection_study`: plan `plan` of evolution `e` (0-3: the 30-, 90-
    /// and 300-run post-evaluations and the top 10's re-evaluation; 4-6:
    /// the champion's fresh training runs, test runs from random starts
    /// and from plume starts).
    pub fn selection(e: u32, plan: u32) -> u32 {
        0x5e1e_c700 ^ e.wrapping_mul(0x9e37_79b9) ^ plan
    }

    /// `stall_study landscape SEED`: the 6 common training runs of every
    /// genome (the genomes themselves are `ctrnn::random_genomes(n, seed)`).
    pub fn landscape_common(seed: u32) -> u32 {
        seed ^ 0x5eed
    }

    /// `stall_study landscape SEED`: every genome's fresh runs.
    pub fn landscape_fresh(seed: u32) -> u32 {
        seed ^ 0xfee1
    }
}

/// The lowbias32 integer hash (bijective on u32).
#[inline(always)]
pub fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// Folds a 64-bit master seed into the 32-bit key every kernel receives.
pub fn key_from_seed(seed: u64) -> u32 {
    let lo = seed as u32;
    let hi = (seed >> 32) as u32;
    hash32(hash32(lo ^ 0x9e37_79b9) ^ hi)
}

/// Derives an independent key for a sub-stream (scenario k of a preset, a
/// generation of the GA, ...).
pub fn derive_key(key: u32, tag: u32) -> u32 {
    hash32(key ^ hash32(tag.wrapping_add(0x632b_e5ab)))
}

/// Raw 32 random bits for `(key, entity, step, purpose)`.
#[inline(always)]
pub fn rand_u32(key: u32, entity: u32, step: u32, purpose: u32) -> u32 {
    let mut h = hash32(key);
    h = hash32(h ^ entity);
    h = hash32(h ^ step);
    hash32(h ^ purpose)
}

/// Uniform in [0, 1), an exact multiple of 2^-24.
#[inline(always)]
pub fn uniform(key: u32, entity: u32, step: u32, purpose: u32) -> f32 {
    (rand_u32(key, entity, step, purpose) >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Zero-mean, unit-variance approximately normal draw (Irwin-Hall, n = 4).
/// Uses sub-purposes `purpose*4 + 0..3`.
#[inline(always)]
pub fn normal_approx(key: u32, entity: u32, step: u32, purpose: u32) -> f32 {
    let p = purpose.wrapping_mul(4);
    let s = uniform(key, entity, step, p)
        + uniform(key, entity, step, p.wrapping_add(1))
        + uniform(key, entity, step, p.wrapping_add(2))
        + uniform(key, entity, step, p.wrapping_add(3));
    (s - 2.0) * 1.732_050_8
}

/// Exact standard normal via Box-Muller (host only; not mirrored in WGSL).
pub fn normal_box_muller(key: u32, entity: u32, step: u32, purpose: u32) -> f64 {
    let p = purpose.wrapping_mul(2);
    // (0, 1]: avoid ln(0)
    let u1 = ((rand_u32(key, entity, step, p) >> 8) as f64 + 1.0) / 16_777_216.0;
    let u2 = (rand_u32(key, entity, step, p.wrapping_add(1)) >> 8) as f64 / 16_777_216.0;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A host-side stream of draws `(key, generation, counter)`: the GA's
/// selection, crossover and mutation, and the bootstrap's resampling.
pub struct Draws {
    key: u32,
    gen: u32,
    ctr: u32,
}

impl Draws {
    pub fn new(key: u32, generation: u32) -> Self {
        Draws {
            key,
            gen: generation,
            ctr: 0,
        }
    }
    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        let hi = rand_u32(self.key, self.ctr, self.gen, purpose::DRAWS_HI) as u64;
        let lo = rand_u32(self.key, self.ctr, self.gen, purpose::DRAWS_LO) as u64;
        self.ctr += 1;
        (((hi << 21) ^ lo) & ((1u64 << 53) - 1)) as f64 / (1u64 << 53) as f64
    }
    /// Uniform integer in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }
    /// Standard normal (Box-Muller on two uniforms).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_known_values() {
        // Reference values computed independently in Python:
        // x^=x>>16; x=(x*0x7feb352d)&0xffffffff; x^=x>>15; x=(x*0x846ca68b)&0xffffffff; x^=x>>16
        assert_eq!(hash32(0), 0);
        assert_eq!(hash32(1), 0x6889_90c0);
        assert_eq!(hash32(12345), 0x912e_fcf7);
        // bijectivity on a sample: no collisions among 100k consecutive inputs
        let mut v: Vec<u32> = (0..100_000u32).map(hash32).collect();
        v.sort_unstable();
        v.dedup();
        assert_eq!(v.len(), 100_000);
    }

    #[test]
    fn uniform_moments() {
        let n = 200_000u32;
        let (mut s, mut s2) = (0f64, 0f64);
        for i in 0..n {
            let u = uniform(7, i, 3, 5) as f64;
            assert!((0.0..1.0).contains(&u));
            s += u;
            s2 += u * u;
        }
        let m = s / n as f64;
        let var = s2 / n as f64 - m * m;
        assert!((m - 0.5).abs() < 0.003, "mean {m}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "var {var}");
    }

    #[test]
    fn normal_approx_moments() {
        let n = 200_000u32;
        let (mut s, mut s2) = (0f64, 0f64);
        for i in 0..n {
            let z = normal_approx(11, i, 0, purpose::FIL_WALK_X) as f64;
            assert!(z.abs() <= 3.47);
            s += z;
            s2 += z * z;
        }
        let m = s / n as f64;
        let var = s2 / n as f64 - m * m;
        assert!(m.abs() < 0.01, "mean {m}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn purposes_are_distinct() {
        // normal_approx uses purpose*4 + 0..3 and Box-Muller purpose*2 + 0..1,
        // so compare the plain tags only; every tag is unique.
        let mut v: Vec<u32> = purpose::ALL.iter().map(|p| p.1).collect();
        v.sort_unstable();
        v.dedup();
        assert_eq!(v.len(), purpose::ALL.len());
    }

    #[test]
    fn streams_differ_by_each_counter() {
        let base = rand_u32(1, 2, 3, 4);
        assert_ne!(base, rand_u32(9, 2, 3, 4));
        assert_ne!(base, rand_u32(1, 9, 3, 4));
        assert_ne!(base, rand_u32(1, 2, 9, 4));
        assert_ne!(base, rand_u32(1, 2, 3, 9));
        assert_ne!(key_from_seed(1), key_from_seed(1 << 32));
    }
}
