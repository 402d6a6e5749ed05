//! One in-process control step (plant + boundary + observer + law +
//! recording) for the examples and one scenario of each paper. Each sample
//! runs whole chunks of steps and includes the trace writer's flush, so a
//! background writer's formatting is inside the measured time.

#![allow(missing_docs)] // criterion_main! defines an undocumented main

use std::io::{BufWriter, Sink};

use criterion::{Criterion, criterion_group, criterion_main};
use supervisor::engine::{Core, InProcess};
use supervisor::scenario::load;

const CHUNK: u64 = 5000;

fn bench_scenario<const N: usize>(c: &mut Criterion, name: &str, text: &str, sets: &[&str]) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = load(name, text, &sets).unwrap();
    let s = loaded.scenario.clone();
    assert!(s.run.duration.0 / s.timing.period.0 >= CHUNK as f64, "{name}: shorter than a chunk");
    c.bench_function(&format!("in_process_step/{name}"), |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let n = left.min(CHUNK);
                let mut engine = InProcess::<N>::new(&s, 1).unwrap();
                let sink: BufWriter<Sink> = BufWriter::with_capacity(1 << 16, std::io::sink());
                let mut core = Core::new(&s, N, engine.controller.aux_names(), 1, sink).unwrap();
                let t0 = std::time::Instant::now();
                let outcome = engine.run(&mut core, n - 1, None);
                let _ = core.finish(outcome, 0.0);
                total += t0.elapsed();
                left -= n;
            }
            total
        })
    });
}

fn examples(c: &mut Criterion) {
    let elbow3 = include_str!("../../configs/examples/elbow3-ctc.toml");
    bench_scenario::<3>(c, "elbow3-ctc-rk4", elbow3, &["run.duration=10"]);
    bench_scenario::<3>(c, "elbow3-ctc-rk4-inline-writer", elbow3, &["run.duration=10", "recording.writer=inline"]);
    bench_scenario::<3>(c, "elbow3-ctc-rk4-no-trace", elbow3, &["run.duration=10", "recording.every=1000000000"]);
    bench_scenario::<3>(c, "puma560-ctc-rk4", include_str!("../../configs/examples/puma560-ctc.toml"), &["run.duration=10"]);
    bench_scenario::<3>(c, "drive-puma560-ctc", include_str!("../../configs/examples/drive-puma560-ctc.toml"), &["run.duration=10"]);
    bench_scenario::<4>(c, "srs4-pd-gravity-rk4", include_str!("../../configs/examples/srs4-pd-gravity.toml"), &["run.duration=10"]);
}

fn papers(c: &mut Criterion) {
    bench_scenario::<3>(c, "000-fnn-ppcm", include_str!("../../configs/000-fnn-ppcm/fnn-ppcm.toml"), &[]);
    bench_scenario::<4>(c, "001-pt-ntsmc-group1", include_str!("../../configs/001-pt-ntsmc/group1.toml"), &[]);
    bench_scenario::<2>(c, "002-aftsmc-wnn", include_str!("../../configs/002-aftsmc-wnn/aftsmc-wnn.toml"), &[]);
    bench_scenario::<3>(c, "003-cafntsm-ftc-s2", include_str!("../../configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml"), &[]);
    bench_scenario::<3>(c, "004-smfat", include_str!("../../configs/004-mfat/smfat.toml"), &[]);
}

criterion_group!(benches, examples, papers);
criterion_main!(benches);
