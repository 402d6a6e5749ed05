//! `cosim reproduce PAPER|all`: run each paper's experiments, put the
//! paper's numbers next to ours, check each qualitative claim with the
//! number behind it, and write per-paper comparisons and REPRODUCTION.md.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::report::{RunData, comparison, single};
use supervisor::scenario::load;

/// One checked claim.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Claim {
    /// The claim, in the paper's words where possible.
    pub text: String,
    /// What cosim measured.
    pub measured: String,
    /// Whether it holds here.
    pub pass: bool,
}

/// One paper's reproduction.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PaperResult {
    /// Paper id (000 … 004).
    pub id: String,
    /// Title.
    pub title: String,
    /// Markdown table(s) in the paper's form.
    pub table: String,
    /// Claims.
    pub claims: Vec<Claim>,
    /// Deviations from the printed paper.
    pub deviations: Vec<String>,
}

struct Paper {
    id: &'static str,
    dir: &'static str,
    title: &'static str,
    experiments: &'static [&'static str],
    quick: &'static [&'static str],
}

const PAPERS: [Paper; 5] = [
    Paper {
        id: "000",
        dir: "000-fnn-ppcm",
        title: "FNN-PPCM (Vo, Truong & Kang, Mathematics 2023), elbow3",
        experiments: &["fnn-ppcm", "smc", "tsmc", "ftsmc"],
        quick: &["run.duration=6"],
    },
    Paper {
        id: "001",
        dir: "001-pt-ntsmc",
        title: "Predefined-time NTSMC + RBFNN (Sun et al., IEEE TIE 2022), srs4",
        experiments: &["group1", "group2", "group3", "group4"],
        quick: &["run.duration=12", "metrics.window_start=9"],
    },
    Paper {
        id: "002",
        dir: "002-aftsmc-wnn",
        title: "AFTSMC with wavelet network (Rani & Kumar), planar2",
        experiments: &["aftsmc-wnn", "no-learning", "payload"],
        quick: &["run.duration=14", "metrics.window_start=8"],
    },
    Paper {
        id: "003",
        dir: "003-cafntsm-ftc",
        title: "CAFNTSMFTC (Anjum, Sun, Ahmed & Azar, PLoS ONE 2025), puma560",
        experiments: &[
            "s1-ctc",
            "s1-anftsmc",
            "s1-cafntsm-ftc",
            "s2-ctc",
            "s2-anftsmc",
            "s2-li-fixed-time",
            "s2-cafntsm-ftc",
            "s3-ic1",
            "s3-ic2",
            "s3-ic3",
        ],
        quick: &["run.duration=17"],
    },
    Paper {
        id: "004",
        dir: "004-mfat",
        title: "SMFAT / OMFAT / FAT (Brahmi et al., Sensors 2024), exo3",
        experiments: &["smfat", "omfat", "fat"],
        quick: &["run.duration=4"],
    },
];

/// The paper ids.
pub fn ids() -> Vec<&'static str> {
    PAPERS.iter().map(|p| p.id).collect()
}

fn window(r: &RunData, col: &str, t0: f64, t1: f64) -> Vec<f64> {
    let t = r.col("t").unwrap_or(&[]);
    let v = r.col(col).unwrap_or(&[]);
    (0..t.len().min(v.len())).filter(|&k| t[k] >= t0 - 1e-9 && t[k] <= t1 + 1e-9).map(|k| v[k]).collect()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn metric(r: &RunData, j: usize, k: &str) -> f64 {
    r.summary.metrics.get(j).and_then(|m| m.get(k)).unwrap_or(f64::NAN)
}

fn end(r: &RunData) -> f64 {
    r.col("t").and_then(|t| t.last().copied()).unwrap_or(0.0)
}

/// Last time |e_j| is outside `band` (0 if never).
fn last_exit(r: &RunData, j: usize, band: f64) -> f64 {
    let t = r.col("t").unwrap_or(&[]);
    let e = r.col(&format!("e{j}")).unwrap_or(&[]);
    (0..t.len()).filter(|&k| e[k].abs() > band).map(|k| t[k]).fold(0.0, f64::max)
}

fn claim(text: &str, measured: String, pass: bool) -> Claim {
    Claim { text: text.into(), measured, pass }
}

fn v3(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", "))
}

fn all_joints(n: usize, f: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..n).map(f).collect()
}

fn paper000(r: &[RunData]) -> (String, Vec<Claim>) {
    let (f, smc, tsmc, ftsmc) = (&r[0], &r[1], &r[2], &r[3]);
    let paper: [(&str, [f64; 3]); 4] = [
        ("SMC", [1.890e-4, 3.376e-4, 3.502e-4]),
        ("TSMC", [2.475e-5, 4.672e-5, 5.264e-5]),
        ("FTSMC", [2.383e-5, 3.941e-5, 5.030e-5]),
        ("FNN-PPCM", [5.06e-7, 2.39e-7, 2.737e-6]),
    ];
    let ours = [smc, tsmc, ftsmc, f];
    let mut t = String::from(
        "Table 3: RMSE (rad) over 2–20 s.\n\n| controller | E1 paper | E1 cosim | ratio | E2 paper | E2 cosim | ratio | E3 paper | E3 cosim | ratio |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for ((name, p), run) in paper.iter().zip(ours) {
        let _ = write!(t, "| {name} ");
        for j in 0..3 {
            let o = metric(run, j, "rmse");
            let _ = write!(t, "| {:.3e} | {:.3e} | {:.2} ", p[j], o, o / p[j]);
        }
        t += "|\n";
    }
    let e = |x: &RunData| all_joints(3, |j| metric(x, j, "rmse"));
    let (ef, es, et, eft) = (e(f), e(smc), e(tsmc), e(ftsmc));
    let inside = (1..=3).all(|j| {
        let (ee, p) = (f.col(&format!("e{j}")).unwrap_or(&[]), f.col(&format!("P{j}")).unwrap_or(&[]));
        ee.iter().zip(p).all(|(a, b)| a.abs() < *b)
    });
    let ratio = (1..=3).flat_map(|j| {
        let (ee, p) = (f.col(&format!("e{j}")).unwrap_or(&[]), f.col(&format!("P{j}")).unwrap_or(&[]));
        ee.iter().zip(p).map(|(a, b)| a.abs() / b).collect::<Vec<_>>()
    });
    let worst = ratio.fold(0.0, f64::max);
    let chat = |x: &RunData| all_joints(3, |j| metric(x, j, "chattering_cmd")).iter().sum::<f64>();
    let claims = vec![
        claim(
            "FNN-PPCM keeps every joint error inside its prescribed bounds (Figs. 5–7)",
            format!("max |e|/P over the run = {worst:.3}"),
            inside && worst < 1.0,
        ),
        claim(
            "FNN-PPCM has a lower RMSE than SMC on every joint",
            format!("FNN-PPCM {} vs SMC {}", v3(&ef), v3(&es)),
            (0..3).all(|j| ef[j] < es[j]),
        ),
        claim(
            "TSMC and FTSMC have a lower RMSE than SMC on every joint",
            format!("TSMC {} FTSMC {}", v3(&et), v3(&eft)),
            (0..3).all(|j| et[j] < es[j] && eft[j] < es[j]),
        ),
        claim(
            "FNN-PPCM is one to two orders of magnitude below TSMC and FTSMC (Table 3)",
            format!(
                "smallest ratio TSMC or FTSMC / FNN-PPCM over joints = {:.2}",
                (0..3).map(|j| (et[j] / ef[j]).min(eft[j] / ef[j])).fold(f64::MAX, f64::min)
            ),
            (0..3).all(|j| et[j] >= 10.0 * ef[j] && eft[j] >= 10.0 * ef[j]),
        ),
        claim("For FNN-PPCM, E2 < E1 < E3 (Table 3)", v3(&ef), ef[1] < ef[0] && ef[0] < ef[2]),
        claim(
            "FNN-PPCM significantly reduces chattering against SMC, TSMC, FTSMC (Figs. 11–12)",
            format!(
                "Σ chattering (N·m/s): FNN-PPCM {:.1}, SMC {:.1}, TSMC {:.1}, FTSMC {:.1}",
                chat(f),
                chat(smc),
                chat(tsmc),
                chat(ftsmc)
            ),
            chat(f) < 0.1 * chat(smc).min(chat(tsmc)).min(chat(ftsmc)),
        ),
    ];
    (t, claims)
}

fn paper001(r: &[RunData]) -> (String, Vec<Claim>) {
    let (g1, g2, g3, g4) = (&r[0], &r[1], &r[2], &r[3]);
    let iota = 0.01;
    let te = end(g1);
    let ws = g1.summary.window[0];
    let acc = |x: &RunData| all_joints(4, |j| max_abs(&window(x, &format!("e{}", j + 1), ws, te)));
    let conv = |x: &RunData| all_joints(4, |j| last_exit(x, j + 1, iota));
    let (a1, a3, a4) = (acc(g1), acc(g3), acc(g4));
    let (c1, c2) = (conv(g1), conv(g2));
    let p_acc = [1e-3, 1.5e-3, 5.5e-3, 4e-3];
    let p_c1 = [5.2, 5.7, 5.5, 6.1];
    let p_c2 = [4.54, 3.64, 3.45, 4.32];
    let mut t = format!(
        "Group 1 steady accuracy max |e| over t ≥ {ws} s (rad) and practical convergence times into |e| ≤ ι = 0.01 rad (s). The paper's numbers are hardware measurements on a ROKAE arm; cosim runs the srs4 surrogate.\n\n| joint | accuracy paper | accuracy cosim | ratio | conv. G1 paper | conv. G1 cosim | conv. G2 paper | conv. G2 cosim |\n|---|---|---|---|---|---|---|---|\n"
    );
    for j in 0..4 {
        let _ = writeln!(
            t,
            "| {} | {:.1e} | {:.2e} | {:.2} | {} | {:.2} | {} | {:.2} |",
            j + 1,
            p_acc[j],
            a1[j],
            a1[j] / p_acc[j],
            p_c1[j],
            c1[j],
            p_c2[j],
            c2[j]
        );
    }
    let chat = |x: &RunData| all_joints(4, |j| metric(x, j, "chattering_cmd")).iter().sum::<f64>();
    let peak = |x: &RunData| all_joints(4, |j| metric(x, j, "max_abs_torque_cmd"));
    let claims = vec![
        claim(
            "Group 1 converges within its predefined time Td + Tc = 8 s",
            format!("last exit from |e| ≤ ι: {:?} s", c1.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()),
            c1.iter().all(|v| *v < 8.0),
        ),
        claim(
            "Group 2 converges within 6 s",
            format!("{:?} s", c2.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()),
            c2.iter().all(|v| *v < 6.0),
        ),
        claim(
            "A shorter predefined time gives faster convergence (Group 2 vs Group 1)",
            format!(
                "slowest joint: G2 {:.2} s, G1 {:.2} s",
                c2.iter().cloned().fold(0.0, f64::max),
                c1.iter().cloned().fold(0.0, f64::max)
            ),
            c2.iter().cloned().fold(0.0, f64::max) < c1.iter().cloned().fold(0.0, f64::max),
        ),
        claim("Steady accuracy of Group 1 at the mrad level (paper: 1–5.5 mrad)", v3(&a1), a1.iter().all(|v| *v < 1e-2)),
        claim(
            "Group 1 is more accurate than Group 4 (Table II)",
            format!("G1 {} vs G4 {}", v3(&a1), v3(&a4)),
            (0..4).all(|j| a1[j] < a4[j]),
        ),
        claim(
            "Without the NN (Group 3) tracking is significantly worse",
            format!("G3 {} vs G1 {}", v3(&a3), v3(&a1)),
            (0..4).all(|j| a3[j] > 5.0 * a1[j]),
        ),
        claim(
            "Group 1's torque is smoother than Group 4's (Figs. 5 vs 14)",
            format!("Σ chattering (N·m/s): G1 {:.1}, G4 {:.1}", chat(g1), chat(g4)),
            chat(g1) < chat(g4),
        ),
        claim(
            "Group 1 needs a smaller maximum torque than Group 4",
            format!("max |τ|: G1 {} G4 {}", v3(&peak(g1)), v3(&peak(g4))),
            (0..4).all(|j| peak(g1)[j] <= peak(g4)[j]),
        ),
    ];
    (t, claims)
}

fn paper002(r: &[RunData]) -> (String, Vec<Claim>) {
    let (on, off, pay) = (&r[0], &r[1], &r[2]);
    let e = |x: &RunData| all_joints(2, |j| metric(x, j, "rmse"));
    let (eon, eoff, epay) = (e(on), e(off), e(pay));
    let t = format!(
        "The paper reports no numbers (theory only). RMS error over the metrics window (rad):\n\n| experiment | joint 1 | joint 2 |\n|---|---|---|\n| learning on | {:.3e} | {:.3e} |\n| learning off | {:.3e} | {:.3e} |\n| payload m2 1 → 1.5 kg at 10 s | {:.3e} | {:.3e} |\n",
        eon[0], eon[1], eoff[0], eoff[1], epay[0], epay[1]
    );
    let nu = on.col("nu_sum").unwrap_or(&[]);
    let claims = vec![
        claim(
            "All closed-loop signals stay bounded",
            format!(
                "status {}, max |τ| {:.1} N·m",
                on.summary.status.as_str(),
                metric(on, 0, "max_abs_torque_cmd").max(metric(on, 1, "max_abs_torque_cmd"))
            ),
            on.summary.status == supervisor::engine::Status::Ok,
        ),
        claim("The tracking error converges (spec acceptance: RMS < 2e-3 rad)", v3(&eon), eon.iter().all(|v| *v < 2e-3)),
        claim(
            "The WNN learns the dynamics: without learning joint 1 is ≥ 5× worse",
            format!("off / on = {:.1}", eoff[0] / eon[0]),
            eoff[0] >= 5.0 * eon[0],
        ),
        claim(
            "No prior bound is needed: the adaptive bound ν̂ only grows",
            format!("ν̂ sum from {:.3} to {:.3}", nu.first().copied().unwrap_or(0.0), nu.last().copied().unwrap_or(0.0)),
            nu.windows(2).all(|w| w[1] >= w[0]),
        ),
        claim("Robust to an unknown payload change", format!("RMS after the change {}", v3(&epay)), epay.iter().all(|v| *v < 5e-3)),
    ];
    (t, claims)
}

fn paper003(r: &[RunData]) -> (String, Vec<Claim>) {
    let e = |x: &RunData| all_joints(3, |j| metric(x, j, "rmse"));
    let (s1c, s1a, s1f) = (e(&r[0]), e(&r[1]), e(&r[2]));
    let ote = |x: &RunData| {
        let t = x.col("t").unwrap_or(&[]);
        let te = end(x);
        let k0 = (0..t.len()).find(|&k| t[k] >= 10.0).unwrap_or(t.len());
        let v: Vec<f64> = (k0..t.len()).map(|k| (1..=3).map(|j| x.col(&format!("e{j}")).unwrap()[k].powi(2)).sum::<f64>().sqrt()).collect();
        let _ = te;
        rms(&v)
    };
    let (oc, oa, ol, of) = (ote(&r[3]), ote(&r[4]), ote(&r[5]), ote(&r[6]));
    let conv: Vec<f64> = r[7..10].iter().map(|x| (1..=3).map(|j| last_exit(x, j, 0.01)).fold(0.0, f64::max)).collect();
    let bound = supervisor::scenario::Scenario::default_cafntsm_bound();
    let mut t = String::from(
        "The paper reports no numbers (figures only). S1 RMSE over 5–20 s (rad):\n\n| controller | joint 1 | joint 2 | joint 3 |\n|---|---|---|---|\n",
    );
    for (n, v) in [("CTC", &s1c), ("ANFTSMC", &s1a), ("CAFNTSMFTC", &s1f)] {
        let _ = writeln!(t, "| {n} | {:.3e} | {:.3e} | {:.3e} |", v[0], v[1], v[2]);
    }
    let _ = write!(
        t,
        "\nS2 overall tracking error ‖e‖ (RMS over t ≥ 10 s, the faults start at 10 s and 15 s): CTC {oc:.3e}, ANFTSMC {oa:.3e}, Li {ol:.3e}, CAFNTSMFTC {of:.3e} rad.\n\nS3 convergence time into |e| ≤ 0.01 rad for the three initial states: {:.3} s, {:.3} s, {:.3} s (reconstructed bound T_s,max = {bound} s).\n",
        conv[0], conv[1], conv[2]
    );
    let chat = |x: &RunData| all_joints(3, |j| metric(x, j, "chattering_cmd")).iter().sum::<f64>();
    let claims = vec![
        claim(
            "S1: CAFNTSMFTC outperforms ANFTSMC, which outperforms CTC, on every joint",
            format!("CTC {} ANFTSMC {} CAFNTSMFTC {}", v3(&s1c), v3(&s1a), v3(&s1f)),
            (0..3).all(|j| s1c[j] > s1a[j] && s1a[j] > s1f[j]),
        ),
        claim(
            "S2: with actuator faults CAFNTSMFTC has the smallest overall tracking error (Fig. 7)",
            format!("OTE RMS: CTC {oc:.2e} ANFTSMC {oa:.2e} Li {ol:.2e} CAFNTSMFTC {of:.2e}"),
            of < ol && of < oa && of < oc,
        ),
        claim(
            "S2: ranking CTC > ANFTSMC > Li > CAFNTSMFTC",
            format!("{oc:.2e} > {oa:.2e} > {ol:.2e} > {of:.2e}"),
            oc > oa && oa > ol && ol > of,
        ),
        claim(
            "S3: the convergence time is the same for the three initial states and below the fixed-time bound",
            format!("{conv:.3?} s, bound {bound} s"),
            conv.iter().all(|c| *c < bound)
                && conv.iter().cloned().fold(0.0, f64::max) - conv.iter().cloned().fold(f64::MAX, f64::min) < 0.2 * bound,
        ),
        claim(
            "CAFNTSMFTC gives a continuous, chattering-free torque (Fig. 11)",
            format!(
                "Σ chattering (N·m/s) in S2: CAFNTSMFTC {:.1}, Li {:.1}, ANFTSMC {:.1}, CTC {:.1}",
                chat(&r[6]),
                chat(&r[5]),
                chat(&r[4]),
                chat(&r[3])
            ),
            chat(&r[6]) <= chat(&r[4]).min(chat(&r[5])),
        ),
    ];
    (t, claims)
}

fn paper004(r: &[RunData]) -> (String, Vec<Claim>) {
    let te = end(&r[0]);
    let rmsc = |x: &RunData, c: &str| all_joints(3, |j| rms(&window(x, &format!("{c}{}", j + 1), 0.0, te)));
    let paper: [(&str, [f64; 9]); 3] = [
        ("SMFAT", [0.0673, 0.0526, 0.0163, 0.1435, 0.4887, 0.1639, 5.6958, 38.0397, 4.6049]),
        ("OMFAT", [0.0886, 0.0722, 0.0207, 0.5052, 0.5309, 0.3492, 28.5111, 41.9870, 9.6346]),
        ("FAT", [0.1373, 0.1297, 0.0375, 0.7779, 0.7014, 0.3964, 24.9244, 57.5554, 11.4709]),
    ];
    let ours: Vec<Vec<f64>> = r.iter().map(|x| [rmsc(x, "e"), rmsc(x, "s"), rmsc(x, "tau_cmd")].concat()).collect();
    let rows = ["RMS(e1)", "RMS(e2)", "RMS(e3)", "RMS(η1)", "RMS(η2)", "RMS(η3)", "RMS(τ1)", "RMS(τ2)", "RMS(τ3)"];
    let mut t = String::from(
        "Table 1 (RMS over the whole run; e in rad, τ in N·m; RMS(η) is RMS(s) for FAT; ratio = cosim / paper):\n\n| variable | SMFAT paper | SMFAT cosim | ratio | OMFAT paper | OMFAT cosim | ratio | FAT paper | FAT cosim | ratio |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (i, name) in rows.iter().enumerate() {
        let _ = write!(t, "| {name} ");
        for c in 0..3 {
            let _ = write!(t, "| {} | {:.4} | {:.2} ", paper[c].1[i], ours[c][i], ours[c][i] / paper[c].1[i]);
        }
        t += "|\n";
    }
    let (sm, om, fa) = (&ours[0], &ours[1], &ours[2]);
    let om_run = &r[1];
    let obs = rms(&(0..om_run.col("t").map_or(0, |t| t.len()))
        .filter(|&k| om_run.col("t").unwrap()[k] >= 2.0)
        .map(|k| om_run.col("qd1").unwrap()[k] - om_run.col("qdhat1").unwrap()[k])
        .collect::<Vec<_>>());
    let claims = vec![
        claim(
            "RMS(e): SMFAT < OMFAT < FAT on every joint",
            format!("SMFAT {} OMFAT {} FAT {}", v3(&sm[..3]), v3(&om[..3]), v3(&fa[..3])),
            (0..3).all(|j| sm[j] < om[j] && om[j] < fa[j]),
        ),
        claim("RMS(e): SMFAT < FAT on every joint", format!("SMFAT {} FAT {}", v3(&sm[..3]), v3(&fa[..3])), (0..3).all(|j| sm[j] < fa[j])),
        claim(
            "RMS(η): SMFAT < OMFAT < FAT on every joint",
            format!("SMFAT {} OMFAT {} FAT {}", v3(&sm[3..6]), v3(&om[3..6]), v3(&fa[3..6])),
            (3..6).all(|j| sm[j] < om[j] && om[j] < fa[j]),
        ),
        claim(
            "RMS(τ): SMFAT lowest on every joint",
            format!("SMFAT {} OMFAT {} FAT {}", v3(&sm[6..]), v3(&om[6..]), v3(&fa[6..])),
            (6..9).all(|j| sm[j] < om[j] && sm[j] < fa[j]),
        ),
        claim(
            "Joint 2 carries the largest torque, joint 3 has the smallest error (SMFAT)",
            format!("RMS τ {} RMS e {}", v3(&sm[6..]), v3(&sm[..3])),
            sm[7] > sm[6] && sm[7] > sm[8] && sm[2] < sm[0] && sm[2] < sm[1],
        ),
        claim(
            "The observer's velocity estimate matches the true velocity (Fig. 10), joint 1",
            format!("RMS(q̇1 − q̂̇1) over t ≥ 2 s = {obs:.3e} rad/s"),
            obs < 0.05,
        ),
    ];
    (t, claims)
}

fn deviations(id: &str) -> Vec<String> {
    let d: &[&str] = match id {
        "000" => &[
            "The robot is the spec's elbow-RRR reconstruction (A1: no closed form in the paper); h = 0.25, elbow-up IK, g = 9.81.",
            "Initial error q(0) − q_d(0) = [0.30, 0.10, 0.25] rad (A2: not given).",
            "Reaching gain κr = 1 in the control (A4: κ2 = 2 diverges at 1 ms with explicit Euler); κ2 = 2 only in the bounds.",
            "NN weight gain Kw = 0.01 (A5: the printed K⁻¹ = 100 diverges); `adaptation = \"literal\"` keeps the printed law.",
            "Comparison laws SMC/TSMC/FTSMC are equivalent-control designs with W = 10 (A9: the paper gives surfaces only).",
            "|e/P| is clipped below 1 and |ϑ| ≥ 1e-12, |e| ≥ 1e-12 in fractional powers (A7).",
        ],
        "001" => &[
            "Plant: the spec's 4-DOF srs4 surrogate (A1: no model in the paper; the paper's numbers are hardware measurements).",
            "Trajectory, initial state and every Table I gain are the spec's stand-ins (A3, A4, A6, A7, A10); Td = Tc = 4 s (8 s) and 3 s (6 s) (A5).",
            "G5's last term uses |e1|·e2 (A9, the correct derivative); branches per joint (A8).",
            "Group 4's sliding variable and update law are the standard NTSM (A14); −K11 s reading (A15).",
        ],
        "002" => &[
            "The paper has no simulation: plant, trajectory, gains and disturbances are the spec's §6.2 proposal.",
            "Standard separable Mexican hat (A5; `mother = \"literal\"` for eq. 3.5); U with 5 entries (A10); χ̃ read as χ̂ (A7).",
            "Payload test: m2 1.0 → 1.5 kg at 10 s, not told to the controller (spec §6.2 option).",
        ],
        "003" => &[
            "Every equation is a reconstruction (A1: the math was lost); gains other than r1..r3, Kp, Kd are the spec's (§5.8).",
            "PUMA560 from the toolbox standard table (docs/papers/puma560.md §2.1, offsets 0, π, π) with closed-form constants identified from it.",
            "The controller is sampled and held at 1 ms (ZOH), not evaluated inside every RK4 stage (spec §4 allows this variant).",
            "Faults: joint-1 bias 15 + 10 sin 2t at 10 s, joint-2 30 % loss and joint-3 bias 5 + 5 sin 2t at 15 s, abrupt (A6).",
            "ANFTSMC and the Li controller are the spec's generic reconstructions (A20, A21).",
        ],
        "004" => &[
            "Plant: the spec's exo3 surrogate with B = 15 N·m·s/rad lumped damping (A1, A2, A10).",
            "Sliding variable S-REC (A4: the printed S-LIT only proves ė → 0); SMFAT uses sat(η/1) (A8: sign() contradicts Table 1).",
            "Conventional FAT: 11-term Fourier basis, s = ė + 2e, Q = 0.1, initial estimates equal to MFAT's (A15).",
            "Levant observer with the printed ι2 = 1.5 ι^{1/3} (A6), ι = 4.2 (A7); OMFAT keeps a bounded ≈5 Hz limit cycle on joints 2–3 that the differentiator cannot follow.",
            "T = 10 s, dt = 0.1 ms, RMS over all samples (A14).",
        ],
        _ => &[],
    };
    d.iter().map(|s| s.to_string()).collect()
}

/// Runs paper `id` into `out/<dir>/` (`quick` shortens every experiment);
/// returns the result with its claims.
pub fn run_paper(id: &str, out: &Path, quick: bool, distributed: bool) -> Result<PaperResult, crate::StudyError> {
    let p = PAPERS
        .iter()
        .find(|p| p.id == id)
        .ok_or_else(|| crate::StudyError::Failed(format!("unknown paper {id:?}: use one of {:?} or all", ids())))?;
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs").join(p.dir);
    let base = if base.exists() { base } else { PathBuf::from("configs").join(p.dir) };
    let mut runs = Vec::new();
    for e in p.experiments {
        let path = base.join(format!("{e}.toml"));
        let text = std::fs::read_to_string(&path).map_err(|err| crate::StudyError::Failed(format!("{}: {err}", path.display())))?;
        let sets: Vec<String> = if quick { p.quick.iter().map(|s| s.to_string()).collect() } else { Vec::new() };
        let loaded = load(&path.display().to_string(), &text, &sets)?;
        let dir = out.join(p.dir).join(e);
        std::fs::create_dir_all(&dir)?;
        let run_id = format!("repro-{id}-{e}-{}", std::process::id());
        if distributed {
            graph::distributed::run_distributed(&loaded, &run_id, &dir, &Default::default())?;
        } else {
            supervisor::run::run_in_process(&loaded, &run_id, &dir)?;
        }
        let mut r = RunData::read(&dir).map_err(crate::StudyError::Failed)?;
        r.name = e.to_string();
        supervisor::run::write_atomic(&dir.join("report.html"), single(&r).as_bytes())?;
        runs.push(r);
    }
    let (table, claims) = match id {
        "000" => paper000(&runs),
        "001" => paper001(&runs),
        "002" => paper002(&runs),
        "003" => paper003(&runs),
        _ => paper004(&runs),
    };
    let groups: Vec<Vec<&RunData>> = if id == "003" {
        vec![runs[0..3].iter().collect(), runs[3..7].iter().collect(), runs[7..10].iter().collect()]
    } else {
        vec![runs.iter().collect()]
    };
    for (i, g) in groups.iter().enumerate() {
        let name = if groups.len() > 1 { format!("comparison-{}.html", ["s1", "s2", "s3"][i]) } else { "comparison.html".into() };
        let html = comparison(
            &format!("docs/papers/{id}.md: {}", p.title),
            g,
            &format!("<p>Experiments of docs/papers/{id}.md; per-run reports in the sub-directories.</p>"),
        );
        supervisor::run::write_atomic(&out.join(p.dir).join(name), html.as_bytes())?;
    }
    Ok(PaperResult { id: id.into(), title: p.title.into(), table, claims, deviations: deviations(id) })
}

/// `out` as seen from the directory of `file` (for the figure paths of a
/// REPRODUCTION.md written elsewhere): relative when `out` lies under that
/// directory, as given otherwise.
pub fn relative_to(out: &Path, file: &Path) -> PathBuf {
    let parent = file.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match (std::fs::canonicalize(out), std::fs::canonicalize(parent)) {
        (Ok(o), Ok(p)) => o.strip_prefix(&p).map_or_else(|_| out.to_path_buf(), Path::to_path_buf),
        _ => out.to_path_buf(),
    }
}

/// REPRODUCTION.md for the papers reproduced.
pub fn markdown(results: &[PaperResult], command: &str, out: &Path) -> String {
    let mut m = format!(
        "# Reproduction of the five papers\n\nGenerated by `{command}` (in-process engine; `--distributed` runs the same experiments on the process graph with identical traces). Figures: `{}/<paper>/comparison*.html` and one `report.html` per experiment.\n\nEvery number below was measured by that command; nothing was tuned to meet a paper's figure. Where a claim does not hold here it says FAIL with the measured value.\n\n",
        out.display()
    );
    let (pass, total) = results.iter().flat_map(|r| &r.claims).fold((0, 0), |(p, t), c| (p + c.pass as usize, t + 1));
    let _ = writeln!(m, "Claims holding: {pass} of {total}.\n");
    for r in results {
        let _ = writeln!(m, "## docs/papers/{}.md: {}\n\n{}\n### Claims\n", r.id, r.title, r.table);
        for c in &r.claims {
            let _ = writeln!(m, "- **{}** {} — measured: {}", if c.pass { "PASS" } else { "FAIL" }, c.text, c.measured);
        }
        let _ = writeln!(m, "\n### Deviations from the printed paper\n");
        for d in &r.deviations {
            let _ = writeln!(m, "- {d}");
        }
        m += "\n";
    }
    m += VARIANTS;
    m
}

/// The "Variants" section of REPRODUCTION.md: each named variant and the
/// option that selects it.
pub const VARIANTS: &str = include_str!("variants.md");
