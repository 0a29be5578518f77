//! Where the compensation table comes from — the simulated chamber run and
//! its fit, the true polynomials, or a table given directly — and the
//! scenario's `[compensation]` section that chooses.
//!
//! ```text
//! ChamberParams ─► chamber::run_chamber_with ─► ChamberData ─► fit::fit ─► CompensationTable ─► Compensator
//! ```

use super::chamber::{run_chamber_with, ChamberConfig, ChamberParams, ChamberSensor};
use super::compensation::{CompensationTable, Compensator};
use super::fit::{fit, CalibrationResult};
use super::{join, ThermalParams};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Run the chamber (white-noise sensor) and fit: the whole `insloop calibrate`.
pub fn calibrate(
    thermal: &ThermalParams,
    cfg: &ChamberParams,
    seed: u64,
    run: u64,
) -> Result<CalibrationResult> {
    calibrate_with(thermal, cfg, ChamberSensor::White, seed, run)
}

/// Run the chamber with the raw samples from `sensor` and fit.
pub fn calibrate_with(
    thermal: &ThermalParams,
    cfg: &ChamberParams,
    sensor: ChamberSensor<'_>,
    seed: u64,
    run: u64,
) -> Result<CalibrationResult> {
    let data = run_chamber_with(thermal, cfg, sensor, seed, run)?;
    fit(&data, thermal.t_ref_c, cfg.order, cfg.fits_gyro_scale())
}

/// Where the compensation table comes from.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum CompensationSource {
    /// Run the simulated thermal chamber on this IMU (the realistic case).
    #[default]
    Chamber,
    /// The true polynomials (a perfect calibration; the thesis's POST = 0).
    Truth,
    /// Coefficients entered directly under `table`.
    Table,
}

/// The scenario switch and the table's origin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CompensationConfig {
    /// The one switch of the thesis experiment: compensation on or off.
    pub enabled: bool,
    pub source: CompensationSource,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table: Option<CompensationTable>,
    pub chamber: ChamberConfig,
}

impl Default for CompensationConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            source: CompensationSource::Chamber,
            table: None,
            chamber: ChamberConfig::default(),
        }
    }
}

impl CompensationConfig {
    /// Check the section — its one check — into [`CompensationParams`];
    /// errors name the key under `prefix` (e.g. `compensation`).
    pub fn params(&self, prefix: &str) -> Result<CompensationParams> {
        let table = match (&self.source, &self.table) {
            (CompensationSource::Table, None) => {
                return Err(Error::config(
                    join(prefix, "table"),
                    "required when source = \"table\"",
                ))
            }
            (_, Some(t)) => {
                t.validate(&join(prefix, "table"))?;
                Some(t.clone())
            }
            (_, None) => None,
        };
        Ok(CompensationParams {
            enabled: self.enabled,
            source: self.source,
            table,
            chamber: self.chamber.params(&join(prefix, "chamber"))?,
        })
    }

    /// Check the section; errors name the key under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        self.params(prefix).map(|_| ())
    }

    /// Check the section and build its compensator ([`CompensationParams::build`]).
    pub fn build(&self, thermal: &ThermalParams, seed: u64, run: u64) -> Result<Compensator> {
        self.params("compensation")?.build(thermal, seed, run)
    }
}

/// A validated [`CompensationConfig`].
#[derive(Clone, Debug, PartialEq)]
pub struct CompensationParams {
    pub enabled: bool,
    pub source: CompensationSource,
    /// Present when `source` is `Table` (validated).
    pub table: Option<CompensationTable>,
    pub chamber: ChamberParams,
}

impl CompensationParams {
    /// The compensator for the IMU `thermal` (runs the chamber with the
    /// white-noise sensor if asked; chamber noise streams keyed by (seed, run)).
    pub fn build(&self, thermal: &ThermalParams, seed: u64, run: u64) -> Result<Compensator> {
        self.build_with(thermal, ChamberSensor::White, seed, run)
    }

    /// As [`CompensationParams::build`], the chamber's raw samples from
    /// `sensor` — `ChamberSensor::Imu(&imu_params)` calibrates the flight IMU
    /// model itself (another power-on of the same unit).
    pub fn build_with(
        &self,
        thermal: &ThermalParams,
        sensor: ChamberSensor<'_>,
        seed: u64,
        run: u64,
    ) -> Result<Compensator> {
        if !self.enabled {
            return Ok(Compensator::disabled());
        }
        let table = match self.source {
            CompensationSource::Truth => CompensationTable::from_truth(thermal),
            CompensationSource::Table => self.table.clone().ok_or_else(|| {
                Error::config("compensation.table", "required when source = \"table\"")
            })?,
            CompensationSource::Chamber => {
                calibrate_with(thermal, &self.chamber, sensor, seed, run)?.table
            }
        };
        Ok(Compensator::new(&table, true))
    }
}
