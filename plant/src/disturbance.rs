//! External joint disturbances `D(t)`, entering the plant as
//! `M q̈ + C q̇ + G + F + D = τ`: sinusoids, steps and seeded band-limited
//! noise. Every term is a deterministic function of time, so the same
//! disturbance is seen by every integrator stage and every engine.
//!
//! A step switches exactly at its instant: `at` and `until` are taken on the
//! nanosecond time base (the nearest nanosecond, [`bus::from_secs`]), the plant ends an integrator
//! step there ([`Disturbance::next_edge`]) and sets which steps act for the
//! whole segment ([`Disturbance::enter`]), so no integrator stage of the
//! segment before the instant sees the new value.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{PerJoint, Vector};

/// `D_i(t) = amplitude_i · sin(omega·t + phase)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SineTerm {
    /// Per-joint amplitude (N·m).
    pub amplitude: PerJoint,
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// Phase (rad); π/2 gives a cosine.
    #[serde(default)]
    pub phase: f64,
}

/// `D_i(t) = value_i` for `at ≤ t < until`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct StepTerm {
    /// Per-joint value (N·m).
    pub value: PerJoint,
    /// Start time (s).
    pub at: f64,
    /// End time (s); never if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<f64>,
}

/// Band-limited noise: a random-phase multisine with `components` tones
/// drawn uniformly in (0, band_hz], scaled to standard deviation `std_i`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct NoiseTerm {
    /// Per-joint standard deviation (N·m).
    pub std: PerJoint,
    /// Upper band edge (Hz).
    pub band_hz: f64,
    /// Number of tones per joint (1..=16).
    #[serde(default = "default_components")]
    pub components: usize,
}

fn default_components() -> usize {
    8
}

/// All disturbance terms of a scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSpec {
    /// Sinusoids.
    pub sine: Vec<SineTerm>,
    /// Steps.
    pub step: Vec<StepTerm>,
    /// Noise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseTerm>,
}

const MAX_TERMS: usize = 4;
const MAX_TONES: usize = 16;

#[derive(Clone, Copy, Debug)]
struct Sine<const N: usize> {
    amp: Vector<N>,
    omega: f64,
    phase: f64,
}

#[derive(Clone, Copy, Debug)]
struct Step<const N: usize> {
    value: Vector<N>,
    at: bus::Time,
    until: bus::Time,
}

/// The disturbance generator (fixed-size; evaluating it never allocates).
#[derive(Clone, Debug)]
pub struct Disturbance<const N: usize> {
    sines: [Option<Sine<N>>; MAX_TERMS],
    steps: [Option<Step<N>>; MAX_TERMS],
    tone_amp: [[f64; MAX_TONES]; N],
    tone_freq: [[f64; MAX_TONES]; N],
    tone_phase: [[f64; MAX_TONES]; N],
    /// Noise tones in use per joint (the rest have zero amplitude).
    tones: usize,
    /// Bit `i`: step `i` acts in the current segment ([`Disturbance::enter`]).
    on: u8,
}

/// Why a disturbance spec is unusable.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct DisturbanceError(pub String);

impl<const N: usize> Disturbance<N> {
    /// No disturbance.
    pub fn none() -> Self {
        Disturbance {
            sines: [None; MAX_TERMS],
            steps: [None; MAX_TERMS],
            tone_amp: [[0.0; MAX_TONES]; N],
            tone_freq: [[0.0; MAX_TONES]; N],
            tone_phase: [[0.0; MAX_TONES]; N],
            tones: 0,
            on: 0,
        }
    }

    /// Sets the steps that act from `t` until the next edge: step `i` acts
    /// when `at ≤ t < until` (ns). True if that changed which steps act.
    pub fn enter(&mut self, t: bus::Time) -> bool {
        let was = self.on;
        self.on = 0;
        for (i, s) in self.steps.iter().enumerate() {
            if let Some(s) = s
                && s.at <= t
                && t < s.until
            {
                self.on |= 1 << i;
            }
        }
        self.on != was
    }

    /// The first step instant (start or end) strictly after `t` (ns).
    pub fn next_edge(&self, t: bus::Time) -> Option<bus::Time> {
        self.steps.iter().flatten().flat_map(|s| [s.at, s.until]).filter(|&e| e > t && e < bus::Time::MAX).min()
    }

    /// Builds from a spec; `seed` drives the noise tones.
    pub fn new(spec: &DisturbanceSpec, seed: u64) -> Result<Self, DisturbanceError> {
        let mut d = Self::none();
        let pick = |v: &PerJoint| Vector::<N>::from_fn(|i, _| v.get(i).unwrap_or(0.0));
        if spec.sine.len() > MAX_TERMS || spec.step.len() > MAX_TERMS {
            return Err(DisturbanceError(format!("at most {MAX_TERMS} sine and {MAX_TERMS} step terms")));
        }
        for (slot, s) in d.sines.iter_mut().zip(&spec.sine) {
            *slot = Some(Sine { amp: pick(&s.amplitude), omega: s.omega, phase: s.phase });
        }
        for (slot, s) in d.steps.iter_mut().zip(&spec.step) {
            *slot = Some(Step { value: pick(&s.value), at: bus::from_secs(s.at), until: s.until.map_or(bus::Time::MAX, bus::from_secs) });
        }
        d.enter(0);
        if let Some(n) = &spec.noise {
            if n.components == 0 || n.components > MAX_TONES {
                return Err(DisturbanceError(format!("noise.components must be in 1..={MAX_TONES}")));
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6469_7374_7572_6221);
            let a = (2.0 / n.components as f64).sqrt();
            d.tones = n.components;
            for j in 0..N {
                let std = n.std.get(j).unwrap_or(0.0);
                for c in 0..n.components {
                    d.tone_amp[j][c] = std * a;
                    d.tone_freq[j][c] = 2.0 * std::f64::consts::PI * n.band_hz * (1.0 - rng.random::<f64>());
                    d.tone_phase[j][c] = 2.0 * std::f64::consts::PI * rng.random::<f64>();
                }
            }
        }
        Ok(d)
    }

    /// `D(t)`, with the steps of the current segment ([`Disturbance::enter`]).
    #[inline]
    pub fn at(&self, t: f64) -> Vector<N> {
        let mut d = Vector::<N>::zeros();
        for s in self.sines.iter().flatten() {
            d += s.amp * (s.omega * t + s.phase).sin();
        }
        for (i, s) in self.steps.iter().enumerate() {
            if let Some(s) = s
                && self.on & (1 << i) != 0
            {
                d += s.value;
            }
        }
        for j in 0..N {
            for c in 0..self.tones {
                let a = self.tone_amp[j][c];
                if a != 0.0 {
                    d[j] += a * (self.tone_freq[j][c] * t + self.tone_phase[j][c]).sin();
                }
            }
        }
        d
    }
}
