//! The event log: a fixed-capacity ring buffer of `(t_s, kind, detail)`, readable from outside
//! the cycle. The newest entries overwrite the oldest; nothing allocates after construction.

use lissom_math::Real;

/// Capacity of the event log.
pub const EVENT_LOG_LEN: usize = 256;

/// What happened. The `detail` code of an [`Event`] is given per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum EventKind {
    /// The first cycle ran; detail 0.
    Started = 1,
    /// A new plan was accepted; detail = number of primitives.
    PlanAccepted = 2,
    /// A new plan was rejected; detail = the fault's status code.
    PlanRejected = 3,
    /// A mode-3 switch was scheduled; detail = delay until the switch in ms.
    SwitchScheduled = 4,
    /// The switch happened; detail = number of primitives of the new plan.
    Switched = 5,
    /// A primitive started; detail = its index.
    PrimitiveStarted = 6,
    /// Execution was suspended; detail = [`SuspendCause`] code.
    Suspended = 7,
    /// Execution resumed; detail 0.
    Resumed = 8,
    /// A stop began; detail = the status code of its cause.
    StopBegan = 9,
    /// The arm is at rest after a stop; detail = the status code of its cause.
    Stopped = 10,
    /// A new plan is requested; detail = [`ReplanCause`] code.
    ReplanRequested = 11,
    /// Every primitive finished; detail 0.
    Done = 12,
    /// A fault; detail = its status code.
    Fault = 13,
    /// The speed factor target changed; detail = new target in percent.
    SpeedFactor = 14,
    /// The external torque of a joint crossed its threshold; detail = joint index.
    TorqueOverThreshold = 15,
    /// Reset from outside the cycle; detail 0.
    Reset = 16,
}

/// Why the controller suspended (the detail code of [`EventKind::Suspended`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum SuspendCause {
    /// The tracker has not seen the target for longer than the timeout.
    TargetLost = 1,
    /// The target is out of the arm's reach.
    TargetUnreachable = 2,
    /// The person is not looking.
    NotLooking = 3,
    /// The primitive's monitored cost is over its threshold.
    CostOverThreshold = 4,
}

/// Why a new plan is requested (the detail code of [`EventKind::ReplanRequested`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum ReplanCause {
    /// Suspended longer than `max_suspended_s` (MaxLoop).
    SuspendedTooLong = 1,
    /// One primitive ran longer than `max_primitive_s` (MaxLoop).
    PrimitiveTooLong = 2,
    /// A stop's cause cleared.
    AfterStop = 3,
}

/// One log entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Observation time of the cycle that logged it [s].
    pub t_s: Real,
    /// What happened.
    pub kind: EventKind,
    /// A code whose meaning depends on `kind`.
    pub detail: i32,
}

/// The ring buffer.
#[derive(Debug, Clone)]
pub struct EventLog {
    entries: [Event; EVENT_LOG_LEN],
    /// Total number of events ever pushed.
    n_total: u64,
}

impl Default for EventLog {
    fn default() -> Self {
        Self::new()
    }
}

impl EventLog {
    /// An empty log.
    pub fn new() -> Self {
        Self { entries: [Event { t_s: 0.0, kind: EventKind::Started, detail: 0 }; EVENT_LOG_LEN], n_total: 0 }
    }

    /// Append an event, overwriting the oldest when full.
    pub fn push(&mut self, t_s: Real, kind: EventKind, detail: i32) {
        self.entries[(self.n_total % EVENT_LOG_LEN as u64) as usize] = Event { t_s, kind, detail };
        self.n_total += 1;
    }

    /// Number of events ever pushed (so a reader can tell how many it missed).
    pub fn n_total(&self) -> u64 {
        self.n_total
    }

    /// Number of events held.
    pub fn len(&self) -> usize {
        self.n_total.min(EVENT_LOG_LEN as u64) as usize
    }

    /// `true` when nothing was logged.
    pub fn is_empty(&self) -> bool {
        self.n_total == 0
    }

    /// The newest event.
    pub fn last(&self) -> Option<Event> {
        if self.n_total == 0 {
            None
        } else {
            Some(self.entries[((self.n_total - 1) % EVENT_LOG_LEN as u64) as usize])
        }
    }

    /// The held events, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Event> + '_ {
        let n = self.len() as u64;
        let first = self.n_total - n;
        (first..self.n_total).map(move |k| &self.entries[(k % EVENT_LOG_LEN as u64) as usize])
    }

    /// Events with sequence number >= `since` (sequence numbers count from 0 at the first
    /// event), oldest first; those already overwritten are skipped.
    pub fn since(&self, since: u64) -> impl Iterator<Item = &Event> + '_ {
        let first = (self.n_total - self.len() as u64).max(since);
        (first..self.n_total).map(move |k| &self.entries[(k % EVENT_LOG_LEN as u64) as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_the_newest_in_order() {
        let mut log = EventLog::new();
        assert!(log.last().is_none());
        for k in 0..(EVENT_LOG_LEN + 10) {
            log.push(k as Real, EventKind::SpeedFactor, k as i32);
        }
        assert_eq!(log.len(), EVENT_LOG_LEN);
        assert_eq!(log.n_total(), (EVENT_LOG_LEN + 10) as u64);
        let details: Vec<i32> = log.iter().map(|e| e.detail).collect();
        assert_eq!(details.first(), Some(&10));
        assert_eq!(details.last(), Some(&((EVENT_LOG_LEN + 9) as i32)));
        assert!(details.windows(2).all(|w| w[1] == w[0] + 1));
        assert_eq!(log.since((EVENT_LOG_LEN + 8) as u64).count(), 2);
        assert_eq!(log.since(0).count(), EVENT_LOG_LEN, "overwritten entries are skipped");
    }
}
