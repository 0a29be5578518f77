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
        self.eval_held(&self.held(rho, throttle), va)
    }

    /// The quadratic's terms at density `rho` and throttle δ_t that do not
    /// depend on the airspeed (fixed over one step of the flight).
    #[inline]
    pub fn held(&self, rho: f64, throttle: f64) -> PropHeld {
        let a = rho * self.a_rho;
        // T = ρ t_k (c0 Ω² + c1 Ω JΩ + c2 (JΩ)²) with JΩ = j_va Va: the
        // factors ρ t_k, j_va, j_va² taken into the coefficients once a step.
        let (t, q) = (rho * self.t_k, rho * self.q_k);
        let j = self.j_va;
        PropHeld {
            four_a: 4.0 * a,
            inv_2a: 1.0 / (2.0 * a),
            b_va: rho * self.b_rho,
            c_va2: rho * self.c_rho,
            c_u: self.c0 - self.c_v * (self.v_max * throttle),
            thrust: [
                t * self.c_t[0],
                t * self.c_t[1] * j,
                t * self.c_t[2] * (j * j),
            ],
            torque: [
                q * self.c_q[0],
                q * self.c_q[1] * j,
                q * self.c_q[2] * (j * j),
            ],
        }
    }

    /// [`Propeller::eval`] from the held terms at airspeed `va`.
    #[inline(always)]
    pub fn eval_held(&self, h: &PropHeld, va: f64) -> PropOutput {
        let b = h.b_va * va + self.b0;
        let c = h.c_va2 * va * va + h.c_u;
        let disc = (b * b - h.four_a * c).max(0.0);
        let omega = ((disc.sqrt() - b) * h.inv_2a).max(0.0);
        if omega <= 1e-9 {
            return PropOutput {
                thrust_n: 0.0,
                torque_n_m: 0.0,
                omega_rad_s: 0.0,
            };
        }
        // With J = j_va Va/Ω: ρΩ²(c0 + c1 J + c2 J²) = ρ(c0 Ω² + c1 ΩJΩ + c2 (JΩ)²),
        // JΩ = j_va Va — no division by Ω; the constant factors are in `h`.
        let va2 = va * va;
        let (t, q) = (&h.thrust, &h.torque);
        PropOutput {
            thrust_n: omega * (t[0] * omega + t[1] * va) + t[2] * va2,
            torque_n_m: omega * (q[0] * omega + q[1] * va) + q[2] * va2,
            omega_rad_s: omega,
        }
    }
}

/// The propeller's terms at one density and throttle ([`Propeller::held`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropHeld {
    /// 4a, a = ρ D⁵C_Q0/(2π)².
    four_a: f64,
    /// 1/(2a).
    inv_2a: f64,
    /// ρ D⁴C_Q1/(2π): b = b_va·Va + K_Q²/R.
    b_va: f64,
    /// ρ D³C_Q2: c = c_va2·Va² + c_u.
    c_va2: f64,
    /// K_Q i0 − K_Q V_in/R.
    c_u: f64,
    /// T = Ω (T0 Ω + T1 Va) + T2 Va², T_i = ρ D⁴/(2π)² C_Ti j_va^i
    /// (j_va = 2π/D), and likewise Q with ρ D⁵/(2π)² C_Qi j_va^i.
    thrust: [f64; 3],
    torque: [f64; 3],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Airframe;

    /// B&M supplement eqs. 4.19–4.21 written out as printed: Ω from the
    /// quadratic by the textbook root, then J, C_T(J), C_Q(J).
    fn textbook(p: &Propulsion, rho: f64, va: f64, throttle: f64) -> (f64, f64, f64) {
        use std::f64::consts::PI;
        let kq = 60.0 / (2.0 * PI * p.motor_kv_rpm_per_v);
        let d = p.prop_diameter_m;
        let v_in = p.max_voltage_v * throttle;
        let a = rho * d.powi(5) * p.c_q0 / (2.0 * PI).powi(2);
        let b = rho * d.powi(4) * p.c_q1 * va / (2.0 * PI) + kq * kq / p.motor_resistance_ohm;
        let c = rho * d.powi(3) * p.c_q2 * va * va - kq * v_in / p.motor_resistance_ohm
            + kq * p.no_load_current_a;
        let omega = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        let j = 2.0 * PI * va / (omega * d);
        let ct = p.c_t0 + p.c_t1 * j + p.c_t2 * j * j;
        let cq = p.c_q0 + p.c_q1 * j + p.c_q2 * j * j;
        let n2 = (omega / (2.0 * PI)).powi(2);
        (rho * n2 * d.powi(4) * ct, rho * n2 * d.powi(5) * cq, omega)
    }

    #[test]
    fn held_terms_and_no_division_by_omega_give_the_textbook_values() {
        let p = Airframe::aerosonde().propulsion;
        let prop = Propeller::new(&p);
        let (mut worst, mut compared) = (0f64, 0);
        for rho in [0.9, 1.1, 1.225] {
            for throttle in [0.3, 0.5, 0.8, 1.0] {
                let held = prop.held(rho, throttle);
                for k in 0..=30 {
                    let va = 10.0 + f64::from(k);
                    let o = prop.eval_held(&held, va);
                    let (t, q, w) = textbook(&p, rho, va, throttle);
                    assert_eq!(o, prop.eval(rho, va, throttle));
                    if w <= 0.0 || t.abs() < 1.0 {
                        continue; // windmilling: compare only where the motor drives
                    }
                    compared += 1;
                    let rel = |x: f64, y: f64| ((x - y) / y).abs();
                    worst = worst
                        .max(rel(o.thrust_n, t))
                        .max(rel(o.torque_n_m, q))
                        .max(rel(o.omega_rad_s, w));
                }
            }
        }
        // Rounding only (the two forms differ in their order of operations).
        assert!(compared > 200 && worst < 1e-12, "{compared} {worst:e}");
    }
}
