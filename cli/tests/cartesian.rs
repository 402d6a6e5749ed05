//! `cartesian_helix` on robots other than elbow3, through the real binary:
//! closed-loop runs on puma560 and on the UR5 URDF whose tip, computed
//! from the trace's joint positions, tracks the Cartesian path written out
//! here; and `cosim check` refusing, with exit 2 and the time, a path that
//! leaves the workspace (the exact reach of puma560 and elbow3 in closed
//! form).

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{cosim, tmp};
use plant::tip::TipKinematics;
use plant::{Vec3, Vector};

fn root() -> PathBuf {
    std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("..")).unwrap()
}

/// A scenario: `robot` (the `[robot]` table's lines), a helix of radius `a`
/// about `(x0, y0, z0)` drifting at `vx`, ω = 0.5 rad/s, and `extra` lines
/// of `[reference]`; CTC on the exact model, 10 s.
fn scenario(robot: &str, centre: [f64; 3], a: f64, vx: f64, extra: &str) -> String {
    let [x0, y0, z0] = centre;
    format!(
        "[run]\nname = \"cartesian\"\nduration = 10.0\n\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\n\
         [robot]\n{robot}\n\n[initial]\nq_offset = 0.02\n\n\
         [reference]\nkind = \"cartesian_helix\"\nx0 = {x0}\ny0 = {y0}\nz0 = {z0}\nay = {a}\naz = {a}\nvx = {vx}\nomega = 0.5\n{extra}\n\n\
         [controller]\nkind = \"ctc\"\n"
    )
}

fn write(dir: &Path, toml: &str) -> PathBuf {
    let f = dir.join("scenario.toml");
    std::fs::write(&f, toml).unwrap();
    f
}

fn show(o: &Output) -> String {
    format!("exit {:?}\nstdout:\n{}\nstderr:\n{}", o.status.code(), String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Columns `names` of `trace.csv`, row by row.
fn columns(out: &Path, names: &[String]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names.iter().map(|n| head.iter().position(|h| h == n).unwrap_or_else(|| panic!("no {n} in {head:?}"))).collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            idx.iter().map(|&i| cells[i].parse().unwrap()).collect()
        })
        .collect()
}

/// Runs the scenario in-process and returns the RMS distance (m) from the
/// tip, `tip(q(t))` of the trace, to `x_d(t)` written out here, over
/// t ≥ 2 s (after the initial offset has been corrected), and its maximum.
fn tip_rmse<const N: usize>(name: &str, toml: &str, tip: &TipKinematics<N>, centre: [f64; 3], a: f64, vx: f64) -> (f64, f64) {
    let dir = tmp(name);
    let out = dir.join("run");
    let o = cosim().args(["run", "--in-process", "--force", "--out"]).arg(&out).arg(write(&dir, toml)).output().unwrap();
    assert!(o.status.success(), "{name}: {}", show(&o));
    let names: Vec<String> = std::iter::once("t".to_string()).chain((1..=N).map(|j| format!("q{j}"))).collect();
    let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
    for row in columns(&out, &names) {
        let t = row[0];
        if t < 2.0 {
            continue;
        }
        let q = Vector::<N>::from_fn(|i, _| row[i + 1]);
        let x = Vec3::new(centre[0] + vx * t, centre[1] + a * (0.5 * t).sin(), centre[2] + a * (0.5 * t).cos());
        let e = (tip.position(&q) - x).norm();
        sum += e * e;
        n += 1;
        worst = worst.max(e);
    }
    assert!(n > 7000, "{name}: {n} rows after 2 s");
    ((sum / n as f64).sqrt(), worst)
}

#[test]
fn puma560_tracks_a_cartesian_helix() {
    let (centre, a, vx) = ([0.45, 0.15, 0.75], 0.1, -0.005);
    let toml = scenario("model = \"puma560\"", centre, a, vx, "seed = [0.3, -0.6, 0.4]");
    let tip = TipKinematics::<3>::from_dh(&plant::models::puma560::Puma560::chain(Default::default())).unwrap();
    let (rmse, worst) = tip_rmse::<3>("puma560", &toml, &tip, centre, a, vx);
    eprintln!("puma560: tip RMSE {rmse:.3e} m, max {worst:.3e} m over 2–10 s");
    // A reference off the path (another robot's IK, a wrong branch) is off by centimetres.
    assert!(rmse < 1e-4 && worst < 1e-3, "puma560: RMSE {rmse:e} m, max {worst:e} m");
}

#[test]
fn ur5_urdf_tracks_a_cartesian_helix() {
    let (centre, a, vx) = ([0.4, 0.25, 0.45], 0.1, -0.005);
    let urdf = root().join("robots/ur5/ur5_robot.urdf");
    let robot = format!("urdf = {{ path = \"{}\", tip_link = \"tool0\" }}", urdf.display());
    let toml = scenario(&robot, centre, a, vx, "seed = [0.2, -1.2, 1.5, -1.9, -1.57, 0.0]");
    let chain = plant::urdf::UrdfSpec { path: urdf, tip_link: Some("tool0".into()), ..Default::default() }.chain().unwrap();
    let tip = TipKinematics::<6>::from_urdf(&chain).unwrap();
    let (rmse, worst) = tip_rmse::<6>("ur5", &toml, &tip, centre, a, vx);
    eprintln!("ur5: tip RMSE {rmse:.3e} m, max {worst:.3e} m over 2–10 s");
    assert!(rmse < 1e-4 && worst < 1e-3, "ur5: RMSE {rmse:e} m, max {worst:e} m");
}

/// `cosim check` of `toml`: the exit code and stderr.
fn check(name: &str, toml: &str) -> (Option<i32>, String) {
    let dir = tmp(name);
    let o = cosim().arg("check").arg(write(&dir, toml)).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The time in "… at t = T s …".
fn time_in(msg: &str) -> f64 {
    let rest = &msg[msg.find("at t = ").unwrap_or_else(|| panic!("no time in {msg}")) + 7..];
    rest[..rest.find(' ').unwrap()].parse().unwrap()
}

/// A straight line at 0.05 m/s along x from a point `start` relative to the
/// centre of a sphere of radius `r` (the robot's reach): the exit time.
fn exit_time(start: [f64; 3], r: f64) -> f64 {
    let [x, y, z] = start;
    ((r * r - y * y - z * z).sqrt() - x) / 0.05
}

#[test]
fn check_refuses_a_path_that_leaves_the_workspace_with_the_time() {
    // puma560 (Toolbox table): the wrist centre is within
    // √((a2 + √(a3² + d4²))² + d3²) of the shoulder (0, 0, d1).
    let (a2, a3, d3, d4, d1) = (0.4318, 0.0203, 0.15005, 0.4318, 0.67183);
    let r = ((a2 + f64::hypot(a3, d4)).powi(2) + d3 * d3).sqrt();
    let start = [0.5, 0.25, 0.1];
    let centre = [start[0], start[1], start[2] + d1];
    let (code, err) = check("puma560-leaves", &scenario("model = \"puma560\"", centre, 0.0, 0.05, "seed = [0.3, -0.6, 0.4]"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("reference") && err.contains("leaves the robot's workspace"), "{err}");
    let (t, t_exit) = (time_in(&err), exit_time(start, r));
    eprintln!("puma560: refused at t = {t} s, the line leaves the reach at {t_exit:.4} s");
    assert!(t > t_exit - 0.05 && t < t_exit + 0.002, "refused at {t} s, the path leaves at {t_exit} s: {err}");

    // elbow3 (closed form): within l2 + l3 = 1.3 m of the shoulder (0, 0, h = 0.25).
    let start = [0.9, 0.3, 0.2];
    let (code, err) = check("elbow3-leaves", &scenario("model = \"elbow3\"", [start[0], start[1], start[2] + 0.25], 0.0, 0.05, ""));
    assert_eq!(code, Some(2), "{err}");
    let (t, t_exit) = (time_in(&err), exit_time(start, 1.3));
    eprintln!("elbow3: refused at t = {t} s, the line leaves the reach at {t_exit:.4} s");
    assert!(t >= t_exit && t < t_exit + 0.002, "refused at {t} s, the path leaves at {t_exit} s: {err}");

    // Out of reach from the start, and too few joints.
    let (code, err) = check("puma560-default", &scenario("model = \"puma560\"", [0.85, 0.2, 0.7], 0.2, -0.01, ""));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("reference") && err.contains("out of reach"), "{err}");
    let (code, err) = check("planar2", &scenario("model = \"planar2\"", [0.85, 0.2, 0.7], 0.2, -0.01, ""));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("reference.kind") && err.contains("3 or more joints"), "{err}");
}
