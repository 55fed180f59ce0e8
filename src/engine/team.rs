//! A team of threads that run one job together, in lockstep: the caller is member 0, the
//! others are threads started once with the simulation and parked between jobs.
//!
//! A step of the threaded engine (`threaded.rs`) is a few phases separated by
//! [`Team::barrier`]; each costs two atomic operations and a short spin while the members are
//! running, instead of a fork and a join of a general-purpose pool (rayon's `install` wakes
//! sleeping workers and puts the caller to sleep on a lock, tens of microseconds each time;
//! see `report/bench/THREADS.md`). A member that waits longer than [`SPIN`] parks (no core
//! is burnt on a loaded machine); the member completing a barrier or starting a job wakes the
//! parked ones.
//!
//! A panic in any member poisons the team: the members waiting at a barrier panic too, the job
//! ends, and [`Team::run`] panics in the caller with the first message, so a bug cannot
//! deadlock the team.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long a member spins on a barrier or between jobs before it parks.
const SPIN: Duration = Duration::from_micros(50);

/// The job of one [`Team::run`], borrowed for the call (lifetime erased while it runs).
type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    size: usize,
    /// Bumped once per job; a worker runs the job when it sees a new value.
    epoch: AtomicU64,
    job: Mutex<Option<JobPtr>>,
    /// Workers still running the current job.
    running: AtomicUsize,
    /// Arrivals at the current barrier, and the barriers completed so far.
    arrived: AtomicUsize,
    generation: AtomicU64,
    poisoned: AtomicBool,
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    quit: AtomicBool,
    /// Every member's thread (member 0: the caller of the running job), to unpark: written
    /// by [`Team::new`] and by [`Team::run`] before a job starts, read by the members only while
    /// it runs.
    threads: UnsafeCell<Vec<Option<Thread>>>,
}

// SAFETY: `threads` is the only field without its own synchronisation: it is written only
// while no job runs (`Team::new`, and `Team::run` before it publishes the job with the epoch's
// release) and read only by members of a running job (after the epoch's acquire, before the
// release of their decrement of `running`, which `Team::run` acquires before it returns).
unsafe impl Sync for Shared {}

#[derive(Clone, Copy)]
struct JobPtr(Job);
// SAFETY: the pointee is `Sync` and outlives every use (see `Team::run`).
unsafe impl Send for JobPtr {}

/// See the module docs.
pub(super) struct Team {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({} members)", self.shared.size)
    }
}

impl Team {
    /// A team of `size >= 2` members: starts `size - 1` threads.
    pub(super) fn new(size: usize) -> std::io::Result<Team> {
        assert!(size >= 2, "a team has at least two members");
        let shared = Arc::new(Shared {
            size,
            epoch: AtomicU64::new(0),
            job: Mutex::new(None),
            running: AtomicUsize::new(0),
            arrived: AtomicUsize::new(0),
            generation: AtomicU64::new(0),
            poisoned: AtomicBool::new(false),
            panic: Mutex::new(None),
            quit: AtomicBool::new(false),
            threads: UnsafeCell::new(vec![None; size]),
        });
        let mut workers = Vec::with_capacity(size - 1);
        let mut handles = vec![None; size];
        for (id, h) in handles.iter_mut().enumerate().skip(1) {
            let sh = Arc::clone(&shared);
            let w = std::thread::Builder::new()
                .name(format!("engine-{id}"))
                .spawn(move || worker(sh, id))?;
            *h = Some(w.thread().clone());
            workers.push(w);
        }
        // SAFETY: no job has run yet (see `Shared::threads`).
        unsafe { *shared.threads.get() = handles };
        Ok(Team { shared, workers })
    }

    /// Members, the caller included.
    pub(super) fn size(&self) -> usize {
        self.shared.size
    }

    /// Run `job(member)` on every member (the caller is member 0) and return when all have
    /// finished. Panics (after every member has finished) if a member panicked.
    pub(super) fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let sh = &*self.shared;
        // SAFETY: no job runs (see `Shared::threads`); `run` takes the team's only entry.
        unsafe { (&mut *sh.threads.get())[0] = Some(std::thread::current()) };
        // SAFETY: the pointer is only dereferenced by the workers between the epoch bump below
        // and their decrement of `running`, and this function does not return before
        // `running` is back to zero: the borrow outlives every use.
        let erased: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job) };
        *lock(&sh.job) = Some(JobPtr(erased));
        sh.running.store(sh.size - 1, Ordering::SeqCst);
        sh.epoch.fetch_add(1, Ordering::SeqCst);
        self.unpark_others(0);
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| job(0))) {
            sh.poison(p);
        }
        let t0 = Instant::now();
        while sh.running.load(Ordering::Acquire) != 0 {
            if t0.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park_timeout(Duration::from_millis(1));
            }
        }
        *lock(&sh.job) = None;
        if sh.poisoned.swap(false, Ordering::SeqCst) {
            sh.arrived.store(0, Ordering::SeqCst);
            let p = lock(&sh.panic).take();
            resume_unwind(p.unwrap_or_else(|| Box::new("a member of the engine's team panicked")));
        }
    }

    /// Wait until every member has reached this barrier (call it from every member of a running
    /// job, the same number of times). Panics if the team is poisoned.
    #[inline]
    pub(super) fn barrier(&self, member: usize) {
        let sh = &*self.shared;
        let gen = sh.generation.load(Ordering::Acquire);
        if sh.arrived.fetch_add(1, Ordering::AcqRel) + 1 == sh.size {
            sh.arrived.store(0, Ordering::Relaxed);
            sh.generation.store(gen + 1, Ordering::Release);
            self.unpark_others(member);
            return;
        }
        let t0 = Instant::now();
        let mut spins = 0u32;
        while sh.generation.load(Ordering::Acquire) == gen {
            if sh.poisoned.load(Ordering::Relaxed) {
                panic!("another member of the engine's team panicked");
            }
            spins = spins.wrapping_add(1);
            if spins % 64 != 0 || t0.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park_timeout(Duration::from_millis(1));
            }
        }
    }

    fn unpark_others(&self, me: usize) {
        // SAFETY: called by members of a running job (see `Shared::threads`).
        let th = unsafe { &*self.shared.threads.get() };
        for (i, t) in th.iter().enumerate() {
            if i != me {
                if let Some(t) = t {
                    t.unpark();
                }
            }
        }
    }
}

impl Shared {
    fn poison(&self, p: Box<dyn std::any::Any + Send>) {
        let mut slot = lock(&self.panic);
        if slot.is_none() {
            *slot = Some(p);
        }
        self.poisoned.store(true, Ordering::SeqCst);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::SeqCst);
        self.shared.epoch.fetch_add(1, Ordering::SeqCst);
        for w in &self.workers {
            w.thread().unpark();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

fn worker(sh: Arc<Shared>, id: usize) {
    let mut seen = 0u64;
    loop {
        let t0 = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = sh.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            spins = spins.wrapping_add(1);
            if spins % 64 != 0 || t0.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park();
            }
        }
        if sh.quit.load(Ordering::SeqCst) {
            return;
        }
        let job = *lock(&sh.job);
        if let Some(JobPtr(job)) = job {
            // SAFETY: see `Team::run`: the job outlives this call.
            let f = unsafe { &*job };
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| f(id))) {
                sh.poison(p);
            }
        }
        // the caller's thread is read before the decrement: once `running` is zero the next
        // job may replace it
        // SAFETY: this member still runs the job (see `Shared::threads`).
        let caller = unsafe { (&*sh.threads.get())[0].clone() };
        if sh.running.fetch_sub(1, Ordering::AcqRel) == 1 {
            if let Some(t) = caller {
                t.unpark();
            }
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A slice shared by the members of a job, each reading and writing the parts the phase gives
/// it (a raw pointer and a length: it neither borrows nor owns).
pub(super) struct Raw<T> {
    ptr: *mut T,
    len: usize,
}

impl<T> Clone for Raw<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Raw<T> {}

// SAFETY: `Raw` is a pointer handed to the members of one job; every access goes through the
// unsafe methods below, whose callers guarantee that no element is written by one member while
// another reads or writes it in the same phase.
unsafe impl<T: Send> Send for Raw<T> {}
unsafe impl<T: Send> Sync for Raw<T> {}

impl<T> Raw<T> {
    /// The slice's pointer and length (the slice must outlive every use).
    pub(super) fn new(s: &mut [T]) -> Raw<T> {
        Raw {
            ptr: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// Elements.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Element `i`, shared.
    ///
    /// # Safety
    /// No member writes element `i` during the current phase, and the slice is alive.
    #[inline(always)]
    pub(super) unsafe fn at(&self, i: usize) -> &T {
        assert!(i < self.len);
        &*self.ptr.add(i)
    }

    /// Element `i`, exclusive.
    ///
    /// # Safety
    /// No other member reads or writes element `i` during the current phase, and the slice is
    /// alive.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn at_mut(&self, i: usize) -> &mut T {
        assert!(i < self.len);
        &mut *self.ptr.add(i)
    }

    /// Elements `r`, shared.
    ///
    /// # Safety
    /// As [`Raw::at`] for every element of `r`.
    #[inline(always)]
    pub(super) unsafe fn slice(&self, r: std::ops::Range<usize>) -> &[T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts(self.ptr.add(r.start), r.end - r.start)
    }

    /// Elements `r`, exclusive.
    ///
    /// # Safety
    /// As [`Raw::at_mut`] for every element of `r`.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn slice_mut(&self, r: std::ops::Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start)
    }
}
