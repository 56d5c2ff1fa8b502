//! The simulator's seeded random numbers: SplitMix64, one independent stream per purpose.
//!
//! Every random draw of a run (camera disturbance per UAV, the datalink's drops, delays and
//! corruptions, each tracker's network initialisation, the injected faults) comes from a
//! stream derived from the run's `--seed` and a fixed label, so that a run is reproducible bit
//! for bit, and adding a draw to one stream does not shift the others. The generator is
//! core's SplitMix64 (Steele, Lea & Flood 2014): small, fast, it passes BigCrush; it is not for
//! cryptography, and nothing here needs that.

use firetrack_core::nn::{self, GOLDEN_GAMMA, mix};

/// core's SplitMix64 generator, with the draws a simulation needs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(nn::SplitMix64);

/// What a stream is for; its value keeps the streams of one seed apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// The camera disturbance of UAV `k`.
    Camera(usize),
    /// The datalink's faults.
    Datalink,
    /// The seed handed to UAV `k`'s tracker (its predictor's initialisation).
    Tracker(usize),
    /// The mission key of a run that names none (a simulation's key, not a secret).
    MissionKey,
    /// UAV `k`'s random camera dropouts ([`super::faults`]).
    CameraDropout(usize),
    /// The GNSS noise on UAV `k`'s own state ([`super::faults`]).
    Gnss(usize),
    /// UAV `k`'s detector: the offset of each frame ([`super::camera::Detector`]).
    FrameBias(usize),
    /// UAV `k`'s detector: points it misses.
    Missed(usize),
    /// UAV `k`'s detector: the frames and stretches smoke hides.
    Smoke(usize),
    /// UAV `k`'s detector: its false alarms.
    FalseAlarm(usize),
}

impl Stream {
    fn label(self) -> u64 {
        match self {
            Self::Camera(k) => 0x1000 + k as u64,
            Self::Datalink => 0x2000,
            Self::Tracker(k) => 0x3000 + k as u64,
            Self::MissionKey => 0x4000,
            Self::CameraDropout(k) => 0x6000 + k as u64,
            Self::Gnss(k) => 0x5000 + k as u64,
            Self::FrameBias(k) => 0x7000 + k as u64,
            Self::Missed(k) => 0x8000 + k as u64,
            Self::Smoke(k) => 0x9000 + k as u64,
            Self::FalseAlarm(k) => 0xa000 + k as u64,
        }
    }
}

impl SplitMix64 {
    /// A generator starting at `seed`.
    pub fn new(seed: u64) -> Self {
        Self(nn::SplitMix64::new(seed))
    }

    /// The generator of `stream` for the run seeded with `seed`.
    pub fn stream(seed: u64, stream: Stream) -> Self {
        Self::new(mix(seed ^ mix(stream.label().wrapping_mul(GOLDEN_GAMMA))))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// A uniform draw from [0, 1), with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw from `0..n` (`0` when `n` is 0), by Lemire's multiply-shift (its bias,
    /// below 2⁻³² for the small `n` used here, does not matter for a simulation).
    pub fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }

    /// `true` with probability `p` (never for `p ≤ 0`, always for `p ≥ 1`).
    pub fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && (p >= 1.0 || self.next_f64() < p)
    }

    /// A point uniformly distributed in the disc of radius `r` about the origin, m.
    pub fn in_disc(&mut self, r: f64) -> (f64, f64) {
        let radius = r * self.next_f64().sqrt();
        let angle = std::f64::consts::TAU * self.next_f64();
        (radius * angle.cos(), radius * angle.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reference_sequence() {
        // SplitMix64 from seed 1234567 (the reference implementation's first outputs).
        let mut r = SplitMix64::new(1_234_567);
        assert_eq!(r.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(r.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(r.next_u64(), 9_817_491_932_198_370_423);
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| SplitMix64::stream(7, Stream::Camera(0)).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let labels = [
            Stream::Camera(0),
            Stream::Camera(1),
            Stream::Datalink,
            Stream::Tracker(0),
            Stream::CameraDropout(0),
            Stream::Gnss(0),
        ];
        let firsts: Vec<u64> = labels.iter().map(|s| SplitMix64::stream(7, *s).next_u64()).collect();
        for (i, x) in firsts.iter().enumerate() {
            assert!(firsts.iter().skip(i + 1).all(|y| y != x));
        }
        assert_ne!(SplitMix64::stream(7, Stream::Datalink), SplitMix64::stream(8, Stream::Datalink));
    }

    #[test]
    fn draws_stay_in_range() {
        let mut r = SplitMix64::new(3);
        for _ in 0..10_000 {
            let u = r.next_f64();
            assert!((0.0..1.0).contains(&u));
            assert!(r.below(5) < 5);
            let (x, y) = r.in_disc(10.0);
            assert!(x.hypot(y) <= 10.0);
        }
        assert_eq!(r.below(0), 0);
        assert!(!r.chance(0.0) && r.chance(1.0));
        let hits = (0..10_000).filter(|_| r.chance(0.25)).count();
        assert!((2300..2700).contains(&hits), "{hits}");
    }
}
