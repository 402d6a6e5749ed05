//! `[observer]` as a scenario writes it: each kind's name is its TOML tag,
//! the defaults are the documented ones (docs/papers/004.md §4 for Levant's
//! ι = 4.2 and one substep; 50 Hz for the filter, docs/scenario.md), and
//! `validate` draws its ranges exactly at their edges, naming the field.

use observer::{GainForm, ObserverSpec};

fn parse(text: &str) -> ObserverSpec {
    toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

#[test]
fn each_kind_is_named_by_its_tag_and_only_external_has_a_command() {
    for tag in ["pass_through", "finite_difference", "levant"] {
        let s = parse(&format!("kind = \"{tag}\""));
        assert_eq!(s.kind(), tag);
        assert_eq!(s.external(), None, "{tag} runs in process");
    }
    let s = parse("kind = \"external\"\ncommand = [\"bin/fd\", \"--fast\"]");
    assert_eq!(s.kind(), "external");
    assert_eq!(s.external(), Some(&["bin/fd".to_string(), "--fast".to_string()][..]));
}

#[test]
fn omitted_fields_take_the_documented_defaults() {
    assert_eq!(parse("kind = \"finite_difference\""), ObserverSpec::FiniteDifference { cutoff_hz: 50.0 });
    assert_eq!(parse("kind = \"levant\""), ObserverSpec::Levant { iota: 4.2, gains: GainForm::Printed, substeps: 1 });
    assert_eq!(ObserverSpec::default(), ObserverSpec::PassThrough, "no [observer]: the measured velocity");
    assert_eq!(
        parse("kind = \"levant\"\ngains = \"standard\"\nsubsteps = 7\niota = 2.5"),
        ObserverSpec::Levant { iota: 2.5, gains: GainForm::Standard, substeps: 7 }
    );
}

/// The field `validate` names, or `None` when it accepts.
fn refused(s: &ObserverSpec) -> Option<String> {
    s.validate().err().map(|e| {
        assert!(!e.message.is_empty(), "{}: an empty message", e.path);
        e.path
    })
}

#[test]
fn validate_draws_every_range_at_its_edge() {
    assert_eq!(refused(&ObserverSpec::PassThrough), None);
    let fd = |cutoff_hz| refused(&ObserverSpec::FiniteDifference { cutoff_hz });
    for ok in [1e-300, 50.0, 1e300] {
        assert_eq!(fd(ok), None, "cut-off {ok}");
    }
    for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(fd(bad).as_deref(), Some("observer.cutoff_hz"), "cut-off {bad}");
    }
    let lev = |iota, substeps| refused(&ObserverSpec::Levant { iota, gains: GainForm::Standard, substeps });
    for (iota, substeps) in [(1e-300, 1), (4.2, 1), (4.2, 1000), (1e300, 500)] {
        assert_eq!(lev(iota, substeps), None, "ι {iota}, {substeps} substeps");
    }
    for iota in [0.0, -0.0, -4.2, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(lev(iota, 1).as_deref(), Some("observer.iota"), "ι {iota}");
    }
    for substeps in [0, 1001, u32::MAX] {
        assert_eq!(lev(4.2, substeps).as_deref(), Some("observer.substeps"), "{substeps} substeps");
    }
    // A bad ι is named before bad substeps.
    assert_eq!(lev(f64::NAN, 0).as_deref(), Some("observer.iota"));
    let ext = |command: &[&str]| refused(&parse(&format!("kind = \"external\"\ncommand = {command:?}")));
    assert_eq!(ext(&["fd"]), None);
    assert_eq!(ext(&["fd", ""]), None, "only the program must be named");
    for bad in [&[][..], &[""], &["", "fd"]] {
        assert_eq!(ext(bad).as_deref(), Some("observer.command"), "command {bad:?}");
    }
}
