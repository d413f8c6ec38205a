//! Cost maps over the workspace computed from the human's pose (the paper's figures 3 and 5).
//!
//! Each map is a function from a point in the base frame to a cost in [0, 1] (0 is good):
//!
//! * **safety** (collision risk): `exp(-d^2 / (2 sigma^2))` with `d` the distance from the point
//!   to the nearest body capsule's surface, so the cost is 1 on the body and falls off over
//!   `safety_sigma_m`.
//! * **visibility**: `(1 - cos theta) / 2` with `theta` the angle between the gaze and the
//!   direction from the head to the point: 0 straight ahead, 1 behind the head.
//! * **reachability** (for the person's arm): 0 within `arm_comfort_fraction` of the arm
//!   length from the shoulder, rising smoothly to 1 at the full arm length and beyond.
//! * **comfort**: reachability plus a penalty for points above the head or below the waist
//!   (`1 - exp(-(dz / comfort_height_sigma_m)^2)` outside the band), clamped to 1.
//! * **combined**: the weighted mean of the four.
//!
//! The paper stores these maps as 3D grids. Here each map is a closed form over the stored
//! human model, which is exact and costs less than a grid lookup with interpolation:
//! [`CostMaps::refresh`] precomputes what does not depend on the query point (unit gaze,
//! capsule axes) whenever the person moved, at most every `refresh_period_s` (20 Hz in the
//! paper), and queries are a few dozen flops.

use lissom_math::Real;

use crate::config::ConfigError;
use crate::io::{BodyCapsule, Human, Vec3, MAX_BODY_CAPSULES};

/// Which cost a primitive monitors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostKind {
    /// Collision risk with the body.
    Safety,
    /// Visibility from the person's gaze.
    Visibility,
    /// Reachability for the person's arm.
    Reachability,
    /// Comfort of the exchange position.
    Comfort,
    /// The weighted combination.
    Combined,
}

/// Parameters of the cost maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostConfig {
    /// Fall-off distance of the safety cost [m].
    pub safety_sigma_m: Real,
    /// Length of the person's arm [m].
    pub arm_length_m: Real,
    /// Fraction of the arm length reachable at zero cost.
    pub arm_comfort_fraction: Real,
    /// Comfortable band of heights below the head [m]: from `head - comfort_band_m.1` to
    /// `head - comfort_band_m.0`.
    pub comfort_band_m: (Real, Real),
    /// Fall-off of the comfort cost outside the band [m].
    pub comfort_height_sigma_m: Real,
    /// Weights of safety, visibility, reachability, comfort in the combined cost.
    pub weights: [Real; 4],
    /// Shortest time between two refreshes [s] (0.05 s = 20 Hz).
    pub refresh_period_s: Real,
    /// Largest gaze angle at which the person counts as looking at a point [rad].
    pub looking_max_angle_rad: Real,
}

impl CostConfig {
    /// Values for an adult: arm 0.65 m, comfortable between 0.2 m and 0.9 m below the eyes,
    /// safety fall-off 0.15 m, looking within 35 degrees, refresh at 20 Hz.
    pub fn default_human() -> Self {
        Self {
            safety_sigma_m: 0.15,
            arm_length_m: 0.65,
            arm_comfort_fraction: 0.6,
            comfort_band_m: (0.2, 0.9),
            comfort_height_sigma_m: 0.2,
            weights: [0.4, 0.2, 0.2, 0.2],
            refresh_period_s: 0.05,
            looking_max_angle_rad: 35f64.to_radians(),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let positive = |field: &'static str, value: Real| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::NotPositive { field, value })
            }
        };
        positive("costs.safety_sigma_m", self.safety_sigma_m)?;
        positive("costs.arm_length_m", self.arm_length_m)?;
        positive("costs.comfort_height_sigma_m", self.comfort_height_sigma_m)?;
        positive("costs.looking_max_angle_rad", self.looking_max_angle_rad)?;
        if !(self.arm_comfort_fraction > 0.0 && self.arm_comfort_fraction < 1.0) {
            return Err(ConfigError::Range {
                field: "costs.arm_comfort_fraction",
                value: self.arm_comfort_fraction,
            });
        }
        if !(self.refresh_period_s >= 0.0) {
            return Err(ConfigError::Range { field: "costs.refresh_period_s", value: self.refresh_period_s });
        }
        let total: Real = self.weights.iter().sum();
        if !(self.weights.iter().all(|w| *w >= 0.0) && total > 0.0) {
            return Err(ConfigError::Range { field: "costs.weights", value: total });
        }
        Ok(())
    }
}

/// The four cost values and their combination at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Costs {
    /// Collision risk.
    pub safety: Real,
    /// Visibility.
    pub visibility: Real,
    /// Reachability.
    pub reachability: Real,
    /// Comfort.
    pub comfort: Real,
    /// Weighted combination.
    pub combined: Real,
}

impl Costs {
    /// The value of one kind.
    pub fn get(&self, kind: CostKind) -> Real {
        match kind {
            CostKind::Safety => self.safety,
            CostKind::Visibility => self.visibility,
            CostKind::Reachability => self.reachability,
            CostKind::Comfort => self.comfort,
            CostKind::Combined => self.combined,
        }
    }
}

/// Precomputed capsule: start, axis and squared length.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    a: Vec3,
    ab: Vec3,
    len2: Real,
    radius_m: Real,
}

/// The cost maps of the current human pose.
#[derive(Debug, Clone)]
pub struct CostMaps {
    config: CostConfig,
    present: bool,
    refreshed_at_s: Real,
    head: Vec3,
    gaze_unit: Vec3,
    shoulder: Vec3,
    segments: [Segment; MAX_BODY_CAPSULES],
    n_segments: usize,
    looking_flag: Option<bool>,
    n_refreshes: u64,
}

impl CostMaps {
    /// Maps with no person (every cost 0).
    pub fn new(config: CostConfig) -> Self {
        let zero = Segment { a: Vec3::zeros(), ab: Vec3::zeros(), len2: 0.0, radius_m: 0.0 };
        Self {
            config,
            present: false,
            refreshed_at_s: Real::NEG_INFINITY,
            head: Vec3::zeros(),
            gaze_unit: Vec3::x(),
            shoulder: Vec3::zeros(),
            segments: [zero; MAX_BODY_CAPSULES],
            n_segments: 0,
            looking_flag: None,
            n_refreshes: 0,
        }
    }

    /// Whether a person is known.
    pub fn present(&self) -> bool {
        self.present
    }

    /// How many times the maps were recomputed.
    pub fn n_refreshes(&self) -> u64 {
        self.n_refreshes
    }

    /// Recompute from `human` if it is the first pose or at least `refresh_period_s` newer
    /// than the last one used. Returns whether it recomputed. The `looking` flag is always
    /// taken, because it is an event and must not wait for the next refresh.
    pub fn refresh(&mut self, human: &Human) -> bool {
        self.looking_flag = human.looking;
        if self.present && human.t_s - self.refreshed_at_s < self.config.refresh_period_s {
            return false;
        }
        self.present = true;
        self.refreshed_at_s = human.t_s;
        self.head = human.head_in_base_m;
        let n = human.gaze_in_base.norm();
        self.gaze_unit = if n > 1e-9 { human.gaze_in_base / n } else { Vec3::x() };
        self.shoulder = human.shoulder_in_base_m;
        self.n_segments = 0;
        for c in human.body() {
            self.segments[self.n_segments] = segment(c);
            self.n_segments += 1;
        }
        self.n_refreshes += 1;
        true
    }

    /// Forget the person.
    pub fn clear(&mut self) {
        self.present = false;
        self.n_segments = 0;
        self.looking_flag = None;
    }

    /// Distance from `p` to the nearest body surface (negative inside) [m].
    pub fn body_distance_m(&self, p: &Vec3) -> Real {
        let mut d = Real::INFINITY;
        for s in &self.segments[..self.n_segments] {
            let t = if s.len2 > 0.0 { ((p - s.a).dot(&s.ab) / s.len2).clamp(0.0, 1.0) } else { 0.0 };
            d = d.min((p - (s.a + s.ab * t)).norm() - s.radius_m);
        }
        d
    }

    /// Angle between the gaze and the direction from the head to `p` [rad].
    pub fn gaze_angle_rad(&self, p: &Vec3) -> Real {
        let to = p - self.head;
        let n = to.norm();
        if n < 1e-9 {
            return 0.0;
        }
        (to.dot(&self.gaze_unit) / n).clamp(-1.0, 1.0).acos()
    }

    /// Whether the person attends to `p`: the `looking` flag when given, else the gaze angle.
    /// With no person, `true` (nobody to wait for).
    pub fn looking_at(&self, p: &Vec3) -> bool {
        if !self.present {
            return true;
        }
        match self.looking_flag {
            Some(flag) => flag,
            None => self.gaze_angle_rad(p) <= self.config.looking_max_angle_rad,
        }
    }

    /// All costs at `p`.
    pub fn at(&self, p: &Vec3) -> Costs {
        if !self.present {
            return Costs { safety: 0.0, visibility: 0.0, reachability: 0.0, comfort: 0.0, combined: 0.0 };
        }
        let c = &self.config;
        let d = self.body_distance_m(p).max(0.0);
        let safety = (-d * d / (2.0 * c.safety_sigma_m * c.safety_sigma_m)).exp();
        let to = p - self.head;
        let n = to.norm();
        let cos = if n > 1e-9 { to.dot(&self.gaze_unit) / n } else { 1.0 };
        let visibility = 0.5 * (1.0 - cos.clamp(-1.0, 1.0));
        let r = (p - self.shoulder).norm();
        let r0 = c.arm_comfort_fraction * c.arm_length_m;
        let x = ((r - r0) / (c.arm_length_m - r0)).clamp(0.0, 1.0);
        let reachability = x * x * (3.0 - 2.0 * x);
        let below_head = self.head.z - p.z;
        let (lo, hi) = c.comfort_band_m;
        let dz = if below_head < lo {
            lo - below_head
        } else if below_head > hi {
            below_head - hi
        } else {
            0.0
        };
        let height = 1.0 - (-(dz / c.comfort_height_sigma_m).powi(2)).exp();
        let comfort = (0.5 * reachability + height).min(1.0);
        let w = c.weights;
        let combined = (w[0] * safety + w[1] * visibility + w[2] * reachability + w[3] * comfort)
            / (w[0] + w[1] + w[2] + w[3]);
        Costs { safety, visibility, reachability, comfort, combined }
    }
}

fn segment(c: &BodyCapsule) -> Segment {
    let ab = c.b_in_base_m - c.a_in_base_m;
    Segment { a: c.a_in_base_m, ab, len2: ab.norm_squared(), radius_m: c.radius_m }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn person() -> Human {
        let mut h =
            Human::new(0.0, Vec3::new(1.2, 0.0, 1.6), Vec3::new(-1.0, 0.0, -0.3), Vec3::new(1.2, -0.2, 1.4));
        h.push_capsule(BodyCapsule {
            a_in_base_m: Vec3::new(1.2, 0.0, 0.9),
            b_in_base_m: Vec3::new(1.2, 0.0, 1.4),
            radius_m: 0.15,
        });
        h
    }

    #[test]
    fn each_map_orders_points_as_its_definition_says() {
        let mut maps = CostMaps::new(CostConfig::default_human());
        assert!(maps.refresh(&person()));
        // Safety: on the torso surface 1, far away near 0.
        let on_body = maps.at(&Vec3::new(1.05, 0.0, 1.1));
        assert!((on_body.safety - 1.0).abs() < 1e-12);
        assert!(maps.at(&Vec3::new(0.2, 0.0, 1.1)).safety < 1e-6);
        // Visibility: in front of the gaze below 0.05, behind the head above 0.9.
        assert!(maps.at(&Vec3::new(0.6, 0.0, 1.42)).visibility < 0.05);
        assert!(maps.at(&Vec3::new(1.8, 0.0, 1.8)).visibility > 0.9);
        // Reachability: 0 near the shoulder, 1 beyond the arm's length.
        assert_eq!(maps.at(&Vec3::new(0.9, -0.2, 1.4)).reachability, 0.0);
        assert_eq!(maps.at(&Vec3::new(0.4, -0.2, 1.4)).reachability, 1.0);
        // Comfort: inside the height band and reachable is better than above the head.
        assert!(maps.at(&Vec3::new(0.8, -0.2, 1.1)).comfort < maps.at(&Vec3::new(0.8, -0.2, 2.1)).comfort);
    }

    #[test]
    fn refresh_is_rate_limited_to_the_period() {
        let mut maps = CostMaps::new(CostConfig::default_human());
        let mut h = person();
        assert!(maps.refresh(&h));
        h.t_s = 0.02;
        assert!(!maps.refresh(&h), "20 ms after the last refresh is inside the 50 ms period");
        h.t_s = 0.05;
        assert!(maps.refresh(&h));
        assert_eq!(maps.n_refreshes(), 2);
    }

    #[test]
    fn looking_flag_overrides_gaze() {
        let mut maps = CostMaps::new(CostConfig::default_human());
        let mut h = person();
        maps.refresh(&h);
        let ahead = Vec3::new(0.6, 0.0, 1.42);
        let behind = Vec3::new(1.8, 0.0, 1.6);
        assert!(maps.looking_at(&ahead));
        assert!(!maps.looking_at(&behind));
        h.looking = Some(false);
        h.t_s = 0.01;
        maps.refresh(&h);
        assert!(!maps.looking_at(&ahead), "the flag applies even between refreshes");
    }
}
