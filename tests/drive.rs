//! `[drive]` in a running graph (docs/drive.md), on
//! configs/examples/drive-puma560-ctc.toml: what the trace records of the
//! drive, recomputed from the trace; the faults on both sides of it; and
//! the input refused: a drive fault without a drive, and one injected live.

use cosim_tests::*;

/// `n η k_t` of the example's drives.
const TORQUE_PER_AMP: f64 = 100.0 * 0.9 * 0.2;

#[test]
fn a_drive_run_records_what_the_motors_applied_under_faults_on_both_sides() {
    let dir = scratch("drive-example");
    let o = run(&configs().join("examples/drive-puma560-ctc.toml"), &dir, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&dir)["engine"], "distributed");
    let (cols, rows) = trace_table(&dir);
    let c = |name: &str| cols.iter().position(|x| x == name).unwrap_or_else(|| panic!("no column {name}"));
    assert_eq!(rows.len(), 20_001);
    // The drive's groups come last, after t_actuate.
    assert_eq!(cols[c("t_actuate") + 1..].join(","), "i1,i2,i3,u1,u2,u3,tau_drive1,tau_drive2,tau_drive3");
    let mut lag = [(0.0, 0); 2];
    for r in &rows {
        let t = r[c("t")];
        for j in 1..=3 {
            let i = r[c(&format!("i{j}"))];
            // The open phase on joint 2 from 10 s leaves 2/3 of k_t.
            let kt = if j == 2 && t >= 10.0 { 1.0 - 0.3333333333333333 } else { 1.0 };
            let tau = r[c(&format!("tau_drive{j}"))];
            assert!((tau - TORQUE_PER_AMP * kt * i).abs() <= 1e-12 * tau.abs().max(1.0), "t = {t}, joint {j}: τ {tau}, i {i}");
            // The bus holds the loop's voltage.
            assert!(r[c(&format!("u{j}"))].abs() <= 48.0);
        }
        // Command side: the bias on joint 1 from 5 s is in the drive's input.
        let bias = if t >= 5.0 { 2.0 } else { 0.0 };
        assert!((r[c("tau_act1")] - r[c("tau_cmd1")] - bias).abs() < 1e-9, "t = {t}");
        // Joint 3's sensor reads 0.5 A high from 15 s: the loop holds the
        // true current 0.5 A under the reference i* = τ* / (n η k_t).
        let below = r[c("tau_act3")] / TORQUE_PER_AMP - r[c("i3")];
        let window = if (12.0..15.0).contains(&t) {
            Some(0)
        } else if t >= 17.0 {
            Some(1)
        } else {
            None
        };
        if let Some(w) = window {
            lag[w].0 += below;
            lag[w].1 += 1;
        }
        let expected = (t >= 5.0) as u32 | (((t >= 10.0) as u32) << 1) | (((t >= 15.0) as u32) << 2);
        assert_eq!(r[c("fault")] as u32, expected, "t = {t}");
    }
    let (before, after) = (lag[0].0 / lag[0].1 as f64, lag[1].0 / lag[1].1 as f64);
    assert!(before.abs() < 0.01 && (after - 0.5).abs() < 0.01, "i* − i: {before} A before the bias, {after} A after");
    // The closed loop still tracks: every joint within 0.1 rad.
    for j in 1..=3 {
        assert!(rows.iter().all(|r| r[c(&format!("e{j}"))].abs() < 0.1), "joint {j} lost track");
    }
    let faults = std::fs::read_to_string(dir.join("faults.csv")).unwrap();
    assert!(faults.contains("2,drive,2,open_phase,10000,") && faults.contains("3,drive,3,current_bias,15000,"), "{faults}");
}

#[test]
fn a_drive_fault_without_a_drive_or_injected_live_is_refused() {
    let dir = scratch("drive-refused");
    let f = dir.join("no-drive.toml");
    let text = std::fs::read_to_string(configs().join("examples/puma560-ctc.toml")).unwrap();
    std::fs::write(&f, format!("{text}\n[[fault]]\ntarget = \"drive\"\njoint = 2\nopen_phase = 0.5\n")).unwrap();
    let o = cosim().arg("check").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("fault.1.target") && err.contains("needs a [drive]"), "{err}");
    // Live: the plant takes its drive faults from the scenario only.
    let run_id = format!("drive-live-{}", std::process::id());
    let mut child = start_long_run_of("examples/drive-puma560-ctc.toml", &run_id, &dir.join("run"), &[]);
    let o = cosim().args(["fault", &run_id, "--target", "drive", "--joint", "2", "--open-phase", "0.5"]).output().unwrap();
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(!o.status.success() && said.contains("schedule it as a [[fault]]"), "{said}");
    // The run goes on, and its trace has no such fault.
    let step = ps_step(&run_id).expect("the run is listed");
    wait_past_step(&run_id, step + 100);
    // SAFETY: kill has no memory preconditions; the child is this test's `cosim run`.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert!(child.wait().unwrap().code().is_some());
    let faults = std::fs::read_to_string(dir.join("run/faults.csv")).unwrap();
    assert_eq!(faults.lines().count(), 4, "only the scenario's three faults: {faults}");
}
