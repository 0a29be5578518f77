//! The closed loop, one fixed IMU step at a time (DESIGN.md §4):
//!
//! truth dynamics (flight: aircraft + environment, RK4) → ideal IMU (Δθ, Δv of
//! the same integration) → thermal stage (IMU temperature, its sensor reading,
//! temperature-dependent errors) → IMU error model → compensation (sees only
//! the sensor reading) → SINS → autopilot (fed by the SINS or the truth) →
//! actuators → truth dynamics.
//!
//! Data flows one way: each stage reads what the previous produced this step;
//! nothing reaches back. The recorder takes a row every `output_every` steps;
//! sensor-error channels are the mean over that output interval (what the SINS
//! integrated), the rest are samples.

use super::output::{RunOutput, RunStatus};
use super::scenario::{NavSource, Scenario};
use crate::attitude::{c_nb_from_euler, euler_from_c_nb, Euler, V3};
use crate::control::NavInput;
use crate::earth::Earth;
use crate::error::Result;
use crate::flight::{Flight, FlightStatus};
use crate::imu::{Imu, SensorPerturbation};
use crate::ins::replay::runaway;
use crate::ins::{nav_error, Algorithm, Ins, NavState, VerticalChannel, VerticalRef};
use crate::thermal::{Compensator, ThermalStage};

/// Recorded channels, in row order (names of DESIGN.md §8 plus controls,
/// autopilot commands and the temperature-induced error components).
pub const CHANNELS: &[&str] = &[
    "true_lat_deg",
    "true_lon_deg",
    "true_alt_m",
    "true_v_east_m_s",
    "true_v_north_m_s",
    "true_v_up_m_s",
    "true_heading_deg",
    "true_pitch_deg",
    "true_roll_deg",
    "airspeed_m_s",
    "ins_lat_deg",
    "ins_lon_deg",
    "ins_alt_m",
    "ins_v_east_m_s",
    "ins_v_north_m_s",
    "ins_v_up_m_s",
    "ins_heading_deg",
    "ins_pitch_deg",
    "ins_roll_deg",
    "err_east_m",
    "err_north_m",
    "err_up_m",
    "err_v_east_m_s",
    "err_v_north_m_s",
    "err_v_up_m_s",
    "err_heading_deg",
    "err_pitch_deg",
    "err_roll_deg",
    "accel_err_x_m_s2",
    "accel_err_y_m_s2",
    "accel_err_z_m_s2",
    "gyro_err_x_rad_s",
    "gyro_err_y_rad_s",
    "gyro_err_z_rad_s",
    "accel_temp_err_x_m_s2",
    "accel_temp_err_y_m_s2",
    "accel_temp_err_z_m_s2",
    "gyro_temp_err_x_rad_s",
    "gyro_temp_err_y_rad_s",
    "gyro_temp_err_z_rad_s",
    "imu_temp_c",
    "imu_temp_meas_c",
    "wind_east_m_s",
    "wind_north_m_s",
    "wind_up_m_s",
    "elevator_deg",
    "aileron_deg",
    "rudder_deg",
    "throttle",
    "cmd_course_deg",
    "cmd_alt_m",
    "cmd_airspeed_m_s",
    "airspeed_meas_m_s",
];

/// Sums over one output interval of the sensor-error channels.
#[derive(Clone, Copy, Default)]
struct ErrorSums {
    n: u32,
    accel: V3,
    gyro: V3,
    accel_t: V3,
    gyro_t: V3,
}

/// The closed loop of one run.
pub struct Sim {
    earth: Earth,
    flight: Flight,
    imu: Imu,
    thermal: ThermalStage,
    comp: Compensator,
    ins: Ins,
    source: NavSource,
    dt: f64,
    steps: usize,
    every: usize,
    // Per-run sensor statistics (records of ≥ 2 s): rows per second.
    with_stats: bool,
    per_s: usize,
    // For the seed algorithm (sampled rates): the previous measured rates.
    prev_rates: (V3, V3),
    last_thermal: (f64, f64),
    sums: ErrorSums,
}

/// Run `run` of a scenario: its dispersions drawn, the run index set.
fn with_run(sc: &Scenario, run: u64) -> Result<Scenario> {
    let mut s = sc.for_run(run)?;
    s.flight.run = run;
    Ok(s)
}

impl Sim {
    /// Build run `run` of `scenario` (random streams keyed by (seed, run, name)).
    pub fn new(scenario: &Scenario, run: u64) -> Result<Self> {
        let sc = with_run(scenario, run)?;
        let flight = Flight::new(&sc.flight).map_err(|e| e.under("flight"))?;
        let earth = flight.earth;
        let dt = sc.flight.dt_s;
        let imu = Imu::new(&sc.imu, sc.rates.imu_hz, sc.seed, run)?;
        let truth = flight.truth_nav().nav;
        let thermal = ThermalStage::new(&sc.thermal, dt, truth.alt_m, sc.seed, run)?;
        let comp = sc.compensation.build(&sc.thermal, sc.seed, run)?;
        let init = perturbed_init(&earth, &truth, &sc);
        let ins = Ins::new(earth, init, sc.ins.algorithm, sc.ins.vertical);
        let t0 = flight.truth();
        Ok(Self {
            earth,
            flight,
            imu,
            thermal,
            comp,
            ins,
            source: sc.navigation.source,
            dt,
            steps: sc.steps(),
            every: sc.output_every(),
            with_stats: sc.duration_s >= 2.0,
            per_s: sc.rates.output_hz.round().max(1.0) as usize,
            prev_rates: (t0.omega_ib_b, t0.f_b),
            last_thermal: (f64::NAN, f64::NAN),
            sums: ErrorSums::default(),
        })
    }

    /// Run to the end (or to the first failure) and return the record.
    pub fn run(mut self) -> RunOutput {
        let mut out = RunOutput::new(CHANNELS.to_vec(), self.steps / self.every + 2);
        let mut row = vec![0.0; CHANNELS.len()];
        // The thermal stage's state at t = 0 for the first row.
        self.last_thermal = (self.thermal.model.temp_c(), self.thermal.sensor.reading_c());
        self.record(&mut row, &mut out);
        let mut nav_in = self.flight.truth_nav();
        for k in 1..=self.steps {
            // 1. Truth dynamics over (t_{k−1}, t_k], the autopilot fed by the
            //    navigation input formed at t_{k−1}.
            let status = self.flight.step_with_nav(&nav_in);
            if !status.is_ok() {
                out.status = Some(flight_status(&status));
                self.record(&mut row, &mut out);
                return out;
            }
            // 2. Ideal IMU: the increments of the same RK4 integration.
            let (dth_true, dv_true) = self.flight.aircraft.increments();
            // 3. Thermal stage at the truth's height.
            let th = self.thermal.step(self.flight.aircraft.state.alt_m);
            self.last_thermal = (th.temp_c, th.temp_meas_c);
            // 4.–5. Sensor errors, compensation, SINS.
            let w_meas =
                self.sense_and_navigate(&dth_true, &dv_true, &th.perturbation, th.temp_meas_c);
            if let Some(reason) = runaway(self.ins.state()) {
                out.status = Some(RunStatus::Diverged {
                    t_s: k as f64 * self.dt,
                    reason: format!("SINS: {reason}"),
                });
                return out;
            }
            if k == 1 {
                // Row 0 (t = 0) has no sensor interval behind it: it takes the
                // errors of the first interval (a backward hold), so every row
                // is finite.
                self.backfill_first_row(&mut out);
            }
            // 6. What the autopilot reads next step.
            nav_in = match self.source {
                NavSource::Truth => self.flight.truth_nav(),
                NavSource::Sins => NavInput {
                    nav: *self.ins.state(),
                    omega_b: w_meas,
                    airspeed_m_s: self.flight.airspeed_measured_m_s(),
                },
            };
            if k % self.every == 0 {
                self.record(&mut row, &mut out);
            }
            if k % crate::interrupt::CHECK_EVERY == 0 && crate::interrupt::requested() {
                out.status = Some(RunStatus::Interrupted {
                    t_s: k as f64 * self.dt,
                });
                return out;
            }
        }
        out.status = Some(RunStatus::Ok);
        if self.with_stats {
            super::stats::append(&mut out, self.per_s);
        }
        out
    }

    /// IMU errors, compensation and the SINS step; returns the compensated
    /// gyro rate (rad/s) the autopilot may read.
    #[inline]
    fn sense_and_navigate(
        &mut self,
        dth: &V3,
        dv: &V3,
        pert: &SensorPerturbation,
        t_meas: f64,
    ) -> V3 {
        let dt = self.dt;
        let (w_true, f_true) = (dth / dt, dv / dt);
        let (w, f) = match self.ins.algorithm {
            Algorithm::Increments => {
                let o = self.imu.step_increments(dth, dv, pert);
                let (mut a, mut b) = (o.gyro, o.accel);
                self.comp.apply_increments(t_meas, dt, &mut a, &mut b);
                if self.ins.vertical == VerticalChannel::Fixed {
                    self.ins.set_vertical_ref(self.vertical_ref());
                }
                self.ins.step_increments(&a, &b, dt);
                (a / dt, b / dt)
            }
            Algorithm::Seed => {
                let o = self.imu.step_rates(&w_true, &f_true, pert);
                let (mut a, mut b) = (o.gyro, o.accel);
                self.comp.apply_rates(t_meas, &mut a, &mut b);
                if self.ins.vertical == VerticalChannel::Fixed {
                    self.ins.set_vertical_ref(self.vertical_ref());
                }
                let (w0, f0) = self.prev_rates;
                self.ins.step_rates(&w0, &f0, &a, &b, dt);
                self.prev_rates = (a, b);
                (a, b)
            }
        };
        // Error channels: what reaches the SINS minus the ideal input, and the
        // temperature-induced part of it (after compensation when it is on).
        let (gt, at) = self.comp.thermal_residual(t_meas, &w_true, &f_true, pert);
        let s = &mut self.sums;
        s.n += 1;
        s.gyro += w - w_true;
        s.accel += f - f_true;
        s.gyro_t += gt;
        s.accel_t += at;
        w
    }

    fn backfill_first_row(&self, out: &mut RunOutput) {
        let s = &self.sums;
        let n = f64::from(s.n.max(1));
        let vals = [s.accel / n, s.gyro / n, s.accel_t / n, s.gyro_t / n];
        let first = CHANNELS
            .iter()
            .position(|c| *c == "accel_err_x_m_s2")
            .expect("channel");
        for (i, v) in vals.iter().enumerate() {
            for j in 0..3 {
                out.data[first + 3 * i + j][0] = v[j];
            }
        }
    }

    /// The `fixed` vertical channel follows the true height (a perfect
    /// barometric altitude).
    fn vertical_ref(&self) -> VerticalRef {
        let s = &self.flight.aircraft.state;
        VerticalRef {
            alt_m: s.alt_m,
            v_up_m_s: s.v_n.z,
        }
    }

    fn record(&mut self, row: &mut [f64], out: &mut RunOutput) {
        let t = self.flight.truth();
        let truth = t.nav();
        let ins = *self.ins.state();
        let et = euler_from_c_nb(&truth.c_nb);
        let ei = euler_from_c_nb(&ins.c_nb);
        let er = nav_error(&self.earth, &ins, &truth).row_deg();
        let s = self.sums;
        let n = f64::from(s.n.max(1));
        let nan3 = V3::repeat(f64::NAN);
        let (acc, gyr, acc_t, gyr_t) = if s.n == 0 {
            (nan3, nan3, nan3, nan3)
        } else {
            (s.accel / n, s.gyro / n, s.accel_t / n, s.gyro_t / n)
        };
        self.sums = ErrorSums::default();
        let c = self.flight.controls();
        let cmd = self.flight.last_command;
        let vals = [
            truth.lat.to_degrees(),
            wrap180(truth.lon.to_degrees()),
            truth.alt_m,
            truth.v_n.x,
            truth.v_n.y,
            truth.v_n.z,
            et.heading.to_degrees(),
            et.pitch.to_degrees(),
            wrap180(et.roll.to_degrees()),
            t.airspeed_m_s,
            ins.lat.to_degrees(),
            wrap180(ins.lon.to_degrees()),
            ins.alt_m,
            ins.v_n.x,
            ins.v_n.y,
            ins.v_n.z,
            ei.heading.to_degrees(),
            ei.pitch.to_degrees(),
            wrap180(ei.roll.to_degrees()),
            er[0],
            er[1],
            er[2],
            er[3],
            er[4],
            er[5],
            er[6],
            er[7],
            er[8],
            acc.x,
            acc.y,
            acc.z,
            gyr.x,
            gyr.y,
            gyr.z,
            acc_t.x,
            acc_t.y,
            acc_t.z,
            gyr_t.x,
            gyr_t.y,
            gyr_t.z,
            self.last_thermal.0,
            self.last_thermal.1,
            t.wind_n.x,
            t.wind_n.y,
            t.wind_n.z,
            c.elevator.to_degrees(),
            c.aileron.to_degrees(),
            c.rudder.to_degrees(),
            c.throttle,
            cmd.course.to_degrees().rem_euclid(360.0),
            cmd.altitude_m,
            cmd.airspeed_m_s,
            self.flight.airspeed_measured_m_s(),
        ];
        row.copy_from_slice(&vals);
        out.push(t.t_s, row);
    }
}

#[inline]
fn wrap180(x: f64) -> f64 {
    180.0 - (180.0 - x).rem_euclid(360.0)
}

fn flight_status(s: &FlightStatus) -> RunStatus {
    match *s {
        FlightStatus::Diverged { t_s } => RunStatus::Diverged {
            t_s,
            reason: "flight dynamics left their domain".into(),
        },
        other => RunStatus::FlightEnded {
            kind: other.name().to_string(),
            t_s: other.t_s().unwrap_or(f64::NAN),
        },
    }
}

/// The SINS's initial state: the truth plus the scenario's initial errors.
fn perturbed_init(earth: &Earth, truth: &NavState, sc: &Scenario) -> NavState {
    let p = sc.ins.init_position_error_m;
    let v = sc.ins.init_velocity_error_m_s;
    let a = sc.ins.init_attitude_error_deg;
    let (rho1, rho2) = earth.radii(truth.lat);
    let e0 = euler_from_c_nb(&truth.c_nb);
    let e = Euler::new(
        e0.heading + a[0].to_radians(),
        e0.pitch + a[1].to_radians(),
        e0.roll + a[2].to_radians(),
    );
    NavState {
        lat: truth.lat + p[1] / (rho1 + truth.alt_m),
        lon: truth.lon + p[0] / ((rho2 + truth.alt_m) * truth.lat.cos()),
        alt_m: truth.alt_m + p[2],
        v_n: truth.v_n + V3::from(v),
        c_nb: c_nb_from_euler(&e),
    }
}

/// Build and run run `run` of a scenario.
pub fn run(scenario: &Scenario, run: u64) -> Result<RunOutput> {
    Ok(Sim::new(scenario, run)?.run())
}
