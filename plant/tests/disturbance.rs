//! The seeded band-limited disturbance noise: its amplitude (the configured
//! standard deviation), its spectrum (nothing above the band edge) and its
//! seeding (the same seed, the same signal; another seed, another).

use plant::disturbance::{Disturbance, DisturbanceSpec, NoiseTerm};

fn noise(std: Vec<f64>, band_hz: f64, components: usize, seed: u64) -> Disturbance<2> {
    let spec = DisturbanceSpec { noise: Some(NoiseTerm { std: std.into(), band_hz, components }), ..Default::default() };
    Disturbance::<2>::new(&spec, seed).unwrap()
}

/// Samples of joint `j` at rate `fs` for `n` samples.
fn samples(d: &Disturbance<2>, j: usize, fs: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| d.at(k as f64 / fs)[j]).collect()
}

#[test]
fn the_noise_has_the_configured_standard_deviation() {
    // Per seed, the time-averaged square of a multisine with independent
    // uniform phases has expectation Σ a²/2 = std² over the phases (the
    // cross and edge terms average to zero), so the mean over seeds is an
    // unbiased estimate: it must lie within 4 standard errors (estimated
    // from the same seeds) of std².
    let (std, band, seeds) = (0.3, 5.0, 200u64);
    for components in [1, 8, 16] {
        let per_seed: Vec<f64> = (0..seeds)
            .map(|s| {
                let x = samples(&noise(vec![std, 0.0], band, components, s), 0, 50.0, 2_000);
                x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64
            })
            .collect();
        let mean = per_seed.iter().sum::<f64>() / seeds as f64;
        let sd = (per_seed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (seeds - 1) as f64).sqrt();
        let se = sd / (seeds as f64).sqrt();
        let want = std * std;
        assert!((mean - want).abs() < 4.0 * se, "{components} tones: mean square {mean:.5} vs std² {want:.5} (±4·{se:.5})");
        // The tolerance is tight enough to tell a wrong scaling: ±10 %.
        assert!(4.0 * se < 0.1 * want, "{components} tones: the estimate is too loose ({se})");
    }
    // A joint without a level has none.
    assert!(samples(&noise(vec![std, 0.0], band, 8, 1), 1, 50.0, 500).iter().all(|v| *v == 0.0));
}

#[test]
fn the_noise_has_no_power_above_its_band() {
    // Hann-windowed DFT of 4096 samples at 8× the band edge: the tones lie in
    // (0, band]; above 1.05 × band only leakage is left (Hann: < 1e-6 of
    // the power at 20 bins off).
    let (band, fs, n) = (5.0, 40.0, 4096);
    for seed in [1, 2, 3] {
        let x = samples(&noise(vec![1.0, 1.0], band, 8, seed), 0, fs, n);
        let hann = |k: usize| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos();
        let power: Vec<f64> = (0..n / 2)
            .map(|b| {
                let (mut re, mut im) = (0.0, 0.0);
                for (k, v) in x.iter().enumerate() {
                    let ph = 2.0 * std::f64::consts::PI * (b * k % n) as f64 / n as f64;
                    re += hann(k) * v * ph.cos();
                    im -= hann(k) * v * ph.sin();
                }
                re * re + im * im
            })
            .collect();
        let total: f64 = power.iter().sum();
        let edge = (1.05 * band * n as f64 / fs) as usize;
        let above: f64 = power[edge..].iter().sum();
        assert!(above < 1e-6 * total, "seed {seed}: {:.2e} of the power above {band} Hz", above / total);
        // And it is noise, not a constant: the power is spread over the band.
        let dc: f64 = power[..2].iter().sum();
        assert!(dc < 0.5 * total, "seed {seed}: {:.2} of the power at DC", dc / total);
    }
}

#[test]
fn the_same_seed_gives_the_same_noise_and_another_seed_another() {
    let a = samples(&noise(vec![0.2, 0.5], 10.0, 8, 42), 1, 1000.0, 3000);
    let b = samples(&noise(vec![0.2, 0.5], 10.0, 8, 42), 1, 1000.0, 3000);
    assert_eq!(a, b, "same seed");
    for other in [43, 0, u64::MAX] {
        let c = samples(&noise(vec![0.2, 0.5], 10.0, 8, other), 1, 1000.0, 3000);
        let differ = a.iter().zip(&c).filter(|(x, y)| x != y).count();
        assert!(differ > 2900, "seed {other}: only {differ} of 3000 samples differ from seed 42's");
    }
    // The joints have tones of their own: not one signal scaled.
    let d = noise(vec![1.0, 1.0], 10.0, 8, 42);
    let (j0, j1) = (samples(&d, 0, 1000.0, 3000), samples(&d, 1, 1000.0, 3000));
    assert!(j0.iter().zip(&j1).filter(|(x, y)| x != y).count() > 2900, "both joints carry the same noise");
}

/// A unit mass: `q̈ = τ − D(t)`.
struct Mass;

impl plant::Dynamics<1> for Mass {
    fn mass_matrix(&self, _: &plant::Vector<1>) -> plant::Matrix<1> {
        plant::Matrix::<1>::identity()
    }
    fn coriolis(&self, _: &plant::Vector<1>, _: &plant::Vector<1>) -> plant::Vector<1> {
        plant::Vector::<1>::zeros()
    }
    fn gravity(&self, _: &plant::Vector<1>) -> plant::Vector<1> {
        plant::Vector::<1>::zeros()
    }
}

#[test]
fn a_disturbance_step_acts_from_its_instant_in_the_plant() {
    use plant::disturbance::StepTerm;
    use plant::integrator::{Integrator, Method, Tolerance};
    // Steps on and off the 1 ms grid. The plant keeps the last D(t) from
    // one integrator step to the next, where they meet; a step must not
    // see the value from before its instant (13, 20 and 37 ms are grid
    // points where the step before ends at the same f64 time).
    let edges = [(0.013, Some(0.020), 1.0), (0.037, None, 2.0), (0.0371, Some(0.0423), -3.0)];
    let spec = DisturbanceSpec {
        step: edges.iter().map(|&(at, until, v)| StepTerm { value: vec![v].into(), at, until }).collect(),
        ..Default::default()
    };
    let mut p = plant::plant::Plant::<1>::new(
        Box::new(Mass),
        plant::friction::Friction::none(),
        Disturbance::new(&spec, 0).unwrap(),
        Integrator::new(Method::Rk4, Tolerance::default()),
        1_000_000,
        plant::Vector::<1>::new(0.5),
        plant::Vector::<1>::new(0.0),
    );
    // Closed form: each step adds −v(t − at) to q̇ and −v(t − at)²/2 to q
    // while it acts (RK4 integrates a piecewise-constant force exactly).
    let exact = |t: f64| {
        edges.iter().fold((0.5, 0.0), |(q, qd), &(at, until, v)| {
            let on = |s: f64| (s - at).max(0.0);
            let off = |s: f64| until.map_or(0.0, |u| (s - u).max(0.0));
            let dv = -v * (on(t) - off(t));
            let dq = -v * (on(t).powi(2) - off(t).powi(2)) / 2.0;
            (q + dq, qd + dv)
        })
    };
    for ms in 1..=50 {
        p.advance_to(ms * 1_000_000);
        let (q, qd) = p.state();
        let (wq, wqd) = exact(ms as f64 * 1e-3);
        assert!((q[0] - wq).abs() < 1e-13 && (qd[0] - wqd).abs() < 1e-13, "at {ms} ms: ({}, {}) vs ({wq}, {wqd})", q[0], qd[0]);
    }
}
