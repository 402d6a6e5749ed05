//! One 1 ms plant step (one substep, torque held) per robot model and
//! integrator, and the growth of the generic chain's step with DOF.

#![allow(missing_docs)] // criterion_main! defines an undocumented main

use std::hint::black_box;

use bus::{Actuation, joints};
use criterion::{Criterion, criterion_group, criterion_main};
use plant::chain::{ChainSpec, LinkSpec, SerialChain};
use plant::config::{Form, ModelName, RobotSpec};
use plant::disturbance::Disturbance;
use plant::friction::Friction;
use plant::integrator::{Integrator, Method, Tolerance};
use plant::{Dynamics, Plant, Vector};

fn step<const N: usize>(c: &mut Criterion, name: &str, model: Box<dyn Dynamics<N>>, method: Method) {
    let mut p = Plant::new(
        model,
        Friction::none(),
        Disturbance::none(),
        Integrator::new(method, Tolerance { rtol: 1e-8, atol: 1e-10 }),
        1_000_000,
        Vector::repeat(0.3),
        Vector::repeat(0.1),
    );
    let act = Actuation { dof: N as u32, tau: joints(&Vector::<N>::repeat(1.0)), ..Default::default() };
    p.push(&act);
    c.bench_function(&format!("plant_step/{name}/{method:?}"), |b| {
        b.iter(|| {
            let t = p.time() + 1_000_000;
            p.advance_to(t);
            black_box(p.state())
        })
    });
}

fn models(c: &mut Criterion) {
    for method in [Method::Euler, Method::SemiImplicitEuler, Method::Rk4, Method::Dopri5] {
        for (name, m, form) in [
            ("planar2", ModelName::Planar2, Form::Closed),
            ("elbow3", ModelName::Elbow3, Form::Closed),
            ("elbow3-chain", ModelName::Elbow3, Form::Chain),
            ("puma560", ModelName::Puma560, Form::Closed),
            ("puma560-chain", ModelName::Puma560, Form::Chain),
            ("srs4-chain", ModelName::Srs4, Form::Closed),
            ("exo3", ModelName::Exo3, Form::Closed),
        ] {
            let mut r = RobotSpec::named(m);
            r.form = form;
            match r.dof().unwrap() {
                2 => step::<2>(c, name, r.build().unwrap(), method),
                3 => step::<3>(c, name, r.build().unwrap(), method),
                4 => step::<4>(c, name, r.build().unwrap(), method),
                _ => unreachable!(),
            }
        }
    }
}

fn arm(n: usize) -> ChainSpec {
    let link = (0..n)
        .map(|i| {
            let alpha = if i % 2 == 0 { std::f64::consts::FRAC_PI_2 } else { 0.0 };
            LinkSpec::dh(0.3, alpha, 0.1, 0.0).body(2.0 - 0.2 * i as f64, [-0.15, 0.01, 0.02], [0.02, 0.03, 0.025]).armature(0.1)
        })
        .collect();
    ChainSpec { convention: Default::default(), gravity: [0.0, 0.0, -9.81], link }
}

fn dof_growth(c: &mut Criterion) {
    macro_rules! n {
        ($($n:literal),*) => {$(
            step::<$n>(c, concat!("chain-dof-", $n), Box::new(SerialChain::<$n>::new(&arm($n)).unwrap()), Method::Rk4);
        )*};
    }
    n!(2, 3, 4, 5, 6, 7);
}

criterion_group!(benches, models, dof_growth);
criterion_main!(benches);
