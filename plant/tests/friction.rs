//! Joint friction `F_i = b_i q̇_i + c_i s(q̇_i)` against its closed form:
//! the hard `sign` with sign(0) = 0, and `tanh(q̇/width)`.

use plant::Vector;
use plant::friction::{Friction, FrictionSpec};

fn spec(width: f64) -> FrictionSpec {
    FrictionSpec { viscous: vec![0.5, 0.0, 2.0].into(), coulomb: vec![1.5, 0.8].into(), tanh_width: width }
}

#[test]
fn hard_coulomb_friction_is_a_sign_with_sign_of_zero_zero() {
    let f = Friction::<3>::new(&spec(0.0));
    // Joint 3 has no Coulomb level (the list is short): viscous only.
    for (qd, want) in [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([2.0, -1e-300, 3.0], [0.5 * 2.0 + 1.5, -0.8, 6.0]),
        ([-2.0, 1e-300, -3.0], [-0.5 * 2.0 - 1.5, 0.8, -6.0]),
        ([-0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
    ] {
        let got = f.torque(&Vector::<3>::from(qd));
        assert_eq!(got, Vector::<3>::from(want), "q̇ = {qd:?}");
    }
}

#[test]
fn smooth_coulomb_friction_is_a_tanh_of_the_width() {
    let w = 0.05;
    let f = Friction::<3>::new(&spec(w));
    for v in [-1.0, -0.05, -0.01, 0.0, 0.003, 0.05, 0.2] {
        let got = f.torque(&Vector::<3>::new(v, v, v));
        // tanh x = (e^{2x} − 1)/(e^{2x} + 1)
        let th = ((2.0 * v / w).exp() - 1.0) / ((2.0 * v / w).exp() + 1.0);
        for (i, want) in [0.5 * v + 1.5 * th, 0.8 * th, 2.0 * v].into_iter().enumerate() {
            assert!((got[i] - want).abs() <= 1e-14, "joint {i} at q̇ = {v}: {} vs {want}", got[i]);
        }
    }
    // At one width the Coulomb part is tanh(1) of its level, and it is odd.
    let at = f.torque(&Vector::<3>::new(w, -w, 0.0));
    assert!((at[1] + 0.8 * 0.761_594_155_955_764_9).abs() < 1e-15, "{}", at[1]);
}

#[test]
fn no_friction_is_zero_everywhere() {
    let f = Friction::<3>::none();
    assert_eq!(f.torque(&Vector::<3>::new(1.0, -2.0, 0.0)), Vector::<3>::zeros());
    let empty = Friction::<3>::new(&FrictionSpec::default());
    assert_eq!(empty.torque(&Vector::<3>::new(1.0, -2.0, 0.0)), Vector::<3>::zeros());
}
