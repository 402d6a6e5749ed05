//! URDF chains: the plant's derivative `q̈ = M⁻¹(τ − Cq̇ − G)` (through
//! `&dyn Dynamics`, as the plant calls it: terms, then the Cholesky solve)
//! and one 1 ms RK4 plant step (four derivatives), for the 7-joint Panda and
//! the UR5. scripts/pinocchio_bench.py times Pinocchio's ABA at the same
//! Panda state for comparison.

#![allow(missing_docs)] // criterion_main! defines an undocumented main

use std::hint::black_box;
use std::path::{Path, PathBuf};

use bus::{Actuation, joints};
use criterion::{Criterion, criterion_group, criterion_main};
use plant::disturbance::Disturbance;
use plant::friction::Friction;
use plant::integrator::{Integrator, Method, Tolerance};
use plant::plant::forward_dynamics;
use plant::urdf::UrdfSpec;
use plant::{Dynamics, Plant, Vector};

fn robot(path: &str) -> UrdfSpec {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("robots").is_dir())
        .map(PathBuf::from)
        .expect("robots/ above the plant crate");
    UrdfSpec { path: repo.join(path), ..Default::default() }
}

/// The state of scripts/pinocchio_bench.py (within the Panda's limits).
const Q: [f64; 7] = [0.1, -0.4, 0.2, -1.8, 0.3, 1.2, 0.5];
const QD: [f64; 7] = [0.3, -0.2, 0.4, 0.1, -0.5, 0.6, 0.2];
const TAU: [f64; 7] = [1.0, -2.0, 0.5, 3.0, -0.2, 0.1, 0.05];

fn bench<const N: usize>(c: &mut Criterion, name: &str, spec: &UrdfSpec) {
    let model: Box<dyn Dynamics<N>> = spec.build::<N>().expect("robot");
    let (fr, di) = (Friction::<N>::none(), Disturbance::<N>::none());
    let v = |a: &[f64; 7]| Vector::<N>::from_fn(|i, _| a[i]);
    let (q, qd, tau) = (v(&Q), v(&QD), v(&TAU));
    c.bench_function(&format!("urdf/{name}/terms"), |b| b.iter(|| black_box(model.terms(black_box(&q), black_box(&qd)))));
    c.bench_function(&format!("urdf/{name}/forward_dynamics"), |b| {
        b.iter(|| black_box(forward_dynamics(&*model, &fr, &di, 0.0, black_box(&q), black_box(&qd), black_box(&tau))))
    });
    let integrator = Integrator::new(Method::Rk4, Tolerance::default());
    let mut p = Plant::new(model, fr, di, integrator, 1_000_000, q, qd);
    p.push(&Actuation { dof: N as u32, tau: joints(&tau), ..Default::default() });
    c.bench_function(&format!("urdf/{name}/rk4_step_1ms"), |b| {
        b.iter(|| {
            let t = p.time() + 1_000_000;
            p.advance_to(t);
            black_box(p.state())
        })
    });
}

fn robots(c: &mut Criterion) {
    let panda = UrdfSpec {
        tip_link: Some("panda_hand".into()),
        locked: [("panda_finger_joint1".into(), 0.02), ("panda_finger_joint2".into(), 0.02)].into(),
        ..robot("robots/panda/panda.urdf")
    };
    bench::<7>(c, "panda", &panda);
    bench::<6>(c, "ur5", &robot("robots/ur5/ur5_robot.urdf"));
}

criterion_group!(benches, robots);
criterion_main!(benches);
