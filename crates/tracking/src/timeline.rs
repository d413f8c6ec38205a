//! The measurement history that makes late measurements usable.
//!
//! Vision measurements arrive with latency and not always in capture order. The timeline keeps
//! the last [`HISTORY_LEN`] accepted measurements in capture-time order, each with the filter
//! state right after it. A measurement newer than all of them is applied to the newest state.
//! An older one is applied to the state of its predecessor, and every later measurement is
//! applied again on top, so the result is the same as if the measurements had arrived in
//! capture order. A measurement older than everything kept is reported as too old.
//!
//! Storage is a fixed ring; the re-application path copies into a scratch array on the stack.
use crate::error::TrackingError;
use crate::position::Correction;
use lissom_math::Real;

/// Accepted measurements kept for re-ordering late ones (0.8 s at 20 Hz).
pub const HISTORY_LEN: usize = 16;

/// A filter the timeline can drive.
pub(crate) trait Filter: Copy {
    type Measurement: Copy;
    fn time_s(&self) -> Real;
    fn measurement_time_s(m: &Self::Measurement) -> Real;
    fn predicted(&self, t_s: Real) -> Self;
    fn corrected(&self, m: &Self::Measurement, gate2: Real) -> Result<Correction<Self>, TrackingError>;
}

#[derive(Clone, Copy)]
struct Entry<F: Filter> {
    measurement: F::Measurement,
    posterior: F,
}

/// What an insertion did.
pub(crate) enum Insertion {
    Accepted { mahalanobis2: Real },
    Outlier { mahalanobis2: Real },
    TooOld { oldest_s: Real },
}

#[derive(Clone, Copy)]
pub(crate) struct Timeline<F: Filter> {
    /// The state before the oldest entry (its posterior once evicted); `None` until then.
    base: Option<F>,
    ring: [Option<Entry<F>>; HISTORY_LEN],
    head: usize,
    n_held: usize,
}

impl<F: Filter> Timeline<F> {
    pub fn new() -> Self {
        Self { base: None, ring: [None; HISTORY_LEN], head: 0, n_held: 0 }
    }

    fn at(&self, k: usize) -> Option<&Entry<F>> {
        if k < self.n_held {
            self.ring[(self.head + k) % HISTORY_LEN].as_ref()
        } else {
            None
        }
    }

    /// The newest posterior.
    pub fn newest(&self) -> Option<&F> {
        self.n_held.checked_sub(1).and_then(|k| self.at(k)).map(|e| &e.posterior)
    }

    /// The oldest time a state is known for.
    pub fn oldest_s(&self) -> Option<Real> {
        match (&self.base, self.at(0)) {
            (Some(base), _) => Some(base.time_s()),
            (None, Some(entry)) => Some(entry.posterior.time_s()),
            (None, None) => None,
        }
    }

    /// Forgets everything and starts from `initial`, the state right after `measurement`.
    pub fn restart(&mut self, measurement: F::Measurement, initial: F) {
        *self = Self::new();
        self.ring[0] = Some(Entry { measurement, posterior: initial });
        self.n_held = 1;
    }

    fn push(&mut self, entry: Entry<F>) {
        if self.n_held == HISTORY_LEN {
            self.base = self.ring[self.head].map(|e| e.posterior);
            self.ring[self.head] = Some(entry);
            self.head = (self.head + 1) % HISTORY_LEN;
        } else {
            self.ring[(self.head + self.n_held) % HISTORY_LEN] = Some(entry);
            self.n_held += 1;
        }
    }

    /// The filter state at `t_s`: the latest posterior at or before `t_s`, predicted to it.
    pub fn state_at(&self, t_s: Real) -> Result<F, TrackingError> {
        let newest = self.newest().ok_or(TrackingError::NotInitialized)?;
        if t_s >= newest.time_s() {
            return Ok(newest.predicted(t_s));
        }
        for k in (0..self.n_held).rev() {
            if let Some(entry) = self.at(k) {
                if entry.posterior.time_s() <= t_s {
                    return Ok(entry.posterior.predicted(t_s));
                }
            }
        }
        match &self.base {
            Some(base) if base.time_s() <= t_s => Ok(base.predicted(t_s)),
            _ => Err(TrackingError::TooOld { t_s, oldest_s: self.oldest_s().unwrap_or(t_s) }),
        }
    }

    /// Gates and applies a measurement at its capture time. The timeline must not be empty.
    pub fn insert(&mut self, measurement: F::Measurement, gate2: Real) -> Result<Insertion, TrackingError> {
        let t_m = F::measurement_time_s(&measurement);
        let newest = *self.newest().ok_or(TrackingError::NotInitialized)?;
        if t_m >= newest.time_s() {
            let correction = newest.predicted(t_m).corrected(&measurement, gate2)?;
            return Ok(match correction.state {
                Some(posterior) => {
                    self.push(Entry { measurement, posterior });
                    Insertion::Accepted { mahalanobis2: correction.mahalanobis2 }
                }
                None => Insertion::Outlier { mahalanobis2: correction.mahalanobis2 },
            });
        }
        self.insert_late(measurement, t_m, gate2)
    }

    fn insert_late(
        &mut self,
        measurement: F::Measurement,
        t_m: Real,
        gate2: Real,
    ) -> Result<Insertion, TrackingError> {
        // n_before entries have capture time <= t_m; the new one goes right after them.
        let mut n_before = 0;
        while self.at(n_before).is_some_and(|e| e.posterior.time_s() <= t_m) {
            n_before += 1;
        }
        let too_old = Insertion::TooOld { oldest_s: self.oldest_s().unwrap_or(t_m) };
        let start = if n_before > 0 {
            match self.at(n_before - 1) {
                Some(entry) => entry.posterior,
                None => return Ok(too_old),
            }
        } else {
            match &self.base {
                // When full, the new entry would be evicted at once: nothing to gain.
                Some(base) if base.time_s() <= t_m && self.n_held < HISTORY_LEN => *base,
                _ => return Ok(too_old),
            }
        };
        let correction = start.predicted(t_m).corrected(&measurement, gate2)?;
        let Some(mut state) = correction.state else {
            return Ok(Insertion::Outlier { mahalanobis2: correction.mahalanobis2 });
        };
        // Replay into a scratch copy so that a failure leaves the timeline unchanged.
        let mut scratch: [Option<Entry<F>>; HISTORY_LEN + 1] = [None; HISTORY_LEN + 1];
        let mut n_scratch = 0;
        for k in 0..n_before {
            scratch[n_scratch] = self.at(k).copied();
            n_scratch += 1;
        }
        scratch[n_scratch] = Some(Entry { measurement, posterior: state });
        n_scratch += 1;
        for k in n_before..self.n_held {
            let Some(entry) = self.at(k).copied() else {
                continue;
            };
            let t_k = entry.posterior.time_s();
            let replayed = state.predicted(t_k).corrected(&entry.measurement, Real::INFINITY)?;
            state = replayed
                .state
                .ok_or(TrackingError::Numerical { what: "replaying a kept measurement failed" })?;
            scratch[n_scratch] = Some(Entry { measurement: entry.measurement, posterior: state });
            n_scratch += 1;
        }
        let base = self.base;
        *self = Self::new();
        self.base = base;
        for entry in scratch.iter().take(n_scratch).flatten() {
            self.push(*entry);
        }
        Ok(Insertion::Accepted { mahalanobis2: correction.mahalanobis2 })
    }
}
