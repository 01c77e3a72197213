//! Running a piece of work on one of rayon's worker threads.
//!
//! A parallel loop started from a thread outside rayon's pool (the main thread of the command
//! line, the app's fold thread) is handed to the pool as one job: the caller then sleeps until
//! a worker has finished it, and each such loop costs two wake-ups across threads (the worker,
//! then the caller). On this project's 2-core machine those wake-ups cost more than the loops
//! they hand over when the loops are short: a fold step on a ~1k-vertex cell is about a dozen
//! of them (membrane, bending, creases, the crease functional and the gather of each gradient
//! and Hessian), and the worker has gone to sleep during the sequential factorization between
//! them. Started from a worker, a loop is split with the other worker by work stealing while
//! the caller goes on with its own share.
//!
//! Measured (Miura-ori, 986 vertices, paper bending, the 36-step trajectory to 60 deg, wall
//! time of the release build, one run each, alternating): a gradient inside the fold took
//! 1.01-1.49 ms from the main thread and 0.78-0.89 ms on a worker, a Hessian 3.9-6.0 and
//! 3.1-3.8 ms.

/// Runs `work` on a rayon worker thread and returns its result: on the calling thread when it
/// is one already, else handed to the global pool while the caller waits.
///
/// Meant for stretches of work with many short parallel loops and no waiting on anything
/// outside (a callback that may block, such as a paused fold's observer, belongs outside, so
/// that it never holds one of the pool's threads).
pub fn on_worker<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    // `scope` runs its body on the current thread when that is a worker, and injects it into
    // the pool otherwise; no job is spawned in it.
    rayon::scope(|_| work())
}

#[cfg(test)]
mod tests {
    use rayon::prelude::*;

    use super::*;

    #[test]
    fn work_runs_on_a_worker_and_returns_its_result() {
        assert_eq!(
            rayon::current_thread_index(),
            None,
            "tests run outside the pool"
        );
        let (index, sum) = on_worker(|| {
            let sum: u64 = (1..=100u64).into_par_iter().sum();
            (rayon::current_thread_index(), sum)
        });
        assert!(index.is_some(), "the work ran outside the pool");
        assert_eq!(sum, 5050);
        // From a worker it runs where it is.
        let (outer, inner) = on_worker(|| {
            let outer = rayon::current_thread_index();
            (outer, on_worker(rayon::current_thread_index))
        });
        assert_eq!(outer, inner);
    }
}
