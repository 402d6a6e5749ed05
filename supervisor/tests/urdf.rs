//! Scenarios with a `robot.urdf` robot: path resolution, the URDF's effort
//! limits as safety limits, references of 6 and 7 joints, the nominal and
//! payload models, and the Panda CTC example's tracking.

mod common;

use std::path::{Path, PathBuf};

use plant::Vector;
use plant::config::{ModelName, RobotSpec, UncertaintySpec};
use plant::urdf::UrdfSpec;
use supervisor::run::{resolved_toml, run_to_memory};
use supervisor::scenario::load;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn example(name: &str) -> (String, String) {
    let p = repo().join("configs/examples").join(name);
    (p.display().to_string(), std::fs::read_to_string(&p).unwrap())
}

/// The Panda chain as plant/tests/urdf.rs reads it (independent of the scenario).
fn panda() -> UrdfSpec {
    UrdfSpec {
        path: repo().join("robots/panda/panda.urdf"),
        tip_link: Some("panda_hand".into()),
        locked: [("panda_finger_joint1".into(), 0.02), ("panda_finger_joint2".into(), 0.02)].into(),
        ..Default::default()
    }
}

#[test]
fn a_relative_urdf_path_resolves_against_the_scenario_file_and_the_resolved_toml_reloads() {
    let (src, text) = example("panda-ctc.toml");
    assert!(text.contains("path = \"../../robots/panda/panda.urdf\""));
    let loaded = load(&src, &text, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.dof, 7);
    let u = loaded.scenario.robot.urdf.as_ref().unwrap();
    assert!(u.path.is_absolute() && u.path.is_file(), "{}", u.path.display());
    assert_eq!(u.path, std::fs::canonicalize(repo().join("robots/panda/panda.urdf")).unwrap());
    assert_eq!(loaded.scenario.robot.model, ModelName::Urdf);
    // What the nodes get: the resolved text, from no file at all.
    let again = load("<scenario from the supervisor>", &resolved_toml(&loaded.scenario), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.scenario, loaded.scenario);
    // The short form `urdf = "path"`.
    let (src, text) = example("ur5-ctc.toml");
    let ur5 = load(&src, &text, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ur5.dof, 6);
    assert!(ur5.scenario.robot.urdf.as_ref().unwrap().path.is_absolute());
}

#[test]
fn the_urdf_effort_limits_are_the_torque_limits_unless_the_scenario_sets_its_own() {
    let (src, text) = example("panda-ctc.toml");
    let loaded = load(&src, &text, &[]).unwrap();
    let effort: Vec<f64> = panda().chain().unwrap().limits().iter().map(|l| l.effort.unwrap()).collect();
    assert_eq!(effort, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    assert_eq!(loaded.scenario.safety.torque_limit.values(), &effort[..]);
    let own = load(&src, &text, &["safety.torque_limit=[1, 2, 3, 4, 5, 6, 7]".into()]).unwrap();
    assert_eq!(own.scenario.safety.torque_limit.values(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    // A large initial error: CTC asks for more than the joints can give, and
    // the applied torque is clipped at exactly the URDF's effort.
    let sets =
        ["run.duration=0.05".to_string(), "metrics.window_start=0".into(), "initial.q_offset=[0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]".into()];
    let t = common::run_text(&src, &text, &sets);
    for (j, lim) in effort.iter().enumerate() {
        let act = t.col(&format!("tau_act{}", j + 1));
        assert!(act.iter().all(|v| v.abs() <= *lim), "joint {} beyond {lim}", j + 1);
    }
    let safety = t.col("safety");
    let mut clipped = 0;
    for (j, lim) in effort.iter().enumerate() {
        let (cmd, act) = (t.col(&format!("tau_cmd{}", j + 1)), t.col(&format!("tau_act{}", j + 1)));
        for k in (0..cmd.len()).filter(|&k| cmd[k].abs() > *lim) {
            assert_eq!(act[k], lim.copysign(cmd[k]), "joint {} step {k}", j + 1);
            assert_eq!(safety[k] as u32 & supervisor::safety::flag::SATURATED, 1);
            clipped += 1;
        }
    }
    assert!(clipped > 0, "CTC asks for more than the URDF's efforts somewhere");
}

#[test]
fn panda_ctc_tracks_to_below_a_milliradian() {
    let (src, text) = example("panda-ctc.toml");
    let loaded = load(&src, &text, &[]).unwrap();
    let t = common::run_text(&src, &text, &[]);
    let time = t.col("t");
    let window_start = loaded.scenario.metrics.window_start;
    for j in 1..=7 {
        // RMSE recomputed from the trace's q and qref over the metrics window.
        let (q, r) = (t.col(&format!("q{j}")), t.col(&format!("qref{j}")));
        let e2: Vec<f64> =
            time.iter().zip(q.iter().zip(&r)).filter(|(t, _)| **t >= window_start).map(|(_, (a, b))| (a - b).powi(2)).collect();
        let rmse = (e2.iter().sum::<f64>() / e2.len() as f64).sqrt();
        assert!(rmse < 1e-3, "joint {j}: RMSE {rmse:.2e}");
        let m = t.metrics[j - 1].rmse;
        assert!((m - rmse).abs() <= 1e-9 + 1e-6 * rmse, "joint {j}: metric {m:e} vs trace {rmse:e}");
    }
}

#[test]
fn references_of_six_and_seven_joints_validate_per_joint_or_scalar() {
    let (src, text) = example("panda-ctc.toml");
    let head = text.split("[reference]").next().unwrap();
    let tail = "\n[controller]\nkind = \"ctc\"\n";
    let ok = [
        "kind = \"sine\"\noffset = 0.1\namplitude = 0.2\nomega = 1.0",
        "kind = \"sine\"\noffset = [0, -0.8, 0, -2.4, 0, 1.6, 0.8]\namplitude = [0.1, 0.2, 0.1, 0.2, 0.1, 0.2, 0.1]\nomega = 1.0\nphase = [0, 1, 2, 3, 4, 5, 6]",
        "kind = \"exponential\"\noffset = [0, -0.8, 0, -2.4, 0, 1.6, 0.8]\nrates = [1.0, 4.0]\ncoef = [0.2, [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, -0.1]]",
        "kind = \"polynomial\"\ncoef = [[0, -0.8, 0, -2.4, 0, 1.6, 0.8], 0.1, -0.01]",
        "kind = \"constant\"\nq = [0, -0.8, 0, -2.4, 0, 1.6, 0.8]",
        "kind = \"constant\"\nq = -0.5",
    ];
    for r in ok {
        let s = format!("{head}[reference]\n{r}\n{tail}");
        let l = load(&src, &s, &[]).unwrap_or_else(|e| panic!("{r}: {e}"));
        // q(0) = q_d(0) + the example's offset of ±0.05: check it against the spec by hand.
        let q0 = supervisor::validate::initial_state(&l.scenario, 7).unwrap().0;
        let qd0: Vec<f64> = match r {
            _ if r.contains("q = -0.5") => vec![-0.5; 7],
            _ if r.starts_with("kind = \"sine\"\noffset = 0.1") => vec![0.1; 7],
            _ if r.contains("exponential") => vec![0.3, -0.5, 0.3, -2.1, 0.3, 1.9, 0.9],
            _ if r.contains("phase") => {
                (0..7).map(|i| [0.0, -0.8, 0.0, -2.4, 0.0, 1.6, 0.8][i] + [0.1, 0.2][i % 2] * (i as f64).sin()).collect()
            }
            _ => vec![0.0, -0.8, 0.0, -2.4, 0.0, 1.6, 0.8],
        };
        for i in 0..7 {
            let off = if i % 2 == 0 { 0.05 } else { -0.05 };
            assert!((q0[i] - qd0[i] - off).abs() < 1e-12, "{r}: joint {}: {} vs {}", i + 1, q0[i], qd0[i] + off);
        }
    }
    let e =
        load(&src, &format!("{head}[reference]\nkind = \"sine\"\namplitude = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\nomega = 1.0\n{tail}"), &[])
            .unwrap_err();
    assert_eq!(e.error.path, "reference.amplitude");
    assert!(e.error.message.contains("has 6 values but the robot has 7 joints"), "{e}");
    // And six joints on the UR5.
    let (src, text) = example("ur5-ctc.toml");
    let e = load(&src, &text, &["reference.omega=[1, 2, 3, 4, 5, 6, 7]".into()]).unwrap_err();
    assert!(e.error.message.contains("has 7 values but the robot has 6 joints"), "{e}");
}

fn urdf_robot(path: &str) -> RobotSpec {
    RobotSpec::from_urdf(UrdfSpec { path: repo().join(path), ..Default::default() })
}

#[test]
fn the_nominal_link_scale_scales_m_and_g_of_a_urdf_robot_without_armature() {
    let (src, text) = example("panda-ctc.toml");
    let robot = load(&src, &text, &[]).unwrap().scenario.robot;
    let u = UncertaintySpec { nominal_link_scale: 0.85, ..Default::default() };
    let nominal = u.nominal_model::<7>(&robot).unwrap();
    let plant = robot.build::<7>().unwrap();
    let q = Vector::<7>::from_fn(|i, _| 0.3 * i as f64 - 1.0);
    let qd = Vector::<7>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    assert!((nominal.mass_matrix(&q) - plant.mass_matrix(&q) * 0.85).norm() < 1e-12);
    assert!((nominal.gravity(&q) - plant.gravity(&q) * 0.85).norm() < 1e-10);
    assert!((nominal.coriolis(&q, &qd) - plant.coriolis(&q, &qd) * 0.85).norm() < 1e-10);
}

#[test]
fn a_payload_on_the_elbow3_urdf_equals_the_closed_form_with_that_mass() {
    // robots/elbow3/elbow3.urdf is elbow3 (plant/tests/urdf.rs); a 3 kg link 3.
    let urdf = urdf_robot("robots/elbow3/elbow3.urdf");
    let u = UncertaintySpec { payload: vec![plant::config::PayloadChange { at: 1.0, link: 3, mass: 3.0 }], ..Default::default() };
    u.validate(&urdf).unwrap();
    let (_, switches) = u.true_model::<3>(&urdf).unwrap();
    let closed = RobotSpec::named(ModelName::Elbow3).with_link_mass(3, 3.0).unwrap().build::<3>().unwrap();
    let q = Vector::<3>::new(0.4, -0.7, 1.1);
    let qd = Vector::<3>::new(0.3, 0.2, -0.5);
    let m = &switches[0].model;
    assert!((m.mass_matrix(&q) - closed.mass_matrix(&q)).norm() < 1e-9);
    assert!((m.gravity(&q) - closed.gravity(&q)).norm() < 1e-9);
    assert!((m.coriolis(&q, &qd) - closed.coriolis(&q, &qd)).norm() < 1e-9);
    let bad = UncertaintySpec { payload: vec![plant::config::PayloadChange { at: 1.0, link: 4, mass: 3.0 }], ..Default::default() };
    assert!(bad.validate(&urdf).unwrap_err().to_string().contains("link 4 does not exist"));
}

#[test]
fn the_panda_cafntsm_ftc_example_runs_with_its_fault() {
    let (src, text) = example("panda-cafntsm-ftc.toml");
    let loaded = load(&src, &text, &[]).unwrap();
    let f = run_to_memory(&loaded, "test").unwrap();
    assert_eq!(f.outcome.status, supervisor::engine::Status::Ok, "{:?}", f.outcome.reason);
    for m in &f.metrics {
        assert!(m.rmse.is_finite() && m.rmse < 0.05, "{m:?}");
    }
}
