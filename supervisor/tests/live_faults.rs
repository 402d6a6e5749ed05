//! Every field of a scenario fault can be injected live, and a fault
//! injected live acts bit for bit as the same fault in the scenario file:
//! the in-process loop with the command served at a step boundary (as the
//! distributed supervisor serves it) writes the trace of the scenario that
//! has the fault from the start, byte for byte.

use supervisor::engine::{Core, InProcess, Outcome, step_count};
use supervisor::faults::{EFFECTS, FaultSpec, Target};
use supervisor::live::{At, Live, LiveCommand, decode, encode};
use supervisor::scenario::{DEFAULT_SCENARIO, Loaded, load};
use supervisor::units::Secs;

/// The step at whose boundary the live command is served.
const SERVED: u64 = 250;

fn loaded(faults: &[FaultSpec]) -> Loaded {
    let mut text = DEFAULT_SCENARIO.to_string();
    for f in faults {
        text += &format!("\n[[fault]]\n{}", toml::to_string(f).unwrap());
    }
    load("live-faults", &text, &["run.duration=1".into(), "metrics.window_start=0".into()]).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The in-process loop of `supervisor::engine::InProcess::run`, serving
/// `inject` at step [`SERVED`]'s boundary; the trace bytes.
fn run_serving(loaded: &Loaded, inject: Option<&FaultSpec>) -> Vec<u8> {
    let (s, run) = (&loaded.scenario, bus::names::run_hash("test"));
    let (steps, period) = (step_count(s), s.timing.period.ns());
    supervisor::with_dof!(loaded.dof, N => {
        let mut e = InProcess::<N>::new(s, run).unwrap();
        let mut core = Core::new(s, N, e.controller.aux_names(), run, Vec::new()).unwrap();
        let mut live = Live::default();
        for k in 0..=steps {
            if let Some(f) = inject.filter(|_| k == SERVED) {
                let at = At { run, step: k, t: k as i64 * period, period, dof: N, end: steps as i64 * period };
                let ans = live.handle(at, run, &encode(&LiveCommand::Inject(f.clone())), &mut core.boundary);
                assert!(ans.accepted, "{f:?}: {}", ans.text);
            }
            let sensed = e.plant.sense(k);
            let m = core.on_sensors(&sensed).unwrap();
            let est = e.observer.update(&m);
            let c = e.controller.update(&est);
            let a = core.on_command(&sensed, &est, &c).unwrap();
            if k < steps {
                e.plant.push(&a);
                e.plant.advance_to(a.next_sample);
            }
        }
        let done = core.steps();
        core.finish(Outcome::ok(done), 0.0).trace
    })
}

/// A fault on `target` from `start` with `set` applied.
fn fault(target: Target, start: f64, set: impl FnOnce(&mut FaultSpec)) -> FaultSpec {
    let mut f = FaultSpec::new(target);
    f.start = Some(start);
    set(&mut f);
    f
}

/// One fault per kind, together giving every field of [`FaultSpec`] a value.
fn every_kind() -> Vec<FaultSpec> {
    use Target::*;
    vec![
        fault(Actuator, 0.25, |f| (f.joint, f.loss, f.ramp, f.end) = (Some(2), Some(0.4), Some(20.0), Some(0.7))),
        fault(Actuator, 0.3, |f| (f.bias, f.bias_amplitude, f.bias_omega) = (Some(5.0), Some(40.0), Some(31.4))),
        fault(Actuator, 0.4, |f| (f.joint, f.stuck) = (Some(1), Some(12.5))),
        fault(Actuator, 0.25, |f| f.saturation = Some(300.0)),
        fault(Actuator, 0.3, |f| (f.joint, f.deadband) = (Some(2), Some(15.0))),
        fault(Actuator, 0.5, |f| (f.joint, f.total, f.end) = (Some(3), true, Some(0.6))),
        fault(Sensor, 0.25, |f| (f.joint, f.bias, f.ramp) = (Some(1), Some(0.01), Some(50.0))),
        fault(Sensor, 0.3, |f| f.noise_std = Some(1e-3)),
        fault(Sensor, 0.35, |f| (f.joint, f.dropout) = (Some(2), Some(0.3))),
        fault(Sensor, 0.25, |f| f.quantization = Some(1e-3)),
        fault(Link, 0.3, |f| f.latency = Some(Secs(0.002))),
        fault(Link, 0.3, |f| f.jitter = Some(Secs(0.0015))),
        fault(Link, 0.25, |f| (f.drop, f.end) = (Some(0.4), Some(0.8))),
    ]
}

/// The effects of the drive's own faults: a running graph refuses them
/// (the plant takes its drive faults from the scenario).
fn drive_only() -> Vec<&'static str> {
    EFFECTS.iter().filter(|e| e.targets == [Target::Drive]).map(|e| e.key).collect()
}

/// The cases name every scenario fault field but the drive's: a new field
/// fails here until a case gives it a value; each case crosses the wire
/// unchanged. A live drive fault, one per drive effect, is refused saying
/// why, and leaves the boundary without a fault.
#[test]
fn the_cases_give_every_scenario_fault_field_a_value() {
    let schema = serde_json::to_value(schemars::schema_for!(FaultSpec)).unwrap();
    let fields: Vec<String> = schema["properties"].as_object().unwrap().keys().cloned().collect();
    let given: std::collections::BTreeSet<String> = every_kind()
        .iter()
        .flat_map(|f| serde_json::to_value(f).unwrap().as_object().unwrap().keys().cloned().collect::<Vec<_>>())
        .collect();
    let drive = drive_only();
    assert_eq!(drive, ["current_bias", "open_phase", "bus_sag", "encoder_loss"]);
    for field in &fields {
        assert!(given.contains(field) || drive.contains(&field.as_str()), "no case sets {field}");
    }
    let nominal = loaded(&[]);
    let mut core = Core::new(&nominal.scenario, nominal.dof, &[], bus::names::run_hash("test"), Vec::new()).unwrap();
    for key in drive {
        let f: FaultSpec = toml::from_str(&format!("target = \"drive\"\njoint = 1\n{key} = 1.0")).unwrap();
        let run = bus::names::run_hash("test");
        let at = At { run, step: 0, t: 0, period: 1_000_000, dof: nominal.dof, end: 1_000_000_000 };
        let ans = Live::default().handle(at, run, &encode(&LiveCommand::Inject(f)), &mut core.boundary);
        assert!(!ans.accepted, "a live {key} was accepted");
        assert!(ans.text.contains("target = \"drive\""), "{key}: {}", ans.text);
        assert!(core.boundary.faults().is_empty(), "{key}: a refused fault was added");
    }
    for f in every_kind() {
        assert_eq!(decode(&encode(&LiveCommand::Inject(f.clone()))).unwrap(), LiveCommand::Inject(f.clone()), "the wire loses a field");
    }
}

/// Each fault kind, sent live before its start, writes the trace of the
/// same fault in the scenario file, byte for byte.
#[test]
fn every_fault_field_injected_live_acts_bit_for_bit_as_in_the_file() {
    let nominal = loaded(&[]);
    let plain = supervisor::run::run_to_memory(&nominal, "test").unwrap().trace;
    assert_eq!(run_serving(&nominal, None), plain, "the loop here is not the engine's");
    for f in every_kind() {
        let file = supervisor::run::run_to_memory(&loaded(std::slice::from_ref(&f)), "test").unwrap().trace;
        assert_ne!(file, plain, "{f:?} changes nothing: the comparison would prove nothing");
        let live = run_serving(&nominal, Some(&f));
        assert!(live == file, "{}: the live fault's trace differs from the file's", f.describe());
    }
}

/// A fault sent live for `now` (no start) is the file's fault starting at
/// the step it was served at.
#[test]
fn a_live_fault_for_now_starts_at_the_step_it_is_served() {
    let f = fault(Target::Actuator, SERVED as f64 * 1e-3, |f| (f.bias_amplitude, f.bias_omega) = (Some(30.0), Some(20.0)));
    let file = supervisor::run::run_to_memory(&loaded(std::slice::from_ref(&f)), "test").unwrap().trace;
    let now = FaultSpec { start: None, ..f.clone() };
    assert!(run_serving(&loaded(&[]), Some(&now)) == file, "a live sinusoidal bias from now differs from the file's");
}
