//! Every variant the Variants sections of docs/papers/000–004.md mark as
//! selectable, through the real binary: `cosim check`, then a short
//! in-process run whose resolved `config.toml` must carry the override.
//! Plus the variants of issue 22 in closed loop: elbow-down inverse
//! kinematics, 20/32/64 wavelet nodes, the ζ̂(0) initialisations and
//! partial overrides of nested tables.

use crate::common::{cosim, tmp};
use std::path::{Path, PathBuf};
use std::process::Output;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().flat_map(|kv| ["--set".to_string(), kv.to_string()]).collect()
}

/// `cosim run --in-process` of `config` with `extra` overrides into `out`.
fn run(config: &str, extra: &[&str], out: &Path) -> Output {
    cosim().args(["run", "--in-process", "--force", "--out"]).arg(out).arg(root().join(config)).args(sets(extra)).output().unwrap()
}

/// [`run`] of a few steps: the metrics window starts at 0 (unless `extra` sets it).
fn short(config: &str, extra: &[&str], out: &Path) -> Output {
    let mut with = extra.to_vec();
    if !extra.iter().any(|kv| kv.starts_with("metrics.window_start=")) {
        with.push("metrics.window_start=0");
    }
    run(config, &with, out)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn resolved(out: &Path) -> toml::Value {
    toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap()
}

fn lookup<'a>(v: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(v, |v, k| v.get(k))
}

/// Equal as TOML values, integers and floats compared as numbers.
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value as V;
    match (a, b) {
        (V::Integer(x), V::Float(y)) | (V::Float(y), V::Integer(x)) => (*x as f64 - y).abs() <= 1e-12 * y.abs(),
        (V::Array(x), V::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q)),
        _ => a == b,
    }
}

/// A column of `trace.csv`.
fn column(out: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name} in {head:?}"));
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

/// (scenario, overrides, where the variant is named).
const VARIANTS: &[(&str, &[&str], &str)] = &[
    (
        "configs/000-fnn-ppcm/fnn-ppcm.toml",
        &["uncertainty.m_scale=0.8", "uncertainty.c_scale=0.8", "uncertainty.g_scale=0.8"],
        "000 §2.2 A3",
    ),
    (
        "configs/000-fnn-ppcm/fnn-ppcm.toml",
        &[
            "robot.elbow3.i1=[0.7486, 0.5518, 0.5518]",
            "robot.elbow3.i2=[0.3080, 2.3938, 2.4655]",
            "robot.elbow3.i3=[0.0446, 0.7207, 0.7092]",
        ],
        "000 §2.4",
    ),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["robot.elbow3.h=0.8711"], "000 §2.4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["reference.elbow=\"down\""], "000 §2.4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["robot.form=\"chain\""], "000 §2.4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["robot.elbow3.g=9.80665"], "000 A11"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["initial.q_offset=[0.1, 0.05, 0.1]"], "000 §3 A2"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["timing.integrator=\"semi_implicit_euler\""], "000 §3"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["timing.period=\"0.1ms\""], "000 A4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.kappa_r=1.5"], "000 A4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.b_inf=0.0008"], "000 A4"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.adaptation=\"literal\""], "000 A5"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.rbf.gain=0.1"], "000 A5"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.rbf.width=7.0711"], "000 A10"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.kind=\"ft_smc\""], "000 §4.1"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.nn=false"], "000 (cosim)"),
    ("configs/000-fnn-ppcm/fnn-ppcm.toml", &["controller.rbf.leakage=0.01"], "000 (cosim)"),
    ("configs/001-pt-ntsmc/group1.toml", &["controller.tc=8.0", "controller.td=8.0"], "001 §3.2 A5"),
    ("configs/001-pt-ntsmc/group1.toml", &["initial.q_offset=[0.8, 1.0, 1.2, 1.7]"], "001 A4"),
    ("configs/001-pt-ntsmc/group1.toml", &["safety.torque_limit=[80.0, 80.0, 40.0, 40.0]"], "001 A20"),
    ("configs/001-pt-ntsmc/group4.toml", &["controller.k11_form=\"scaled\""], "001 §4.9 A15"),
    ("configs/001-pt-ntsmc/group1.toml", &["controller.lambda=10.0"], "001 A7"),
    ("configs/001-pt-ntsmc/group1.toml", &["controller.n=[0.4, 0.45, 0.45, 0.35]"], "001 §4.5"),
    ("configs/001-pt-ntsmc/group1.toml", &["controller.rbf.width=2.0"], "001 A10"),
    ("configs/001-pt-ntsmc/group4.toml", &["controller.rbf.gain=100.0"], "001 A26"),
    ("configs/001-pt-ntsmc/group1.toml", &["timing.latency=\"1ms\""], "001 §2.3"),
    ("configs/001-pt-ntsmc/group1.toml", &["metrics.window_start=0.1"], "001 A25"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.mother=\"literal\""], "002 §4.4 A5"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.zeta0=\"spread\""], "002 §6.2 A17"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.zeta0=\"random\""], "002 A5"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.delta0=0.8"], "002 §6.2"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.nodes=20"], "002 §6.2 A17"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.sigma=0.01"], "002 A12"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.boundary_layer=0.05"], "002 A18"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["controller.eta=0.8"], "002 A20"),
    ("configs/002-aftsmc-wnn/aftsmc-wnn.toml", &["timing.substep=\"0.1ms\""], "002 §6.2"),
    ("configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", &["timing.integrator=\"dopri5\""], "003 A11"),
    ("configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", &["timing.substep=\"0.1ms\""], "003 §4"),
    ("configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", &["robot.variant=\"akb\""], "003 §2.3"),
    ("configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", &["robot.form=\"chain\""], "003 §2.3"),
    (
        "configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml",
        &["uncertainty.m_scale=1.1", "uncertainty.c_scale=1.1", "uncertainty.g_scale=1.1"],
        "003 §2.5 A5",
    ),
    ("configs/003-cafntsm-ftc/s1-cafntsm-ftc.toml", &["controller.varpi1=0.001", "controller.varpi2=0.001"], "003 A18"),
    ("configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", &["safety.torque_limit=[200.0, 200.0, 100.0]"], "003 §5.12 A24"),
    ("configs/004-mfat/smfat.toml", &["controller.surface=\"literal\""], "004 §5.1 A4"),
    ("configs/004-mfat/smfat.toml", &["controller.switching=\"sign\""], "004 §5.4 A8"),
    ("configs/004-mfat/smfat.toml", &["controller.switching=\"linear\""], "004 §5.4 A8"),
    ("configs/004-mfat/fat.toml", &["controller.phi=0.5"], "004 A8 A15"),
    ("configs/004-mfat/omfat.toml", &["observer.gains=\"standard\""], "004 §4 A6"),
    ("configs/004-mfat/omfat.toml", &["observer.iota=10.0", "observer.substeps=10"], "004 A10"),
    ("configs/004-mfat/smfat.toml", &["friction.viscous=[0.5, 0.5, 0.3]"], "004 §2.3 A2"),
    ("configs/004-mfat/smfat.toml", &["robot.exo3.armature=[0.1, 0.1, 0.05]"], "004 §2.3"),
    ("configs/004-mfat/smfat.toml", &["robot.form=\"chain\""], "004 §2.3"),
    ("configs/004-mfat/smfat.toml", &["timing.period=\"1ms\""], "004 §2.3"),
    ("configs/004-mfat/fat.toml", &["controller.harmonics=32", "controller.period=5.0"], "004 §5.6 A15"),
    ("configs/004-mfat/omfat.toml", &["observer.kind=\"finite_difference\""], "004 §4"),
    ("configs/004-mfat/smfat.toml", &["recording.every=1"], "004 A14"),
];

#[test]
fn every_named_variant_checks_runs_and_is_in_the_resolved_config() {
    let dir = tmp("all");
    for (i, (config, over, from)) in VARIANTS.iter().enumerate() {
        let what = format!("{config} {over:?} ({from})");
        let check = cosim().arg("check").arg(root().join(config)).args(sets(over)).output().unwrap();
        assert!(check.status.success(), "check {what}: {}", String::from_utf8_lossy(&check.stderr));
        let out = dir.join(format!("v{i}"));
        let mut with = over.to_vec();
        with.push("run.duration=0.2");
        let r = short(config, &with, &out);
        assert!(r.status.success(), "run {what}: {}", String::from_utf8_lossy(&r.stderr));
        assert_eq!(summary(&out)["status"], "ok", "{what}");
        let conf = resolved(&out);
        for kv in over.iter() {
            let (k, v) = kv.split_once('=').unwrap();
            if v.ends_with("ms\"") {
                continue; // durations resolve to seconds
            }
            let want: toml::Value = toml::from_str::<toml::Table>(&format!("x = {v}")).unwrap()["x"].clone();
            let got = lookup(&conf, k).unwrap_or_else(|| panic!("{what}: {k} missing in config.toml"));
            assert!(same(got, &want), "{what}: {k} resolved to {got}, set {want}");
        }
    }
}

#[test]
fn one_rbf_key_keeps_the_other_defaults_in_a_file_and_with_set_and_vary() {
    let dir = tmp("rbf");
    let fnn = "configs/000-fnn-ppcm/fnn-ppcm.toml";
    let (base, over) = (dir.join("base"), dir.join("over"));
    assert!(short(fnn, &["run.duration=0.1"], &base).status.success());
    let r = short(fnn, &["run.duration=0.1", "controller.rbf.gain=1"], &over);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (b, o) = (resolved(&base), resolved(&over));
    let (rb, ro) = (lookup(&b, "controller.rbf").unwrap(), lookup(&o, "controller.rbf").unwrap());
    // docs/papers/000.md §4.2 defaults, independent of the code's Default.
    assert!(same(&rb["centres"], &toml::Value::Array([-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5].map(toml::Value::Float).to_vec())));
    assert_eq!((rb["scale"].as_float(), rb["width"].as_float(), rb["gain"].as_float()), (Some(0.2), Some(5.0), Some(0.01)));
    for k in ["centres", "scale", "width", "leakage"] {
        assert_eq!(rb[k], ro[k], "rbf.{k} kept");
    }
    assert_eq!(ro["gain"].as_float(), Some(1.0));
    // Everything else of the resolved scenario is unchanged.
    let mut o2 = o.clone();
    o2["controller"]["rbf"]["gain"] = rb["gain"].clone();
    o2["run"]["name"] = b["run"]["name"].clone();
    assert_eq!(o2, b);

    // The same in a file: a [controller.rbf] table with one key.
    let text = std::fs::read_to_string(root().join(fnn))
        .unwrap()
        .replace("kind = \"fnn_ppcm\"", "kind = \"fnn_ppcm\"\n[controller.rbf]\ngain = 1.0\n");
    let f = dir.join("partial.toml");
    std::fs::write(&f, text).unwrap();
    let file_out = dir.join("file");
    let r = cosim()
        .args(["run", "--in-process", "--set", "run.duration=0.1", "--set", "metrics.window_start=0", "--out"])
        .arg(&file_out)
        .arg(&f)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(lookup(&resolved(&file_out), "controller.rbf").unwrap(), ro);

    // Nested robot and observer tables keep their siblings too.
    let robot = dir.join("robot");
    assert!(short(fnn, &["run.duration=0.1", "robot.elbow3.g=9.80665"], &robot).status.success());
    let e3 = lookup(&resolved(&robot), "robot.elbow3").unwrap().clone();
    assert_eq!(e3["l2"].as_float(), Some(0.7));
    assert_eq!(e3["m"].as_array().unwrap().len(), 3);
    let obs = dir.join("obs");
    assert!(short("configs/004-mfat/omfat.toml", &["run.duration=0.05", "observer.iota=10"], &obs).status.success());
    let ob = lookup(&resolved(&obs), "observer").unwrap().clone();
    assert_eq!((ob["kind"].as_str(), ob["gains"].as_str(), ob["substeps"].as_integer()), (Some("levant"), Some("printed"), Some(1)));

    // And with --vary: two sweep points, one rbf key each.
    let sweep = dir.join("sweep");
    let s = cosim()
        .args(["sweep", "--vary", "controller.rbf.gain=0.01,1", "--set", "run.duration=0.1", "--set", "metrics.window_start=0", "--out"])
        .arg(&sweep)
        .arg(root().join(fnn))
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let rows = std::fs::read_to_string(sweep.join("results.csv")).unwrap();
    assert_eq!(rows.lines().count(), 3, "{rows}");
}

/// elbow3's forward kinematics with the default parameters (h = 0.25, l2 = 0.7, l3 = 0.6).
fn fk(q: [f64; 3]) -> [f64; 3] {
    let r = 0.7 * q[1].cos() + 0.6 * (q[1] + q[2]).cos();
    [r * q[0].cos(), r * q[0].sin(), 0.25 + 0.7 * q[1].sin() + 0.6 * (q[1] + q[2]).sin()]
}

#[test]
fn elbow_down_puts_the_elbow_on_the_other_side_and_the_loop_tracks() {
    let dir = tmp("elbow");
    let fnn = "configs/000-fnn-ppcm/fnn-ppcm.toml";
    let (up, down) = (dir.join("up"), dir.join("down"));
    assert!(run(fnn, &["run.duration=5"], &up).status.success());
    let r = run(fnn, &["run.duration=5", "reference.elbow=\"down\""], &down);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let t = column(&down, "t");
    for (out, sign) in [(&up, -1.0), (&down, 1.0)] {
        let qr: Vec<Vec<f64>> = (1..=3).map(|i| column(out, &format!("qref{i}"))).collect();
        let q: Vec<Vec<f64>> = (1..=3).map(|i| column(out, &format!("q{i}"))).collect();
        for k in 0..t.len() {
            // The reference is the helix of docs/papers/000.md Eq. 44 on both branches.
            let (s, c) = (0.5 * t[k]).sin_cos();
            let x = [0.85 - 0.01 * t[k], 0.2 + 0.2 * s, 0.7 + 0.2 * c];
            let f = fk([qr[0][k], qr[1][k], qr[2][k]]);
            assert!((0..3).all(|i| (f[i] - x[i]).abs() < 1e-9), "t={}: {f:?} vs {x:?}", t[k]);
            assert!(sign * qr[2][k] > 0.1, "qref3 on the {sign} side at t={}", t[k]);
            // The arm itself is on that side once the transient is over.
            if t[k] > 1.0 {
                assert!(sign * q[2][k] > 0.1, "q3 on the {sign} side at t={}", t[k]);
            }
        }
        let m = &summary(out)["metrics"];
        assert_eq!(summary(out)["status"], "ok");
        for j in 0..3 {
            let rmse = m[j]["rmse"].as_f64().unwrap();
            assert!(rmse < 1e-4, "joint {j} rmse {rmse} ({})", out.display());
        }
    }
}

#[test]
fn twenty_thirty_two_and_sixty_four_wavelet_nodes_run_and_track() {
    let dir = tmp("nodes");
    let wnn = "configs/002-aftsmc-wnn/aftsmc-wnn.toml";
    for n in [20, 32, 64] {
        let out = dir.join(format!("n{n}"));
        let r = run(wnn, &["run.duration=12", &format!("controller.nodes={n}")], &out);
        assert!(r.status.success(), "N={n}: {}", String::from_utf8_lossy(&r.stderr));
        let s = summary(&out);
        assert_eq!(s["status"], "ok");
        for j in 0..2 {
            let rmse = s["metrics"][j]["rmse"].as_f64().unwrap();
            assert!(rmse.is_finite() && rmse < 0.05, "N={n} joint {j} rmse {rmse}");
        }
        assert!(same(lookup(&resolved(&out), "controller.nodes").unwrap(), &toml::Value::Integer(n)));
    }
    let bad = cosim().arg("check").arg(root().join(wnn)).args(sets(&["controller.nodes=65"])).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("controller.nodes"), "{}", String::from_utf8_lossy(&bad.stderr));
    // The other capacities: 64 RBF nodes and 32 harmonics run; one more is refused.
    let centres = |n: usize| {
        format!(
            "controller.rbf.centres=[{}]",
            (0..n).map(|i| format!("{:.3}", -1.5 + 3.0 * i as f64 / (n - 1) as f64)).collect::<Vec<_>>().join(", ")
        )
    };
    let fnn = "configs/000-fnn-ppcm/fnn-ppcm.toml";
    let ok = cosim().arg("check").arg(root().join(fnn)).args(sets(&[&centres(64)])).output().unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let out = dir.join("rbf64");
    assert!(short(fnn, &["run.duration=0.2", &centres(64)], &out).status.success());
    assert_eq!(summary(&out)["status"], "ok");
    let bad = cosim().arg("check").arg(root().join(fnn)).args(sets(&[&centres(65)])).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("controller.rbf.centres"));
    let bad = cosim().arg("check").arg(root().join("configs/004-mfat/fat.toml")).args(sets(&["controller.harmonics=33"])).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("controller.harmonics"));
}

#[test]
fn random_zeta_follows_run_seed_and_the_others_ignore_it() {
    let dir = tmp("seed");
    let wnn = "configs/002-aftsmc-wnn/aftsmc-wnn.toml";
    let trace = |init: &str, seed: u64, name: &str| {
        let out = dir.join(name);
        let r = short(wnn, &["run.duration=0.5", &format!("controller.zeta0=\"{init}\""), &format!("run.seed={seed}")], &out);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        std::fs::read_to_string(out.join("trace.csv")).unwrap()
    };
    let (r1, r1b, r2) = (trace("random", 1, "r1"), trace("random", 1, "r1b"), trace("random", 2, "r2"));
    assert_eq!(r1, r1b, "same seed, same run");
    assert_ne!(r1, r2, "another seed, another ζ̂(0)");
    let (l1, l2) = (trace("linspace", 1, "l1"), trace("linspace", 2, "l2"));
    assert_eq!(l1, l2, "the deterministic initialisation does not read the seed");
    let (s1, s2) = (trace("spread", 1, "s1"), trace("spread", 2, "s2"));
    assert_eq!(s1, s2);
    assert_ne!(l1, s1, "spread is another initialisation");
    // The default is linspace: same trace as the shipped file.
    let def = dir.join("def");
    assert!(short(wnn, &["run.duration=0.5"], &def).status.success());
    assert_eq!(std::fs::read_to_string(def.join("trace.csv")).unwrap(), l1);
}
