//! The threads the update's `rayon::join`s run on.
//!
//! A join called from a thread outside every rayon pool is injected into the global pool
//! whole, and the caller sleeps until a pool thread has run it: two hand-offs between threads,
//! each a futex wake, four times per update. From a pool's own thread a join is a push onto
//! its local queue that the pool's other thread steals while it is still awake. So the
//! thread that trains becomes thread 0 of a pool of its own ([`adopt`]): the same joins, the
//! same numbers, fewer hand-offs (docs/performance.md has the measurements).

use std::cell::{Cell, RefCell};

thread_local! {
    /// Whether [`adopt_once`] has run on this thread (so a pool that cannot start is not
    /// tried again on every update).
    static TRIED: Cell<bool> = const { Cell::new(false) };
    /// The pool this thread is thread 0 of, kept as long as the thread lives (its other
    /// threads end with it).
    static POOL: RefCell<Option<rayon::ThreadPool>> = const { RefCell::new(None) };
}

/// Makes the calling thread thread 0 of a pool of `threads` threads (`0`: rayon's default,
/// `RAYON_NUM_THREADS` or the machine's cores), unless it is already a thread of some rayon
/// pool (then nothing changes). Returns the number of threads its joins now share.
///
/// A caller that runs several trainings side by side (a sweep's `--jobs`) gives each of its
/// threads its share of the cores; [`crate::sac::Sac::update`] adopts a thread with the
/// default on its first call otherwise. Should the pool not start (no thread could be
/// spawned: the error), joins go to rayon's global pool as before: the numbers are the same
/// either way.
pub fn adopt(threads: usize) -> Result<usize, rayon::ThreadPoolBuildError> {
    if rayon::current_thread_index().is_some() {
        return Ok(rayon::current_num_threads());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("dcil-update-{i}"))
        .use_current_thread()
        .build()?;
    let n = pool.current_num_threads();
    POOL.with_borrow_mut(|p| *p = Some(pool));
    Ok(n)
}

/// [`adopt`] with the default size, the first time a thread outside every pool asks.
pub(super) fn adopt_once() {
    if rayon::current_thread_index().is_none() && !TRIED.replace(true) {
        // A pool that cannot start leaves the joins to rayon's global pool: same numbers.
        let _ = adopt(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_adopted_once_stays_in_its_pool_and_joins_run() {
        std::thread::spawn(|| {
            assert!(rayon::current_thread_index().is_none());
            assert_eq!(adopt(2).unwrap(), 2);
            assert_eq!(rayon::current_thread_index(), Some(0));
            // A second call changes nothing.
            assert_eq!(adopt(1).unwrap(), 2);
            let (a, b) = rayon::join(|| 1 + 1, rayon::current_thread_index);
            assert_eq!(a, 2);
            assert!(b.is_some());
        })
        .join()
        .unwrap();
    }

    #[test]
    fn the_first_update_of_a_thread_adopts_it_once() {
        std::thread::spawn(|| {
            adopt_once();
            assert_eq!(rayon::current_thread_index(), Some(0));
            adopt_once();
            assert_eq!(rayon::current_thread_index(), Some(0));
        })
        .join()
        .unwrap();
    }
}
