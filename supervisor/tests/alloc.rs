//! No heap allocation inside the step loop: every scenario in configs/ runs
//! 10,000 in-process steps (plant, boundary, observer, law, recorder) with a
//! counting global allocator armed on this thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use supervisor::engine::{Core, InProcess};
use supervisor::scenario::load;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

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

#[test]
fn step_loops_allocate_nothing() {
    // The counter sees allocations at all.
    ARMED.with(|a| a.set(true));
    let v = std::hint::black_box(vec![1u8; 64]);
    ARMED.with(|a| a.set(false));
    drop(v);
    assert!(COUNT.with(|c| c.get()) >= 1, "the counting allocator does not count");
    let mut files = Vec::new();
    scenarios(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs"), &mut files);
    files.sort();
    assert!(files.len() >= 5, "configs/ has {} scenarios", files.len());
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        // The file's path as source: a relative robot.urdf resolves beside it.
        let source = f.display().to_string();
        let probe = load(&source, &text, &[]).unwrap_or_else(|e| panic!("{e}"));
        let period = probe.scenario.timing.period.0;
        let sets = [format!("run.duration={}", 10_000.0 * period), "metrics.window_start=0".to_string()];
        let loaded = load(&source, &text, &sets).unwrap();
        let s = &loaded.scenario;
        // An external node runs in a process of its own (no in-process engine).
        if s.controller.external().is_some() || s.observer.external().is_some() {
            continue;
        }
        let count = supervisor::with_dof!(loaded.dof, N => {
            let mut engine = InProcess::<N>::new(s, 1).unwrap();
            let sink = BufWriter::with_capacity(1 << 16, std::io::sink());
            let mut core = Core::new(s, N, engine.controller.aux_names(), 1, sink).unwrap();
            // With the progress counter `cosim run --in-process` reads.
            let progress = std::sync::atomic::AtomicU64::new(0);
            COUNT.with(|c| c.set(0));
            ARMED.with(|a| a.set(true));
            let out = engine.run(&mut core, 10_000, Some(&progress));
            ARMED.with(|a| a.set(false));
            assert_eq!(out.steps, 10_001);
            assert_eq!(progress.into_inner(), 10_000 / supervisor::engine::PROGRESS_STRIDE * supervisor::engine::PROGRESS_STRIDE);
            COUNT.with(|c| c.get())
        });
        assert_eq!(count, 0, "{}: {count} heap allocations in 10,000 steps", f.display());
    }
}
