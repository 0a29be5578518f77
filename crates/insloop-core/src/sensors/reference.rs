//! A perfect height reference: the true height above the ellipsoid and the
//! true climb rate, every step. It stands for an ideal barometric altimeter
//! (the thesis holds the SINS's vertical channel to the barometric height) and
//! is what the `fixed` vertical channel follows in the closed loop.

use super::{HeightMeasurement, SensorTruth};

#[derive(Clone, Copy, Debug, Default)]
pub struct HeightReference;

impl HeightReference {
    #[inline]
    pub fn step(&mut self, truth: &SensorTruth) -> HeightMeasurement {
        HeightMeasurement {
            alt_m: truth.nav.alt_m,
            v_up_m_s: truth.nav.v_n.z,
        }
    }
}
