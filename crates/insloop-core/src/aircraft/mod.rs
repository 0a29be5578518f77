//! The aircraft: airframe parameters (TOML), aerodynamics, propulsion, actuators,
//! 6-DOF rigid body on the rotating ellipsoid, trim.
//!
//! [`Aircraft`] owns the truth state and steps it with RK4 at the IMU step; each
//! step yields the IMU increments from the same integration, and [`Aircraft::sample`]
//! gives the full [`TruthSample`] (rates and specific force at the step's end time).

pub mod actuators;
pub mod aerodynamics;
pub mod airframe;
pub mod propulsion;
pub mod rigid_body;
pub mod trim;

pub use actuators::{Actuator, Actuators};
pub use aerodynamics::{AirData, Controls};
pub use airframe::Airframe;
pub use rigid_body::{Aux, RigidBody, RigidBodyState, StageAnchors, StepInput};
pub use trim::{trim, Trim, TrimCondition};

use crate::attitude::{M3, V3};
use crate::earth::Earth;
use crate::nav::NavState;

/// Everything the truth provides after a step (at the step's end time `t_s`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthSample {
    pub t_s: f64,
    pub lat: f64,
    pub lon: f64,
    pub alt_m: f64,
    pub v_n: V3,
    pub c_nb: M3,
    /// Inertial body rate (what an ideal gyro reads), rad/s.
    pub omega_ib_b: V3,
    /// Specific force at the IMU (what an ideal accelerometer reads), m/s².
    pub f_b: V3,
    /// ∫ω_ib^b dt over the step just ended, rad.
    pub dtheta_b: V3,
    /// ∫f_b dt over the step just ended, m/s.
    pub dv_b: V3,
    /// dv_n/dt, m/s².
    pub a_n: V3,
    pub omega_nb_b: V3,
    pub airspeed_m_s: f64,
    pub alpha: f64,
    pub beta: f64,
    /// Wind used in the step (ENU), m/s.
    pub wind_n: V3,
    pub controls: Controls,
}

impl TruthSample {
    pub fn nav(&self) -> NavState {
        NavState {
            lat: self.lat,
            lon: self.lon,
            alt_m: self.alt_m,
            v_n: self.v_n,
            c_nb: self.c_nb,
        }
    }
}

/// The truth aircraft: rigid body + its state + the last step's increments.
#[derive(Clone, Debug)]
pub struct Aircraft {
    pub body: RigidBody,
    pub state: RigidBodyState,
    pub t_s: f64,
    pub substeps: u32,
    last_input: StepInput,
    dtheta_b: V3,
    dv_b: V3,
    /// The transcendentals' anchors, carried from step to step.
    anchors: StageAnchors,
}

impl Aircraft {
    pub fn new(
        airframe: Airframe,
        earth: Earth,
        lever_arm_b: V3,
        state: RigidBodyState,
        input: StepInput,
        substeps: u32,
    ) -> Self {
        Self {
            body: RigidBody::new(airframe, earth, lever_arm_b),
            state,
            t_s: 0.0,
            substeps: substeps.max(1),
            last_input: input,
            dtheta_b: V3::zeros(),
            dv_b: V3::zeros(),
            anchors: StageAnchors::default(),
        }
    }

    /// Advance by `dt` with inputs held.
    #[inline]
    pub fn step(&mut self, input: &StepInput, dt: f64) {
        let (s, dth, dv) =
            self.body
                .step_anchored(&self.state, input, dt, self.substeps, &mut self.anchors);
        self.state = s;
        self.dtheta_b = dth;
        self.dv_b = dv;
        self.last_input = *input;
        self.t_s += dt;
    }

    /// Derivative quantities at the current state with the last step's inputs.
    pub fn aux(&self) -> Aux {
        self.body.derivative(&self.state, &self.last_input).3
    }

    /// Airspeed, α, β at the current state against the last step's wind (cheap).
    #[inline]
    pub fn air_data(&self) -> AirData {
        let c_bn = self.state.c_nb().transpose();
        AirData::from_body(&(c_bn * (self.state.v_n - self.last_input.wind_n)))
    }

    /// Δθ = ∫ω_ib^b dt and Δv = ∫f_b dt over the last step, without the
    /// extra derivative evaluation of [`Aircraft::sample`].
    #[inline]
    pub fn increments(&self) -> (V3, V3) {
        (self.dtheta_b, self.dv_b)
    }

    pub fn last_input(&self) -> &StepInput {
        &self.last_input
    }

    /// The full truth at the current time.
    pub fn sample(&self) -> TruthSample {
        let a = self.aux();
        let s = &self.state;
        TruthSample {
            t_s: self.t_s,
            lat: s.lat,
            lon: s.lon,
            alt_m: s.alt_m,
            v_n: s.v_n,
            c_nb: s.c_nb(),
            omega_ib_b: s.omega_ib_b,
            f_b: a.f_imu_b,
            dtheta_b: self.dtheta_b,
            dv_b: self.dv_b,
            a_n: a.a_n,
            omega_nb_b: a.omega_nb_b,
            airspeed_m_s: a.air.va,
            alpha: a.air.alpha,
            beta: a.air.beta,
            wind_n: self.last_input.wind_n,
            controls: self.last_input.controls,
        }
    }
}
