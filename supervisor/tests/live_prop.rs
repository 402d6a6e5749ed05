//! Property tests of the live-command decoder and validator: arbitrary
//! bytes and arbitrary (often invalid) faults never panic, and a refused
//! command leaves the boundary exactly as it was.

use proptest::prelude::*;
use supervisor::boundary::{Boundary, Sampler};
use supervisor::faults::{FaultSpec, Target};
use supervisor::live::{Live, LiveCommand, decode, encode};
use supervisor::units::Secs;

const RUN: u64 = 0xfeed;
const PERIOD: i64 = 1_000_000;

fn boundary() -> Boundary {
    Boundary::new(Vec::new(), 0, Sampler::new(PERIOD, 0, 1), 1, 3, RUN)
}

fn value() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        (-10.0f64..10.0).prop_map(Some),
        (0.0f64..1.0).prop_map(Some),
        Just(Some(f64::NAN)),
        Just(Some(f64::INFINITY)),
        Just(Some(-1.0)),
        Just(Some(2.0)),
    ]
}

fn live_fault() -> impl Strategy<Value = FaultSpec> {
    (
        (
            prop_oneof![Just(Target::Actuator), Just(Target::Sensor), Just(Target::Link), Just(Target::Drive)],
            prop::option::of(0usize..6),
            value(),
            value(),
            value(),
        ),
        (value(), value(), value(), value(), any::<bool>()),
        (value(), value(), value(), value(), value(), value()),
        (value(), value(), value()),
        (value(), value(), value(), value()),
    )
        .prop_map(
            |(
                (target, joint, at, end, ramp),
                (loss, bias, stuck, saturation, total),
                (noise_std, dropout, quantization, latency, jitter, drop),
                (bias_amplitude, bias_omega, deadband),
                (current_bias, open_phase, bus_sag, encoder_loss),
            )| {
                FaultSpec {
                    target,
                    joint,
                    start: at.map(|v| v.abs() * 3.0),
                    end,
                    ramp,
                    loss,
                    bias,
                    bias_amplitude,
                    bias_omega,
                    deadband,
                    stuck,
                    saturation,
                    total,
                    noise_std,
                    dropout,
                    quantization,
                    latency: latency.map(Secs),
                    jitter: jitter.map(Secs),
                    drop,
                    current_bias,
                    open_phase,
                    bus_sag,
                    encoder_loss,
                }
            },
        )
}

fn faults_of(b: &Boundary) -> String {
    format!("{:?}", b.faults())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn arbitrary_bytes_are_refused_or_well_formed(bytes in prop::collection::vec(any::<u8>(), 0..200), k in 0u64..5000) {
        let mut b = boundary();
        let before = faults_of(&b);
        let mut live = Live::default();
        let ans = live.handle(at(k), RUN, &bytes, &mut b);
        match decode(&bytes) {
            Err(_) => {
                prop_assert!(!ans.accepted);
                prop_assert_eq!(faults_of(&b), before);
            }
            Ok(cmd) => prop_assert_eq!(&encode(&cmd)[..], &bytes[..], "decode is not the inverse of encode"),
        }
    }

    #[test]
    fn invalid_faults_change_nothing_and_valid_ones_are_applied(f in live_fault(), k in 0u64..5000) {
        let mut b = boundary();
        let before = faults_of(&b);
        let now = k as f64 * 1e-3;
        let mut live = Live::default();
        let bytes = encode(&LiveCommand::Inject(f.clone()));
        let ans = live.handle(at(k), RUN, &bytes, &mut b);
        let start = f.start.unwrap_or(now);
        let valid = f.start.is_none_or(|a| a.is_finite() && a >= now)
            && FaultSpec { start: Some(start), ..f.clone() }.validate(3).is_ok()
            // A drive fault is the scenario's only (the plant's drive takes no live faults).
            && f.target != Target::Drive;
        prop_assert_eq!(ans.accepted, valid, "{}", ans.text);
        if ans.accepted {
            prop_assert_eq!(b.faults().len(), 1);
            prop_assert!(ans.step >= k);
        } else {
            prop_assert_eq!(faults_of(&b), before);
        }
    }

    #[test]
    fn a_command_for_another_run_is_refused(f in live_fault(), other in any::<u64>()) {
        prop_assume!(other != RUN);
        let mut b = boundary();
        let mut live = Live::default();
        let ans = live.handle(at(10), other, &encode(&LiveCommand::Inject(f)), &mut b);
        prop_assert!(!ans.accepted);
        prop_assert!(b.faults().is_empty());
    }
}

/// The graph at step `k` of a 3-joint run `RUN`.
fn at(k: u64) -> supervisor::live::At {
    supervisor::live::At { run: RUN, step: k, t: k as i64 * PERIOD, period: PERIOD, dof: 3, end: 1 << 50 }
}
