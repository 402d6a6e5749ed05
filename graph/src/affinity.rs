//! CPU affinity of the calling thread (Linux `sched_*affinity`): the lockstep
//! graph is pinned to one core, the trace writer steps off it, the bench
//! switches between placements.

/// A set of CPUs.
pub type CpuSet = libc::cpu_set_t;

/// The CPUs the calling thread may run on, if the kernel says.
pub fn current() -> Option<CpuSet> {
    // SAFETY: sched_getaffinity writes into a valid, zeroed cpu_set_t.
    unsafe {
        let mut set: CpuSet = std::mem::zeroed();
        (libc::sched_getaffinity(0, std::mem::size_of::<CpuSet>(), &mut set) == 0).then_some(set)
    }
}

/// Restricts the calling thread to `set` (ignored if the kernel refuses).
pub fn set(set: &CpuSet) {
    // SAFETY: sched_setaffinity reads a valid cpu_set_t.
    unsafe { libc::sched_setaffinity(0, std::mem::size_of::<CpuSet>(), set) };
}

/// The CPUs in `set`, ascending.
pub fn members(set: &CpuSet) -> Vec<usize> {
    // SAFETY: CPU_ISSET reads a valid set at an index below CPU_SETSIZE.
    (0..libc::CPU_SETSIZE as usize).filter(|c| unsafe { libc::CPU_ISSET(*c, set) }).collect()
}

/// The set of the CPUs `cpus`.
pub fn of(cpus: impl IntoIterator<Item = usize>) -> CpuSet {
    // SAFETY: CPU_SET on a valid, zeroed set at indices below CPU_SETSIZE.
    unsafe {
        let mut set: CpuSet = std::mem::zeroed();
        cpus.into_iter().filter(|c| *c < libc::CPU_SETSIZE as usize).for_each(|c| libc::CPU_SET(c, &mut set));
        set
    }
}

/// Busy and total jiffies per CPU from the text of `/proc/stat`
/// (`cpuN user nice system idle iowait irq softirq steal …`).
pub fn cpu_times(stat: &str) -> Vec<(usize, u64, u64)> {
    stat.lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            let cpu = f.next()?.strip_prefix("cpu")?.parse().ok()?;
            let v: Vec<u64> = f.take(8).filter_map(|x| x.parse().ok()).collect();
            let idle = v.get(3).copied().unwrap_or(0) + v.get(4).copied().unwrap_or(0);
            let total: u64 = v.iter().sum();
            Some((cpu, total - idle, total))
        })
        .collect()
}

/// The CPU of `cpus` that was least busy between two `/proc/stat`
/// readings (the first of equals); `cpus[0]` if neither names one of them.
pub fn least_busy(cpus: &[usize], before: &str, after: &str) -> usize {
    let (a, b) = (cpu_times(before), cpu_times(after));
    let busy = |c: usize| -> Option<f64> {
        let (_, b0, t0) = *a.iter().find(|x| x.0 == c)?;
        let (_, b1, t1) = *b.iter().find(|x| x.0 == c)?;
        Some(if t1 > t0 { b1.saturating_sub(b0) as f64 / (t1 - t0) as f64 } else { 0.0 })
    };
    cpus.iter()
        .filter_map(|c| busy(*c).map(|b| (*c, b)))
        .fold(None, |best: Option<(usize, f64)>, x| if best.is_none_or(|b| x.1 < b.1) { Some(x) } else { best })
        .map_or(cpus.first().copied().unwrap_or(0), |b| b.0)
}

/// The allowed CPU that was least busy over the next `window` (from
/// `/proc/stat`); the first allowed CPU if that cannot be read.
pub fn least_loaded(cpus: &[usize], window: std::time::Duration) -> usize {
    let read = || std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let before = read();
    std::thread::sleep(window);
    least_busy(cpus, &before, &read())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_least_busy_cpu_is_the_one_with_the_smallest_busy_fraction() {
        let before = "cpu  10 0 10 100 0 0 0 0 0 0\ncpu0 5 0 5 50 0 0 0 0 0 0\ncpu1 5 0 5 50 0 0 0 0 0 0\ncpu2 0 0 0 0 0 0 0 0 0 0\n";
        // cpu0: 90 of 100 jiffies busy; cpu1: 10 of 100 (iowait counts as idle); cpu2: 50 of 100.
        let after = "cpu  0 0 0 0 0 0 0 0 0 0\ncpu0 95 0 5 60 0 0 0 0 0 0\ncpu1 10 0 10 120 20 0 0 0 0 0\ncpu2 25 0 25 50 0 0 0 0 0 0\n";
        assert_eq!(least_busy(&[0, 1, 2], before, after), 1);
        assert_eq!(least_busy(&[0, 2], before, after), 2);
        // A CPU missing from the readings is skipped; none known: the first allowed.
        assert_eq!(least_busy(&[7, 0], before, after), 0);
        assert_eq!(least_busy(&[7, 8], before, after), 7);
    }
}
