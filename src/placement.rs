//! Thread placement for short parallel phases.
//!
//! A chi-square test of 10^6 samples is a parallel phase of about 3 ms. When the worker thread
//! that joins it is woken, Linux may queue it on the CPU of the thread that woke it (for instance
//! while another task briefly runs on the other CPU), and the load balancer takes milliseconds to
//! spread them again. Measured on the 2-core CI machine: in 31 of 100 runs of `mcverify chi2
//! --warp cosine_hemisphere` both threads started the phase on one CPU, and those runs took 10.2 ms
//! (median) instead of 7.6 ms. [`move_off`] moves the calling thread away from a CPU once, at the
//! start of its part of the phase, and leaves the scheduler free afterwards (no pinning).

/// The CPU the calling thread runs on now, if the platform says.
pub fn current_cpu() -> Option<usize> {
    imp::current_cpu()
}

/// If the calling thread runs on `cpu`, move it to another CPU it may run on, and then allow it
/// every CPU it was allowed before: the scheduler stays free to place it later. Does nothing if
/// the thread runs elsewhere, if the phase has more than one thread per CPU the thread may use
/// (`threads`; sharing is then unavoidable, and moving would only churn), or if the platform
/// cannot say.
pub fn move_off(cpu: usize, threads: usize) {
    if current_cpu() == Some(cpu) {
        imp::move_off(cpu, threads);
    }
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
mod imp {
    pub fn current_cpu() -> Option<usize> {
        // SAFETY: sched_getcpu takes no arguments and only returns a number (or -1).
        let c = unsafe { libc::sched_getcpu() };
        usize::try_from(c).ok()
    }

    pub fn move_off(cpu: usize, threads: usize) {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: `cpu_set_t` is a plain bit array, for which all zeros is a valid (empty) value;
        // the pointers passed are to these two local sets, with their true size, and pid 0 names
        // the calling thread. CPU_ISSET/CPU_CLR/CPU_COUNT only read or write bits of the set they
        // are given (CPU_CLR ignores a CPU number past its end).
        unsafe {
            let mut allowed: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, size, &mut allowed) != 0
                || !libc::CPU_ISSET(cpu, &allowed)
            {
                return;
            }
            if usize::try_from(libc::CPU_COUNT(&allowed)).unwrap_or(0) < threads.max(2) {
                return;
            }
            let mut others = allowed;
            libc::CPU_CLR(cpu, &mut others);
            // Excluding the current CPU makes the kernel migrate the thread at once.
            if libc::sched_setaffinity(0, size, &others) == 0 {
                libc::sched_setaffinity(0, size, &allowed);
            }
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    pub fn current_cpu() -> Option<usize> {
        None
    }

    pub fn move_off(_: usize, _: usize) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[allow(unsafe_code)]
    fn allowed_cpus() -> usize {
        // SAFETY: as in `imp::move_off`: a zeroed set of its true size, pid 0 = this thread.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            assert_eq!(
                libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
                0
            );
            libc::CPU_COUNT(&set) as usize
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn moving_off_a_cpu_moves_the_thread_and_keeps_its_affinity() {
        let before = allowed_cpus();
        let c = current_cpu().expect("Linux reports the current CPU");
        // With more threads than CPUs, or off a CPU it is not on: nothing happens.
        move_off(c, before + 1);
        move_off(usize::MAX >> 1, 2);
        assert_eq!(allowed_cpus(), before);
        if before < 2 {
            move_off(c, 1);
            assert_eq!(current_cpu(), Some(c));
            return;
        }
        // The thread leaves its CPU (the scheduler could move it straight back, hence 3 tries),
        // and may again run on every CPU it could before.
        let moved = (0..3).any(|_| {
            let c = current_cpu().unwrap();
            move_off(c, 2);
            current_cpu() != Some(c)
        });
        assert!(moved);
        assert_eq!(allowed_cpus(), before);
    }
}
