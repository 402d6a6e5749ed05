//! What a user's node reads of CONFIG (`node::view::RunView`, without the
//! supervisor's scenario types) against what the supervisor reads of the
//! same scenario, for every scenario of configs/: the CONFIG text is the
//! resolved scenario the supervisor sends (`supervisor::run::resolved_toml`).

use std::path::{Path, PathBuf};

use node::view::RunView;

fn scenarios(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            scenarios(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

const PUMA_HELIX: &str = "[run]\nname = \"helix\"\nduration = 2.0\n[timing]\nperiod = \"1ms\"\n[robot]\nmodel = \"puma560\"\n\
    [initial]\nq = [0.3, -0.6, 0.4]\n[reference]\nkind = \"cartesian_helix\"\nx0 = 0.45\ny0 = 0.15\nz0 = 0.75\nay = 0.1\naz = 0.1\n\
    vx = -0.005\nomega = 0.5\n[controller]\nkind = \"ctc\"\n";

#[test]
fn a_nodes_view_of_every_config_equals_the_supervisors_scenario() {
    let mut files = Vec::new();
    scenarios(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs"), &mut files);
    assert!(files.len() > 40, "only {} scenarios found", files.len());
    let mut cases: Vec<(String, String)> = files.iter().map(|f| (f.display().to_string(), std::fs::read_to_string(f).unwrap())).collect();
    // A Cartesian path whose inverse kinematics starts from `initial.q` (no `seed`).
    cases.push(("puma560 helix from initial.q".into(), PUMA_HELIX.into()));
    let mut joints = std::collections::BTreeSet::new();
    for (f, text) in &cases {
        let loaded = supervisor::scenario::load(f, text, &[]).unwrap();
        let s = &loaded.scenario;
        let v = RunView::parse(&supervisor::run::resolved_toml(s)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let at = |what: &str| format!("{f}: {what}");
        assert_eq!(v.dof, loaded.dof, "{}", at("dof"));
        assert_eq!(v.period, s.timing.period.0, "{}", at("period"));
        assert_eq!(v.steps, supervisor::engine::step_count(s), "{}", at("steps"));
        assert_eq!(v.placement, s.placement, "{}", at("placement"));
        joints.insert(v.dof);
        bus::with_dof!(v.dof, N => {
            let (mine, theirs) = (v.reference::<N>().unwrap(), supervisor::engine::build_reference::<N>(s).unwrap());
            let (nominal, model) = (v.nominal::<N>().unwrap(), s.uncertainty.nominal_model::<N>(&s.robot).unwrap());
            for i in 0..20 {
                let t = s.run.duration.0 * i as f64 / 19.0;
                let r = mine.at(t);
                assert_eq!(r, theirs.at(t), "{}", at(&format!("reference at t = {t}")));
                assert_eq!(nominal.terms(&r.q, &r.qd), model.terms(&r.q, &r.qd), "{}", at(&format!("nominal model at q_ref({t})")));
            }
        });
    }
    assert!(joints.len() >= 5 && joints.contains(&12), "joint counts covered: {joints:?}");
}

/// The resolved default scenario with `edit` applied to each line of its
/// `[timing]` table and `[reference]` renamed when `drop_reference`.
fn default_config(edit: impl Fn(&str) -> String, drop_reference: bool) -> String {
    let loaded = supervisor::scenario::load("<default>", supervisor::scenario::DEFAULT_SCENARIO, &[]).unwrap();
    let text = supervisor::run::resolved_toml(&loaded.scenario);
    let mut table = "";
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with('[') {
            table = line;
        }
        let line = if table == "[timing]" { edit(line) } else { line.to_string() };
        let line = if drop_reference && line == "[reference]" { "[unread]".to_string() } else { line };
        out.push_str(&line);
        out.push('\n');
    }
    out
}

#[test]
fn a_config_without_a_key_the_node_needs_or_with_a_bad_period_is_refused_naming_it() {
    assert!(RunView::parse(&default_config(str::to_string, false)).is_ok());
    let e = RunView::parse(&default_config(str::to_string, true)).expect_err("no [reference]").to_string();
    assert!(e.contains("missing field `reference`"), "{e}");
    let zero = |l: &str| if l.starts_with("period = ") { "period = 0.0".to_string() } else { l.to_string() };
    let e = RunView::parse(&default_config(zero, false)).expect_err("a zero period").to_string();
    assert!(e.contains("timing.period"), "{e}");
}
