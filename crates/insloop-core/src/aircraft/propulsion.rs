//! Motor and propeller: a DC motor (speed constant K_V, resistance R, no-load
//! current i0) driving a propeller with fitted C_T(J), C_Q(J).
//!
//! Reference: Beard & McLain, "Small Unmanned Aircraft", supplement to ch. 4
//! (McLain, "Propeller thrust and torque"), eqs. 4.19–4.21 of the 2nd-ed. draft:
//! the steady motor speed Ω solves a Ω² + b Ω + c = 0 with
//! a = ρD⁵C_Q0/(2π)², b = ρD⁴C_Q1 Va/(2π) + K_Q²/R,
//! c = ρD³C_Q2 Va² − K_Q V_in/R + K_Q i0, V_in = V_max δ_t;
//! J = 2π Va/(Ω D), T = ρ (Ω/2π)² D⁴ C_T(J), Q = ρ (Ω/2π)² D⁵ C_Q(J).
//! The motor is taken to be at its steady speed (its time constant is far below
//! the 10 ms step); the reaction torque −Q acts about body x.

use super::airframe::Propulsion;

/// Precomputed motor/propeller constants: the quadratic's coefficients per
/// unit density (and airspeed), so a step evaluates it with multiplications
/// and one square root; the divisions by 2π, (2π)² and R are done here once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Propeller {
    /// D⁵C_Q0/(2π)²: a = ρ·a_rho.
    a_rho: f64,
    /// D⁴C_Q1/(2π): b = ρ·b_rho·Va + b0.
    b_rho: f64,
    /// K_Q²/R.
    b0: f64,
    /// D³C_Q2: c = ρ·c_rho·Va² − c_v·V_in + c0.
    c_rho: f64,
    /// K_Q/R.
    c_v: f64,
    /// K_Q i0.
    c0: f64,
    v_max: f64,
    /// 2π/D: J = j_va·Va/Ω.
    j_va: f64,
    /// D⁴/(2π)² and D⁵/(2π)²: T = ρΩ²·t_k·C_T, Q = ρΩ²·q_k·C_Q.
    t_k: f64,
    q_k: f64,
    c_q: [f64; 3],
    c_t: [f64; 3],
}

/// Thrust, torque and motor speed at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropOutput {
    pub thrust_n: f64,
    pub torque_n_m: f64,
    pub omega_rad_s: f64,
}

impl Propeller {
    pub fn new(p: &Propulsion) -> Self {
        use std::f64::consts::PI;
        // K_Q = 60/(2π K_V) with K_V in RPM/V.
        let kq = 60.0 / (2.0 * PI * p.motor_kv_rpm_per_v);
        let d = p.prop_diameter_m;
        let four_pi2 = 4.0 * PI * PI;
        Self {
            a_rho: d.powi(5) * p.c_q0 / four_pi2,
            b_rho: d.powi(4) * p.c_q1 / (2.0 * PI),
            b0: kq * kq / p.motor_resistance_ohm,
            c_rho: d.powi(3) * p.c_q2,
            c_v: kq / p.motor_resistance_ohm,
            c0: kq * p.no_load_current_a,
            v_max: p.max_voltage_v,
            j_va: 2.0 * PI / d,
            t_k: d.powi(4) / four_pi2,
            q_k: d.powi(5) / four_pi2,
            c_q: [p.c_q0, p.c_q1, p.c_q2],
            c_t: [p.c_t0, p.c_t1, p.c_t2],
        }
    }

    /// Steady thrust and torque at density `rho`, airspeed `va`, throttle δ_t ∈ [0, 1].
    #[inline]
    pub fn eval(&self, rho: f64, va: f64, throttle: f64) -> PropOutput {
        let v_in = self.v_max * throttle;
        let a = rho * self.a_rho;
        let b = rho * self.b_rho * va + self.b0;
        let c = rho * self.c_rho * va * va - self.c_v * v_in + self.c0;
        let disc = (b * b - 4.0 * a * c).max(0.0);
        let omega = ((-b + disc.sqrt()) / (2.0 * a)).max(0.0);
        if omega <= 1e-9 {
            return PropOutput {
                thrust_n: 0.0,
                torque_n_m: 0.0,
                omega_rad_s: 0.0,
            };
        }
        let j = self.j_va * va / omega;
        let ct = self.c_t[0] + j * (self.c_t[1] + j * self.c_t[2]);
        let cq = self.c_q[0] + j * (self.c_q[1] + j * self.c_q[2]);
        let rw2 = rho * omega * omega;
        PropOutput {
            thrust_n: rw2 * self.t_k * ct,
            torque_n_m: rw2 * self.q_k * cq,
            omega_rad_s: omega,
        }
    }
}
