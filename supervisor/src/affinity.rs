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
