//! Fixed-length arrays of a DH table take exactly their length: a 9-value
//! inertia or a 5-value centre of mass is an error, not cut short.

use plant::chain::ChainSpec;

fn parse(link: &str) -> Result<ChainSpec, String> {
    toml::from_str::<ChainSpec>(&format!("[[link]]\na = 0.5\n{link}\n")).map_err(|e| e.message().to_string())
}

#[test]
fn too_long_and_too_short_arrays_are_rejected() {
    let e = parse("inertia = [1, 2, 3, 4, 5, 6, 7, 8, 9]").unwrap_err();
    assert!(e.contains("expected 6 values, got 9"), "{e}");
    let e = parse("com = [-0.25, 0, 0, 7, 8]").unwrap_err();
    assert!(e.contains("expected 3 values, got 5"), "{e}");
    let e = parse("com = [-0.25, 0]").unwrap_err();
    assert!(e.contains("expected 3 values, got 2"), "{e}");
    let e = toml::from_str::<ChainSpec>("gravity = [0, 0, -9.81, 1]\n[[link]]\na = 1\n").unwrap_err();
    assert!(e.message().contains("expected 3 values, got 4"), "{e}");
}

#[test]
fn exact_lengths_are_read_as_written() {
    let c = parse("com = [-0.25, 0, 0.5]\ninertia = [1, 2, 3, 4, 5, 6]").unwrap();
    assert_eq!(c.link[0].com, [-0.25, 0.0, 0.5]);
    assert_eq!(c.link[0].inertia, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(c.gravity, [0.0, 0.0, -9.81], "the default gravity");
    let c = parse("").unwrap();
    assert_eq!(c.link[0].inertia, [0.0; 6], "absent: zero");
}
