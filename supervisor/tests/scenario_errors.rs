//! What a scenario error says: a missing required table is named with the
//! keys it needs, and an error in a `--set` names the override, not a line.

use supervisor::scenario::load;

const GOOD: &str = include_str!("../../configs/examples/puma560-ctc.toml");

fn without_table(text: &str, table: &str) -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line.trim() == format!("[{table}]");
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn a_missing_table_is_named_with_its_required_keys() {
    assert!(load("s.toml", GOOD, &[]).is_ok());
    let e = load("s.toml", &without_table(GOOD, "timing"), &[]).unwrap_err().to_string();
    assert!(e.contains("missing table [timing] (required: period)"), "{e}");
    let e = load("s.toml", &without_table(GOOD, "run"), &[]).unwrap_err().to_string();
    assert!(e.contains("missing table [run] (required: name, duration)"), "{e}");
}

#[test]
fn an_error_in_a_set_names_the_set() {
    let e = load("s.toml", GOOD, &["controller.kp=[1,2]".into()]).unwrap_err();
    assert_eq!(e.error.line, None, "{e}");
    assert!(e.to_string().contains("--set controller.kp=[1,2]: "), "{e}");
    let e = load("s.toml", GOOD, &["timing.period=\"fast\"".into()]).unwrap_err();
    assert!(e.to_string().contains("--set timing.period=\"fast\": "), "{e}");
    assert_eq!(e.error.line, None);
    // The same mistake in the file points at its line.
    let text = GOOD.replacen("period = \"1ms\"", "period = \"fast\"", 1);
    let e = load("s.toml", &text, &[]).unwrap_err();
    assert!(e.error.line.is_some() && !e.to_string().contains("--set"), "{e}");
}

#[test]
fn a_placement_puts_the_observer_and_the_controller_on_either_host_and_never_the_plant() {
    let both = load("s.toml", GOOD, &["placement.observer=remote".into(), "placement.controller=remote".into()]).unwrap();
    assert!(both.scenario.placement.remote(bus::Role::Controller) && both.scenario.placement.remote(bus::Role::Observer));
    // The resolved text keeps the placement; a local one writes nothing.
    let text = supervisor::run::resolved_toml(&both.scenario);
    assert!(text.contains("[placement]") && text.contains("controller = \"remote\""), "{text}");
    let local = load("s.toml", GOOD, &[]).unwrap();
    assert!(!supervisor::run::resolved_toml(&local.scenario).contains("placement"));
    // Each node on its own.
    for (node, other) in [("controller", bus::Role::Observer), ("observer", bus::Role::Controller)] {
        let one = load("s.toml", GOOD, &[format!("placement.{node}=remote")]).unwrap();
        assert!(!one.scenario.placement.remote(other) && !one.scenario.placement.remote(bus::Role::Plant), "{node}");
        let text = supervisor::run::resolved_toml(&one.scenario);
        assert!(text.contains(&format!("{node} = \"remote\"")), "{text}");
    }
    // A program cosim run starts stays on its host.
    let sets =
        |node: &str| vec![format!("{node}.kind=external"), format!("{node}.command=[\"./law\"]"), format!("placement.{node}=remote")];
    for node in ["controller", "observer"] {
        let e = load("s.toml", GOOD, &sets(node)).unwrap_err().to_string();
        assert!(e.contains(&format!("placement.{node}")) && e.contains("external"), "{e}");
    }
    let e = load("s.toml", GOOD, &["placement.plant=remote".into()]).unwrap_err().to_string();
    assert!(e.contains("plant"), "{e}");
}

#[test]
fn with_a_set_an_error_in_the_file_points_at_the_files_own_line() {
    // A set that adds keys above the mistake must not move its line.
    let text = GOOD.replacen("integrator = \"rk4\"", "integrator = \"rk5\"", 1);
    let line = text.lines().position(|l| l.contains("\"rk5\"")).unwrap() + 1;
    let alone = load("s.toml", &text, &[]).unwrap_err();
    assert_eq!(alone.error.line, Some(line), "{alone}");
    for sets in [vec!["run.seed=7".to_string()], vec!["run.seed=7".into(), "timing.latency=\"2ms\"".into(), "friction.viscous=0.1".into()]]
    {
        let e = load("s.toml", &text, &sets).unwrap_err();
        assert_eq!(e.error.line, Some(line), "with {sets:?}: {e}");
        assert_eq!(e.error.path, "timing.integrator", "{e}");
    }
}

#[test]
fn a_syntax_error_names_its_line_even_at_the_end_of_the_file() {
    let cut = GOOD.trim_end().rsplit_once('=').unwrap().0.to_string() + "= ";
    let last = cut.lines().count();
    let e = load("s.toml", &cut, &[]).unwrap_err();
    assert_eq!(e.error.line, Some(last), "{e}");
    let e = load("s.toml", &cut, &["run.seed=2".into()]).unwrap_err();
    assert_eq!(e.error.line, Some(last), "{e}");
}
