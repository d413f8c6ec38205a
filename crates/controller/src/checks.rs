//! Stage 1 and 2 of a cycle: observation checks (faults) and perception updates.

use lissom_math::{all_finite, Real};

use crate::controller::Controller;
use crate::events::EventKind;
use crate::io::{Human, Observation, Status, Vec3};
use crate::trajectory::JointState;

fn finite3(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Controller {
    /// Shape, finiteness, timing and following-error checks. The first valid cycle also
    /// initializes the commanded state from the measured one.
    pub(crate) fn check_observation(&mut self, obs: &Observation<'_>) -> Option<Status> {
        let n = self.model.dofs();
        if obs.q_rad.len() != n
            || obs.qd_rad_s.len() != n
            || obs.tau_ext_n_m.is_some_and(|tau| tau.len() != n)
        {
            return Some(Status::FaultObservationShape);
        }
        let finite = obs.t_s.is_finite()
            && all_finite(obs.q_rad)
            && all_finite(obs.qd_rad_s)
            && obs.tau_ext_n_m.is_none_or(all_finite)
            && obs.vision.iter().all(|m| m.t_s.is_finite() && finite3(&m.object_in_base_m))
            && obs.human.is_none_or(|h| h.all_finite())
            && obs
                .new_plan
                .is_none_or(|p| p.t1_s.is_finite() && p.object_in_base_m.as_ref().is_none_or(finite3));
        if !finite {
            return Some(Status::FaultNonFinite);
        }
        let Some(last) = self.last_t_s else {
            // First cycle: the arm is wherever it is; command it to stay there. After a reset
            // while the commanded motion has not ended (and the arm follows it), that motion
            // continues instead and the idle brake ends it: a jump to rest would pass every
            // acceleration and jerk limit.
            let following = (0..n).all(|i| {
                (obs.q_rad[i] - self.guard.state().q[i]).abs()
                    <= self.config.thresholds.following_error_max_rad
            });
            if self.guard.at_rest() || !following {
                self.guard.reset_to(&JointState::at_rest(obs.q_rad));
            }
            self.last_t_s = Some(obs.t_s);
            self.state_since_s = obs.t_s;
            self.primitive_started_s = obs.t_s;
            self.log.push(obs.t_s, EventKind::Started, 0);
            return None;
        };
        let dt = obs.t_s - last;
        if !(dt > 0.0) {
            return Some(Status::FaultTimeNotIncreasing);
        }
        self.last_t_s = Some(obs.t_s);
        let cycle = self.config.cycle_s;
        let f = self.config.thresholds.late_cycle_fraction;
        if dt >= (2.0 - f) * cycle {
            return Some(Status::FaultMissedCycle);
        }
        if (dt - cycle).abs() > f * cycle {
            return Some(Status::FaultLateCycle);
        }
        let commanded = self.guard.state();
        let mut error: Real = 0.0;
        for i in 0..n {
            error = error.max((obs.q_rad[i] - commanded.q[i]).abs());
        }
        if error > self.config.thresholds.following_error_max_rad {
            return Some(Status::FaultFollowingError);
        }
        None
    }

    /// Vision into the tracker, the human into the cost maps and the clearance monitor.
    pub(crate) fn perceive(&mut self, obs: &Observation<'_>) {
        for m in obs.vision {
            // Values are finite here; what the tracker rejects (outliers, too old) is its
            // own business and shows in its counts.
            let _ = self.tracker.update(m.t_s, &m.object_in_base_m);
        }
        if let Some(human) = obs.human {
            self.maps.refresh(human);
            // Every newer capture reaches the monitor (the separation ages from its capture
            // time); the cost maps keep their own refresh rate.
            if self.person.is_none_or(|p| human.t_s > p.t_s) {
                self.observe_person(human);
            }
        }
    }
}

impl Controller {
    /// A newer person observation: into the clearance monitor, and differenced with the one
    /// before (at least `speed_min_interval_s` older) for each capsule's speed: the larger
    /// displacement of its two ends over the interval (a bound of the speed of every point of
    /// the capsule while it moves rigidly).
    fn observe_person(&mut self, human: &Human) {
        let n = human.body().len();
        let min_interval_s = self.config.separation.speed_min_interval_s;
        match self.person_before {
            Some((t_before, ref before, n_before)) if human.t_s - t_before >= min_interval_s => {
                let dt = human.t_s - t_before;
                for (i, was) in before.iter().enumerate() {
                    let (speed, velocity) = if i < n && n == n_before {
                        let c = &human.capsules[i];
                        let da = c.a_in_base_m - was.a_in_base_m;
                        let db = c.b_in_base_m - was.b_in_base_m;
                        let d = if da.norm() >= db.norm() { da } else { db };
                        (d.norm() / dt, d / dt)
                    } else {
                        (0.0, Vec3::zeros())
                    };
                    self.person_speed_m_s[i] = speed;
                    self.person_velocity_m_s[i] = velocity;
                }
                self.person_before = Some((human.t_s, human.capsules, n));
            }
            Some(_) => {}
            None => self.person_before = Some((human.t_s, human.capsules, n)),
        }
        self.person = Some(*human);
        self.monitor.set_human(human);
    }
}
