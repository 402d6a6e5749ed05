//! One update of each velocity observer at 3 joints, 1 ms period, on a
//! measured sine trajectory.

#![allow(missing_docs)] // criterion_main! defines an undocumented main

use std::hint::black_box;

use bus::{Header, Measurement};
use criterion::{Criterion, criterion_group, criterion_main};
use observer::{Estimator, GainForm, ObserverSpec};

fn bench(c: &mut Criterion, name: &str, spec: ObserverSpec) {
    let dt = 1e-3;
    let mut obs = Estimator::<3>::new(&spec, dt);
    let mut k = 0u64;
    c.bench_function(&format!("observer_update/{name}"), |b| {
        b.iter(|| {
            let t = k as f64 * dt;
            let mut m = Measurement { h: Header::new(1, k, (t * 1e9) as i64), dof: 3, ..Default::default() };
            for j in 0..3 {
                m.q[j] = (t + j as f64).sin();
                m.qd[j] = (t + j as f64).cos();
            }
            k += 1;
            black_box(obs.update(black_box(&m)))
        })
    });
}

fn observers(c: &mut Criterion) {
    bench(c, "pass_through", ObserverSpec::PassThrough);
    bench(c, "finite_difference", ObserverSpec::FiniteDifference { cutoff_hz: 50.0 });
    bench(c, "levant", ObserverSpec::Levant { iota: 4.2, gains: GainForm::default(), substeps: 1 });
    bench(c, "levant-10-substeps", ObserverSpec::Levant { iota: 4.2, gains: GainForm::default(), substeps: 10 });
}

criterion_group!(benches, observers);
criterion_main!(benches);
