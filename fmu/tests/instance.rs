//! The exported plant's instance (what the FMU's C functions call) on a
//! frictionless rotor, against its closed form, and the input it refuses.

use std::path::PathBuf;

use cosim_fmu::{Instance, InstanceError};
use supervisor::fmu::{SCENARIO_FILE, Variable, instantiation_token};

/// supervisor's test rotor: one link about a vertical axis, its centre of
/// mass 0.25 m from it, so `J = I_zz + m d² = 0.1 + 2 · 0.25² = 0.225`
/// kg·m² (parallel axes); no gravity torque, no friction: `q̈ = τ / J`.
const ROTOR: &str = concat!(
    "[run]\nname = \"rotor\"\nduration = 1.0\n\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\n",
    include_str!("../../supervisor/tests/common/rotor.toml")
);

fn resources(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(SCENARIO_FILE), text).unwrap();
    dir
}

fn rotor(name: &str) -> Instance {
    Instance::new(&resources(name, ROTOR), &instantiation_token(ROTOR)).unwrap()
}

const TAU: u32 = 1;
const Q: u32 = 1001;
const QD: u32 = 2001;

#[test]
fn the_value_references_are_those_the_model_description_names() {
    assert_eq!([Variable::Tau(0), Variable::Q(0), Variable::Qd(0)].map(Variable::reference), [TAU, Q, QD]);
}

#[test]
fn a_rotor_under_held_torques_follows_the_double_integrator() {
    let mut r = rotor("closed-form");
    assert_eq!(r.dof(), 1);
    assert_eq!((r.get(0).unwrap(), r.get(Q).unwrap(), r.get(QD).unwrap()), (0.0, 0.3, 0.0));
    let (j, mut q, mut qd, mut t) = (0.225, 0.3, 0.0, 0.0);
    // Steps of the period, of a quarter of it and of 2.5 periods: each
    // under its own torque, held over the step.
    for (k, h) in [0.001, 0.001, 0.00025, 0.0025, 0.001].into_iter().enumerate() {
        let tau = [2.0, -1.5, 0.75, 3.0, -0.2][k];
        r.set(TAU, tau).unwrap();
        r.do_step(t, h).unwrap();
        q += qd * h + tau * h * h / (2.0 * j);
        qd += tau * h / j;
        t += h;
        assert!((r.get(Q).unwrap() - q).abs() <= 1e-12, "step {k}: q {} against {q}", r.get(Q).unwrap());
        assert!((r.get(QD).unwrap() - qd).abs() <= 1e-12, "step {k}: q̇ {} against {qd}", r.get(QD).unwrap());
        assert_eq!(r.get(TAU).unwrap(), tau);
        assert!((r.get(0).unwrap() - t).abs() < 1e-15);
    }
}

#[test]
fn a_step_that_does_not_follow_the_last_is_refused_and_the_state_kept() {
    let mut r = rotor("discontinuous");
    r.do_step(0.0, 0.001).unwrap();
    let q = r.get(Q).unwrap();
    assert!(matches!(r.do_step(0.002, 0.001), Err(InstanceError::Discontinuous { .. })));
    assert!(matches!(r.do_step(0.001, 0.0), Err(InstanceError::Step(_))));
    assert!(matches!(r.do_step(0.001, f64::NAN), Err(InstanceError::Step(_))));
    assert_eq!(r.get(Q).unwrap(), q);
    r.do_step(0.001, 0.001).unwrap();
}

#[test]
fn only_the_torques_can_be_set_and_unknown_references_are_named() {
    let mut r = rotor("references");
    for vr in [0, Q, QD, 2, 1002, 5000] {
        let e = r.set(vr, 1.0).unwrap_err();
        assert!(e.to_string().contains(&format!("value reference {vr} ")), "{e}");
    }
    assert!(r.get(2).is_err() && r.get(1002).is_err());
    assert_eq!(r.get(Q).unwrap(), 0.3);
}

#[test]
fn an_fmu_whose_scenario_was_changed_or_removed_is_refused() {
    let dir = resources("tampered", &ROTOR.replace("q = [0.3]", "q = [0.4]"));
    let e = Instance::new(&dir, &instantiation_token(ROTOR)).err().unwrap();
    assert!(matches!(e, InstanceError::Token { .. }), "{e}");
    std::fs::remove_file(dir.join(SCENARIO_FILE)).unwrap();
    let e = Instance::new(&dir, &instantiation_token(ROTOR)).err().unwrap();
    assert!(e.to_string().contains(SCENARIO_FILE), "{e}");
    // A scenario that does not load names its field.
    let bad = ROTOR.replace("integrator = \"rk4\"", "integrator = \"rk5\"");
    let e = Instance::new(&resources("bad", &bad), &instantiation_token(&bad)).err().unwrap();
    assert!(e.to_string().contains("timing.integrator"), "{e}");
}
