//! The supervisor's state machine, as one table.
//!
//! Every cycle the monitors raise at most one trigger (the most urgent: fault, stop, suspend,
//! MaxLoop, then progress), and [`next_state`] looks up `(state, trigger)` in [`TRANSITIONS`].
//! A pair that is not in the table leaves the state unchanged; that is the rule, not an
//! oversight, so that e.g. a suspend event while already suspended or a plan that arrives
//! while stopping does nothing. ARCHITECTURE.md has the same table.

/// The supervisor's states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SupervisorState {
    /// No plan; holding the current pose.
    Idle = 0,
    /// Running the primitives.
    Executing = 1,
    /// A suspend event is active: stopping smoothly on the path (or holding), ready to resume.
    Suspended = 2,
    /// The fastest stop within the limits is running (stop event or fault).
    Stopping = 3,
    /// At rest after a stop; a fault stays here until `reset`.
    Stopped = 4,
    /// Holding and asking for a new plan (MaxLoop, or after a stop cleared).
    Replanning = 5,
    /// The last primitive finished.
    Done = 6,
}

/// What the monitors report to the supervisor in one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// A new plan passed validation.
    PlanAccepted,
    /// A suspend event is active (target lost, unreachable, cost over threshold).
    SuspendRaised,
    /// No suspend event is active any more.
    SuspendCleared,
    /// A stop event: external torque or predicted collision.
    StopRaised,
    /// A fault: bad observation, late cycle, bad plan, internal failure.
    FaultRaised,
    /// The stop has brought the arm to rest.
    AtRest,
    /// The cause of a (non-fault) stop has been clear for the recovery time.
    StopCleared,
    /// MaxLoop: suspended or in one primitive for too long.
    MaxLoop,
    /// The last primitive's stop condition was met.
    PrimitivesDone,
}

use SupervisorState as S;
use Trigger as T;

/// The transition table: `(from, trigger, to)`.
pub const TRANSITIONS: &[(SupervisorState, Trigger, SupervisorState)] = &[
    (S::Idle, T::PlanAccepted, S::Executing),
    (S::Idle, T::StopRaised, S::Stopping),
    (S::Idle, T::FaultRaised, S::Stopping),
    (S::Executing, T::PlanAccepted, S::Executing),
    (S::Executing, T::SuspendRaised, S::Suspended),
    (S::Executing, T::StopRaised, S::Stopping),
    (S::Executing, T::FaultRaised, S::Stopping),
    (S::Executing, T::MaxLoop, S::Replanning),
    (S::Executing, T::PrimitivesDone, S::Done),
    (S::Suspended, T::SuspendCleared, S::Executing),
    (S::Suspended, T::PlanAccepted, S::Executing),
    (S::Suspended, T::StopRaised, S::Stopping),
    (S::Suspended, T::FaultRaised, S::Stopping),
    (S::Suspended, T::MaxLoop, S::Replanning),
    (S::Stopping, T::AtRest, S::Stopped),
    (S::Stopped, T::StopCleared, S::Replanning),
    (S::Replanning, T::PlanAccepted, S::Executing),
    (S::Replanning, T::StopRaised, S::Stopping),
    (S::Replanning, T::FaultRaised, S::Stopping),
    (S::Done, T::PlanAccepted, S::Executing),
    (S::Done, T::StopRaised, S::Stopping),
    (S::Done, T::FaultRaised, S::Stopping),
];

/// The state after `trigger` in `state`, or `None` when the pair is not in the table (the
/// state does not change).
pub fn next_state(state: SupervisorState, trigger: Trigger) -> Option<SupervisorState> {
    TRANSITIONS.iter().find(|(from, t, _)| *from == state && *t == trigger).map(|(_, _, to)| *to)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_no_duplicate_pairs() {
        for (i, a) in TRANSITIONS.iter().enumerate() {
            for b in &TRANSITIONS[i + 1..] {
                assert!(!(a.0 == b.0 && a.1 == b.1), "duplicate row {a:?} / {b:?}");
            }
        }
    }

    #[test]
    fn every_moving_state_can_stop_and_a_fault_is_latched() {
        for s in [S::Idle, S::Executing, S::Suspended, S::Replanning, S::Done] {
            assert_eq!(next_state(s, T::FaultRaised), Some(S::Stopping), "{s:?}");
            assert_eq!(next_state(s, T::StopRaised), Some(S::Stopping), "{s:?}");
        }
        // Stopped leaves only through StopCleared (the controller never raises it for a
        // fault), and a plan cannot restart a stopped arm directly.
        assert_eq!(next_state(S::Stopped, T::PlanAccepted), None);
        assert_eq!(next_state(S::Stopping, T::PlanAccepted), None);
    }
}
