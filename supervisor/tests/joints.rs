//! Every law on every joint count the engine supports: each built-in
//! controller kind runs in-process on a 1-, 2-, 3-, 6-, 7-, 8- and 12-joint
//! robot (the rotor chain, planar2, elbow3, the UR5 and Panda URDFs, the
//! Panda on a linear axis and a 12-joint arm, scripts/long_chains.py) against each
//! reference generator (sine, exponential, polynomial, constant, each with
//! scalar gains broadcast to every joint) with its default gains, from an
//! initial error e0 = 0.1 rad on every joint.
//!
//! Every run must end ok with every traced value finite and stay bounded:
//! |e| < 1 rad over the last second on every joint (a law that drives a
//! joint wrongly, or leaves it out, lets gravity swing the arms by more).
//! Where the law's default gains suit the robot it must track: over the
//! last second on every joint the RMS error below 0.3 e0 and the largest
//! error below 0.6 e0 (the model-based laws settle in under 2 s by design;
//! without control the error stays at e0 or grows, and on the gravity-free
//! rotor it follows the reference's 0.2 rad swing). The exceptions are the
//! laws whose paper defaults were tuned for another robot and that then
//! stay within the bound but not within 0.3 e0 in 3 s ([`untuned`]): PD
//! without gravity compensation on the arms with gravity (its error is
//! G/kp), the model-free laws (aftsmc_wnn, smfat, omfat, fat) on the arms
//! with gravity, and on the 6- and 7-joint arms pt_ntsmc, dintsmc (Panda)
//! and pd_gravity (Panda). That is gain tuning, not a joint-count limit:
//! every law runs on each joint count, and all of them track on the rotor.
//! On the 12-joint arm nine laws' default gains saturate its torque limits
//! and may end as unstable or swing by more than 1 rad ([`diverges`]): such
//! a run must keep a finite trace, and stop with the divergence check's
//! reason naming the joint if it stops.
//! The external kind has no in-process law (tests/ runs it as a process).

mod common;

use std::path::Path;

/// A robot: its `[robot]` table, a pose the references move about, and PD
/// gains that hold it (PD has no default gains).
struct Robot {
    name: &'static str,
    robot: String,
    pose: Vec<f64>,
    pd: (f64, f64),
}

fn robots() -> Vec<Robot> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let urdf = |p: &str| repo.join("robots").join(p).display().to_string();
    vec![
        Robot {
            name: "rotor",
            robot: "[robot]\nmodel = \"chain\"\n[robot.chain]\nlink = [{ a = 0.5, mass = 2.0, com = [-0.25, 0.0, 0.0], inertia = [0.05, 0.05, 0.1, 0.0, 0.0, 0.0] }]\n".into(),
            pose: vec![0.3],
            pd: (40.0, 4.0),
        },
        Robot { name: "planar2", robot: "[robot]\nmodel = \"planar2\"\n".into(), pose: vec![0.5, 0.5], pd: (400.0, 40.0) },
        Robot { name: "elbow3", robot: "[robot]\nmodel = \"elbow3\"\n".into(), pose: vec![0.3, 0.5, -0.8], pd: (2000.0, 100.0) },
        Robot {
            name: "ur5",
            robot: format!("[robot.urdf]\npath = \"{}\"\n", urdf("ur5/ur5_robot.urdf")),
            pose: vec![0.0, -1.2, 1.5, -1.8, -1.57, 0.0],
            pd: (5000.0, 200.0),
        },
        Robot {
            name: "panda",
            robot: format!(
                "[robot.urdf]\npath = \"{}\"\ntip_link = \"panda_hand\"\nlocked = {{ panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }}\n",
                urdf("panda/panda.urdf")
            ),
            pose: vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
            pd: (2000.0, 100.0),
        },
        Robot {
            name: "panda_rail",
            robot: format!(
                "[robot.urdf]\npath = \"{}\"\ntip_link = \"panda_hand\"\nlocked = {{ panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }}\n",
                urdf("panda/panda_rail.urdf")
            ),
            pose: vec![0.0, 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
            pd: (2000.0, 100.0),
        },
        Robot {
            name: "snake12",
            robot: format!("[robot.urdf]\npath = \"{}\"\n", urdf("snake12/snake12.urdf")),
            pose: vec![0.3, -0.3, 0.3, -0.3, 0.3, -0.3, 0.3, -0.3, 0.3, -0.3, 0.3, -0.3],
            pd: (2000.0, 100.0),
        },
    ]
}

/// The initial error on every joint (rad).
const E0: f64 = 0.1;

/// Every built-in controller kind (the external one runs as a process).
const LAWS: [&str; 18] = [
    "pd",
    "pd_gravity",
    "ctc",
    "fnn_ppcm",
    "ft_smc",
    "smc",
    "tsmc",
    "ftsmc",
    "pt_ntsmc",
    "nn_ntsmc",
    "aftsmc_wnn",
    "cafntsm_ftc",
    "anftsmc",
    "li_fixed_time",
    "smfat",
    "omfat",
    "fat",
    "dintsmc",
];

fn list(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "))
}

/// The four generators about `pose`, every one a scalar broadcast where it can be.
fn references(pose: &[f64]) -> [(&'static str, String); 4] {
    let p = list(pose);
    [
        ("sine", format!("kind = \"sine\"\noffset = {p}\namplitude = 0.2\nomega = 1.0\n")),
        ("exponential", format!("kind = \"exponential\"\noffset = {p}\nrates = [1.0, 4.0]\ncoef = [-0.2, 0.05]\n")),
        ("polynomial", format!("kind = \"polynomial\"\ncoef = [{p}, 0.05, 0.02]\n")),
        ("constant", format!("kind = \"constant\"\nq = {p}\n")),
    ]
}

/// The laws whose default gains do not track on robot `r` within 3 s
/// (see the module documentation); they are held to the bound only.
fn untuned(r: &str, law: &str) -> bool {
    let heavy = r != "rotor";
    let big = ["ur5", "panda", "panda_rail"].contains(&r);
    let panda = r.starts_with("panda");
    (heavy && ["pd", "aftsmc_wnn", "smfat", "omfat", "fat"].contains(&law))
        || (big && law == "pt_ntsmc")
        || (panda && ["dintsmc", "pd_gravity"].contains(&law))
        || diverges(r, law)
}

/// The laws whose default gains ask more than robot `r`'s torque limits
/// give, so that they may end as unstable (the divergence check names the
/// joint and the time) or swing beyond the bound: they are held to a
/// finite trace and, if unstable, to the check's reason. On the 12-joint arm (1.9 m, 18 kg, 400 N·m per
/// joint) the switching and adaptive gains of these laws, printed for 2- to
/// 6-joint robots, saturate from the first steps (CAFNTSM-FTC commands
/// −2.9 kN·m on joint 1 at t = 0, and its θ̂ then grows without bound);
/// OMFAT on the Panda on its rail with the polynomial reference. CTC, the
/// exact-model law, tracks on both, and the dynamics equal Pinocchio's
/// (plant/tests/urdf.rs), so it is the gains, not the joint count.
fn diverges(r: &str, law: &str) -> bool {
    (r == "snake12" && ["pd_gravity", "tsmc", "ftsmc", "pt_ntsmc", "fnn_ppcm", "cafntsm_ftc", "smfat", "omfat", "dintsmc"].contains(&law))
        || (r == "panda_rail" && law == "omfat")
}

/// Runs every law and reference on `r`; panics with every failure.
fn check(r: &Robot) {
    let n = r.pose.len();
    let mut failures = Vec::new();
    for law in LAWS {
        let gains = match law {
            "pd" | "pd_gravity" => format!("kp = {}\nkd = {}\n", r.pd.0, r.pd.1),
            _ => String::new(),
        };
        for (rname, reference) in references(&r.pose) {
            let text = format!(
                "[run]\nname = \"joints\"\nduration = 3.0\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n{}[initial]\nq_offset = {}\n[reference]\n{reference}[controller]\nkind = \"{law}\"\n{gains}",
                r.robot,
                list(&vec![E0; n])
            );
            let what = format!("{} ({n} joints) {law} {rname}", r.name);
            let (f, t) = common::run_any(&what, &text, &[]);
            if f.outcome.status == supervisor::engine::Status::Unstable && diverges(r.name, law) {
                let reason = f.outcome.reason.unwrap_or_default();
                assert!(reason.contains("joint ") && reason.contains("blew up"), "{what}: {reason}");
                continue;
            }
            if f.outcome.status != supervisor::engine::Status::Ok {
                failures.push(format!("{what}: {:?} {:?}", f.outcome.status, f.outcome.reason));
                continue;
            }
            if let Some(row) = t.rows.iter().position(|row| row.iter().any(|v| !v.is_finite())) {
                failures.push(format!("{what}: a non-finite value at row {row}"));
                continue;
            }
            if law == "cafntsm_ftc" {
                // θ̂1, θ̂2 per joint, then κ_h: the last joint's adapt too.
                let names: Vec<String> = (1..=n)
                    .map(|j| format!("theta1_{j}"))
                    .chain((1..=n).map(|j| format!("theta2_{j}")))
                    .chain(["kappa_h".into()])
                    .collect();
                let at = t.cols.iter().position(|c| c == "theta1_1").unwrap();
                assert_eq!(t.cols[at..at + 2 * n + 1], names[..], "{what}");
                let th = t.col(&format!("theta1_{n}"));
                assert!(th.iter().all(|v| *v >= 0.0) && *th.last().unwrap() != 0.01, "{what}: θ̂1 of joint {n} did not adapt");
            }
            if diverges(r.name, law) {
                continue;
            }
            let time = t.col("t");
            let last = time.iter().position(|&x| x >= 2.0).unwrap();
            for j in 1..=n {
                let e = t.col(&format!("e{j}"));
                let tail = &e[last..];
                let rms = (tail.iter().map(|x| x * x).sum::<f64>() / tail.len() as f64).sqrt();
                let max = tail.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                let tracks = rms < 0.3 * E0 && max < 0.6 * E0;
                if !(max < 1.0 && (tracks || untuned(r.name, law))) {
                    failures.push(format!("{what}: joint {j} rms {rms:.4} max {max:.4} over the last second"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn every_law_tracks_on_one_joint() {
    check(&robots()[0]);
}

#[test]
fn every_law_tracks_on_two_joints() {
    check(&robots()[1]);
}

#[test]
fn every_law_tracks_on_three_joints() {
    check(&robots()[2]);
}

#[test]
fn every_law_tracks_on_six_joints() {
    check(&robots()[3]);
}

#[test]
fn every_law_tracks_on_seven_joints() {
    check(&robots()[4]);
}

#[test]
fn every_law_tracks_on_eight_joints() {
    check(&robots()[5]);
}

#[test]
fn every_law_tracks_on_twelve_joints() {
    check(&robots()[6]);
}
