//! One in-process control step (plant + boundary + observer + law + trace
//! row into a sink) for the example and paper scenarios.

use std::io::{BufWriter, Sink};

use criterion::{Criterion, criterion_group, criterion_main};
use supervisor::engine::{Core, InProcess};
use supervisor::scenario::load;

fn bench_scenario<const N: usize>(c: &mut Criterion, name: &str, text: &str, sets: &[&str]) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = load(name, text, &sets).unwrap();
    let s = loaded.scenario.clone();
    let steps = 1000u64;
    c.bench_function(&format!("in_process_step/{name}"), |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let n = left.min(steps);
                let mut engine = InProcess::<N>::new(&s, 1).unwrap();
                let sink: BufWriter<Sink> = BufWriter::with_capacity(1 << 16, std::io::sink());
                let mut core = Core::new(&s, N, engine.controller.aux_names(), 1, sink).unwrap();
                let t0 = std::time::Instant::now();
                engine.run(&mut core, n - 1).unwrap();
                total += t0.elapsed();
                left -= n;
            }
            total
        })
    });
}

fn steps(c: &mut Criterion) {
    bench_scenario::<3>(
        c,
        "elbow3-ctc-rk4",
        include_str!("../../configs/examples/elbow3-ctc.toml"),
        &["run.duration=10"],
    );
    bench_scenario::<3>(
        c,
        "elbow3-ctc-rk4-no-trace",
        include_str!("../../configs/examples/elbow3-ctc.toml"),
        &["run.duration=10", "recording.every=1000000000"],
    );
    bench_scenario::<3>(c, "puma560-ctc-rk4", include_str!("../../configs/examples/puma560-ctc.toml"), &[]);
    bench_scenario::<4>(c, "srs4-pd-gravity-rk4", include_str!("../../configs/examples/srs4-pd-gravity.toml"), &[]);
}

criterion_group!(benches, steps);
criterion_main!(benches);
