//! Faults are addressed by a 1-based number: `--set fault.N.key=…` edits
//! the N-th `[[fault]]`, errors name it that way, and the trace's `fault`
//! column has bit N − 1 set while fault N is active.

mod common;

use common::run_text;
use supervisor::scenario::load;

const ROTOR: &str = concat!(
    "[run]\nname = \"rotor\"\nduration = 0.5\n\n[timing]\nperiod = \"1ms\"\n\n",
    include_str!("common/rotor.toml"),
    "\n[[fault]]\ntarget = \"actuator\"\nstart = 0.1\nloss = 0.2\n",
    "\n[[fault]]\ntarget = \"actuator\"\nstart = 0.3\nbias = 1.0\n"
);

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|s| s.to_string()).collect()
}

#[test]
fn set_addresses_the_nth_fault() {
    let l = load("rotor", ROTOR, &sets(&["fault.2.loss=0.5", "fault.1.start=0.05"])).unwrap();
    let f = &l.scenario.fault;
    assert_eq!(f.len(), 2);
    assert_eq!((f[0].start, f[0].loss), (Some(0.05), Some(0.2)));
    assert_eq!((f[1].start, f[1].loss, f[1].bias), (Some(0.3), Some(0.5), Some(1.0)));
}

#[test]
fn a_bad_fault_override_names_the_override_and_the_numbering() {
    let e = load("rotor", ROTOR, &sets(&["fault.3.loss=0.5"])).unwrap_err().to_string();
    assert!(e.contains("--set fault.3.loss=0.5") && e.contains("numbered 1 to 2"), "{e}");
    let e = load("rotor", ROTOR, &sets(&["fault.0.loss=0.5"])).unwrap_err().to_string();
    assert!(e.contains("numbered 1 to 2"), "{e}");
    let e = load("rotor", ROTOR, &sets(&["fault.2.loss=1.5"])).unwrap_err();
    assert_eq!(e.error.path, "fault.2.loss", "{e}");
    assert!(e.to_string().contains("--set fault.2.loss=1.5"), "{e}");
    let e = load("rotor", ROTOR, &sets(&["fault.2.lost=0.5"])).unwrap_err().to_string();
    assert!(e.contains("--set fault.2.lost=0.5") && e.contains("lost"), "{e}");
    // The same mistake in the file is the same fault number, with its line.
    let text = ROTOR.replace("bias = 1.0", "bias = 1.0\nloss = 1.5");
    let e = load("rotor", &text, &[]).unwrap_err();
    assert_eq!(e.error.path, "fault.2.loss", "{e}");
    assert!(e.error.line.is_some());
}

#[test]
fn the_trace_bit_of_fault_n_is_n_minus_1() {
    let tr = run_text("rotor", ROTOR, &sets(&["fault.2.start=0.25"]));
    for (t, mask) in tr.col("t").iter().zip(tr.col("fault")) {
        let want = u32::from(*t >= 0.1 - 1e-12) + 2 * u32::from(*t >= 0.25 - 1e-12);
        assert_eq!(mask as u32, want, "t = {t}");
    }
}

#[test]
fn summary_json_numbers_faults_from_1() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fault-addressing-summary");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let l = load("rotor", ROTOR, &[]).unwrap();
    supervisor::run::run_in_process(&l, "rotor-summary", &dir).unwrap();
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let idx: Vec<u64> = s["faults"].as_array().unwrap().iter().map(|f| f["index"].as_u64().unwrap()).collect();
    assert_eq!(idx, [1, 2]);
    assert!(s["faults"][1]["what"].as_str().unwrap().contains("bias"), "{}", s["faults"][1]);
    std::fs::remove_dir_all(&dir).unwrap();
}
