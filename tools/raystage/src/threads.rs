//! The worker threads of the subcommands: one rayon pool whose threads are spread one per CPU.
//!
//! Why pin: on a virtual machine, Linux left a new thread on its parent's CPU and the two
//! shared it for milliseconds while the other CPU idled, until the load balancer moved one
//! (likely because a guest counts an idle virtual CPU that the host has descheduled as busy:
//! `vcpu_is_preempted`). Measured on a 2-vCPU KVM guest: 4-17 ms of one CPU lost per run;
//! pinned, `scene3.nic` at `--threads 2` took 0.93-0.96 of the time in alternating pairs
//! (BENCHMARKS.md, "Threads on their own CPUs"). A pool with a thread for every CPU the
//! process may use pins each to its own (round robin past the set's size), starting with the
//! calling thread's CPU. The tile loop hands out work dynamically, so a CPU that another
//! process slows only takes fewer bands. A smaller pool is left to the kernel, and so is
//! every pool under `RAYSTAGE_NO_PIN=1`.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

/// The longest the caller waits for the new threads to start.
const SETTLE_LIMIT: Duration = Duration::from_millis(20);

/// A pool of `threads` workers (default: one per core) whose worker 0 is the calling thread.
/// Where the pool has a thread for every CPU the process may use, each is pinned to its own
/// (module docs) unless `RAYSTAGE_NO_PIN` is set.
///
/// The calling thread being a worker starts one thread fewer, and none with `--threads 1`,
/// so freeing memory sends no TLB-flush interrupts to an idle worker (each one a wake-up of
/// another virtual CPU: up to a millisecond here). Rayon then leaks the pool's registry,
/// which the process needs until it exits anyway.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if let Some(n) = threads {
        anyhow::ensure!(n >= 1, "--threads must be at least 1");
    }
    // Rayon's own default: `RAYON_NUM_THREADS`, else the cores this process may use.
    let n = threads
        .or_else(|| {
            std::env::var("RAYON_NUM_THREADS")
                .ok()?
                .parse()
                .ok()
                .filter(|&n| n > 0)
        })
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let mut builder = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .num_threads(n);
    let cpus = if std::env::var_os("RAYSTAGE_NO_PIN").is_some_and(|v| v != "0") {
        Vec::new()
    } else {
        affinity::cpu_order()
    };
    // Only a pool that fills every allowed CPU is pinned: a smaller one on a bigger machine
    // is better placed by the kernel, which sees the other processes.
    let spread = cpus.len() >= 2 && n >= cpus.len();
    let started = Arc::new(AtomicUsize::new(0));
    if spread {
        let (cpus, started) = (cpus.clone(), Arc::clone(&started));
        builder = builder.start_handler(move |i| {
            // Counted first: the caller waits only for this thread to have run, not for
            // its CPU to be free (another process may hold it).
            started.fetch_add(1, Ordering::Release);
            affinity::pin(cpus[i % cpus.len()]);
        });
    }
    let pool = builder.build().context("cannot start worker threads")?;
    if spread {
        affinity::pin(cpus[0]);
        // A new thread starts on its parent's CPU and may wait there for the parent's time
        // slice before it can pin itself away: yield until every one has started.
        let others = pool.current_num_threads() - 1;
        let t0 = Instant::now();
        while started.load(Ordering::Acquire) < others && t0.elapsed() < SETTLE_LIMIT {
            std::thread::yield_now();
        }
    }
    Ok(pool)
}

#[cfg(target_os = "linux")]
mod affinity {
    /// The CPUs this process may run on, starting with the calling thread's (empty when
    /// unknown).
    pub(super) fn cpu_order() -> Vec<usize> {
        // SAFETY: `cpu_set_t` is plain bits; the calls only write the set they are given.
        let (cpus, here) = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
                return Vec::new();
            }
            let cpus: Vec<usize> = (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect();
            (cpus, libc::sched_getcpu())
        };
        let start = cpus
            .iter()
            .position(|&c| i64::try_from(c).ok() == Some(i64::from(here)))
            .unwrap_or(0);
        let mut order = cpus[start..].to_vec();
        order.extend_from_slice(&cpus[..start]);
        order
    }

    /// Keeps the calling thread on `cpu` (best effort: a refusal leaves it where it was).
    pub(super) fn pin(cpu: usize) {
        // SAFETY: as above.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod affinity {
    /// No pinning off Linux: placement is left to the kernel.
    pub(super) fn cpu_order() -> Vec<usize> {
        Vec::new()
    }

    pub(super) fn pin(_cpu: usize) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pool_has_the_threads_asked_for_and_runs_work_on_each() {
        // Each pool in a thread of its own: the calling thread stays worker 0 of its pool.
        for n in [1, 2, 3] {
            std::thread::spawn(move || {
                let pool = pool(Some(n)).expect("pool");
                assert_eq!(pool.current_num_threads(), n);
                let ran = AtomicUsize::new(0);
                pool.broadcast(|_| ran.fetch_add(1, Ordering::Relaxed));
                assert_eq!(ran.load(Ordering::Relaxed), n);
            })
            .join()
            .expect("no panic");
        }
        let zero = std::thread::spawn(|| pool(Some(0)).is_err()).join();
        assert!(zero.expect("no panic"), "zero threads is an error");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_cpu_order_lists_each_allowed_cpu_once() {
        let order = affinity::cpu_order();
        assert!(!order.is_empty());
        let mut sorted = order.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), order.len(), "each CPU once");
    }
}
