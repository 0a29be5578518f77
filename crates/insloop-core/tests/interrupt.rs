//! Ctrl-C (through `insloop_core::interrupt`) ends a closed-loop run early
//! with `RunStatus::Interrupted`, keeping the rows recorded so far. Its own
//! test binary: the flag is process-wide.

use insloop_core::interrupt;
use insloop_core::sim::{run, RunStatus, Scenario};
use std::time::{Duration, Instant};

const SCENARIO: &str = r#"
schema_version = 1
name = "long"
duration_s = 36000.0
[rates]
imu_hz = 100.0
output_hz = 1.0
[flight.initial]
lat_deg = 55.75
lon_deg = 37.62
alt_m = 300.0
heading_deg = 0.0
airspeed_m_s = 25.0
[imu]
preset = "ideal"
[navigation]
source = "truth"
"#;

#[test]
fn a_requested_interrupt_stops_the_loop_promptly_keeping_the_record() {
    let sc = Scenario::from_toml(SCENARIO, "long.toml").unwrap();
    interrupt::clear();
    let t0 = Instant::now();
    let (out, stopped_after) = std::thread::scope(|s| {
        let h = s.spawn(|| run(&sc, 0).unwrap());
        std::thread::sleep(Duration::from_millis(300));
        let asked = Instant::now();
        interrupt::request();
        let out = h.join().unwrap();
        (out, asked.elapsed())
    });
    interrupt::clear();
    // 10 h of flight take minutes; the stop must come within 0.5 s of the request.
    assert!(t0.elapsed() < Duration::from_secs(30));
    assert!(
        stopped_after < Duration::from_millis(500),
        "{stopped_after:?}"
    );
    let t_stop = match out.status {
        Some(RunStatus::Interrupted { t_s }) => t_s,
        ref s => panic!("status {s:?}"),
    };
    assert!(t_stop > 0.0 && t_stop < 36000.0);
    assert!(!out.is_empty());
    let last = *out.t_s.last().unwrap();
    assert!(
        last <= t_stop && t_stop - last <= 1.0 + 1e-9,
        "{last} {t_stop}"
    );
    assert_eq!(
        RunStatus::Interrupted { t_s: 1.0 }.name(),
        "interrupted",
        "the status name is part of the result's attributes"
    );
}
