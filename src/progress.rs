//! Progress of long work (`recommend`, big sweeps, `validate`, design maps), reported
//! without any terminal I/O in the library.
//!
//! A long-running library function takes an `Option<&dyn Progress>`; `None` (what the
//! plain entry points such as [`crate::sweep::sweep`] pass) reports nothing. The binary
//! passes a progress bar when stderr is a terminal. Reporting never changes a result: the
//! work and its order are the same with and without it.

/// Receives progress reports. Calls may come from several threads at once.
pub trait Progress: Sync {
    /// A new stage of `total` steps begins (`name`: what is being done, e.g. `verifying`).
    fn stage(&self, name: &str, total: u64);
    /// `n` more steps of the current stage are done.
    fn advance(&self, n: u64);
}

/// Starts a stage on `progress`, if any.
pub fn stage(progress: Option<&dyn Progress>, name: &str, total: u64) {
    if let Some(p) = progress {
        p.stage(name, total);
    }
}

/// Advances `progress`, if any, by `n` steps.
pub fn advance(progress: Option<&dyn Progress>, n: u64) {
    if let Some(p) = progress {
        p.advance(n);
    }
}

/// A [`Progress`] that counts, for tests and callers that poll: the stages begun and the
/// steps done in all.
#[derive(Debug, Default)]
pub struct Counter {
    stages: std::sync::Mutex<Vec<(String, u64)>>,
    steps: std::sync::atomic::AtomicU64,
}

impl Counter {
    /// A counter at zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// The stages begun so far, with their totals, in order.
    pub fn stages(&self) -> Vec<(String, u64)> {
        self.stages.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Steps done over every stage.
    pub fn steps(&self) -> u64 {
        self.steps.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl Progress for Counter {
    fn stage(&self, name: &str, total: u64) {
        if let Ok(mut s) = self.stages.lock() {
            s.push((name.to_string(), total));
        }
    }

    fn advance(&self, n: u64) {
        self.steps
            .fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    }
}
