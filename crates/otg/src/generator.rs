//! The online front end: call [`Generator::update`] once per control cycle.
//!
//! It replans in the same call whenever the input differs from the one it last planned for,
//! advanced to the state it last commanded, and otherwise samples the stored trajectory one
//! cycle further: feeding the output back with [`Output::pass_to_input`] costs one sample per
//! cycle, and an input whose current state is left unchanged replans from it every cycle.
//! It never allocates.

use crate::calculator::plan;
use crate::input::{Input, MAX_DOFS};
use crate::trajectory::Trajectory;
use crate::validate::{InputError, ResultCode};
use lissom_math::Real;

/// What one [`Generator::update`] produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Position to command this cycle.
    pub new_position: [Real; MAX_DOFS],
    /// Velocity to command this cycle.
    pub new_velocity: [Real; MAX_DOFS],
    /// Acceleration to command this cycle.
    pub new_acceleration: [Real; MAX_DOFS],
    /// Jerk of the segment in force.
    pub new_jerk: [Real; MAX_DOFS],
    /// Time since the current trajectory was planned [s].
    pub time_s: Real,
    /// Whether this update planned a new trajectory.
    pub new_calculation: bool,
    /// The trajectory being followed.
    pub trajectory: Trajectory,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            new_position: [0.0; MAX_DOFS],
            new_velocity: [0.0; MAX_DOFS],
            new_acceleration: [0.0; MAX_DOFS],
            new_jerk: [0.0; MAX_DOFS],
            time_s: 0.0,
            new_calculation: false,
            trajectory: Trajectory::new(),
        }
    }
}

impl Output {
    /// Copy the new state into the input's current state, closing the loop for the next cycle.
    pub fn pass_to_input(&self, input: &mut Input) {
        let n = input.dofs.min(MAX_DOFS);
        input.current_position[..n].copy_from_slice(&self.new_position[..n]);
        input.current_velocity[..n].copy_from_slice(&self.new_velocity[..n]);
        input.current_acceleration[..n].copy_from_slice(&self.new_acceleration[..n]);
    }
}

/// Online trajectory generator for a fixed DoF count and cycle time.
#[derive(Clone, Debug)]
pub struct Generator {
    dofs: usize,
    cycle_s: Real,
    planned_for: Option<Input>,
}

impl Generator {
    /// A generator for `dofs` DoFs stepping `cycle_s` seconds per update.
    pub fn new(dofs: usize, cycle_s: Real) -> Result<Self, InputError> {
        if dofs == 0 || dofs > MAX_DOFS {
            return Err(InputError::DofCount { dofs });
        }
        if !(cycle_s.is_finite() && cycle_s > 0.0) {
            return Err(InputError::CycleTime { value: cycle_s });
        }
        Ok(Self { dofs, cycle_s, planned_for: None })
    }

    /// DoF count.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Cycle time [s].
    pub fn cycle_s(&self) -> Real {
        self.cycle_s
    }

    /// Forget the last plan: the next update replans even if the input is unchanged.
    pub fn reset(&mut self) {
        self.planned_for = None;
    }

    /// One control cycle. Replans when `input` changed since the last plan, then advances one
    /// cycle along the trajectory and writes the new state into `output`.
    pub fn update(&mut self, input: &Input, output: &mut Output) -> ResultCode {
        output.new_calculation = false;
        if input.dofs != self.dofs {
            self.planned_for = None;
            return ResultCode::InvalidInput;
        }
        if self.planned_for.as_ref() != Some(input) {
            let mut planned = *input;
            planned.cycle_s = self.cycle_s;
            match plan(&planned, &mut output.trajectory) {
                Ok(()) => {}
                // A position limit that cannot be avoided: follow the braking trajectory (the
                // code below keeps saying so until it is back inside).
                Err(e) if e.trajectory_usable() => {}
                Err(e) => {
                    self.planned_for = None;
                    return e.into();
                }
            }
            self.planned_for = Some(*input);
            output.time_s = 0.0;
            output.new_calculation = true;
        }
        output.time_s += self.cycle_s;
        let t = output.time_s;
        let traj = &output.trajectory;
        for i in 0..self.dofs {
            let (p, v, a, j) = traj.profiles[i].at(t);
            output.new_position[i] = p;
            output.new_velocity[i] = v;
            output.new_acceleration[i] = a;
            output.new_jerk[i] = j;
        }
        // Advance the stored input to the state just commanded, so that an input closed over
        // the output (`Output::pass_to_input`) compares equal next cycle and only samples,
        // while any other change (a new target, a measured state) replans.
        if let Some(planned) = &mut self.planned_for {
            let n = self.dofs;
            planned.current_position[..n].copy_from_slice(&output.new_position[..n]);
            planned.current_velocity[..n].copy_from_slice(&output.new_velocity[..n]);
            planned.current_acceleration[..n].copy_from_slice(&output.new_acceleration[..n]);
        }
        if traj.position_limit_recovery_s.is_some_and(|t_in| t < t_in) {
            ResultCode::PositionLimitUnavoidable
        } else if t >= traj.duration_s {
            ResultCode::Finished
        } else {
            ResultCode::Working
        }
    }
}
