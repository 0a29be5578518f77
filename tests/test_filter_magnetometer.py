"""Magnetometer heading aiding through the Python API: the key, its check
against a missing sensor, its schema entry and the ``nis_mag`` channel."""

from __future__ import annotations

import numpy as np
import pytest

import insloop
from insloop.commands.schema import scenario_schema

MAG_ON = {
    "duration_s": 30.0,
    "sensors": {"magnetometer": {"preset": "hmc5883l"}},
    "navigation": {"ekf": {"magnetometer": True}},
}


def test_mag_aiding_without_the_sensor_names_the_key():
    with pytest.raises(insloop.ConfigError, match=r"navigation\.ekf\.magnetometer"):
        insloop.load_scenario("gnss-outage", {"navigation": {"ekf": {"magnetometer": True}}})


def test_mag_aiding_records_its_nis_at_the_update_rate():
    res = insloop.run(insloop.load_scenario("gnss-outage", MAG_ON))
    nis = res.dataset["nis_mag"].values
    ok = np.isfinite(nis)
    # mag_update_hz = 1 (default) over 30 s: one update per second reaches
    # the 10-Hz record (the first at t = 0 is before row 1).
    assert 28 <= ok.sum() <= 31
    assert (nis[ok] >= 0).all()
    # Without the key the channel exists but holds no update.
    off = insloop.run(insloop.load_scenario("gnss-outage", {**MAG_ON, "navigation": {"ekf": {}}}))
    assert not np.isfinite(off.dataset["nis_mag"].values).any()


def test_schema_documents_the_mag_keys():
    props = scenario_schema()
    text = str(props)
    for key in ("mag_iron_sd_deg", "mag_update_hz"):
        assert key in text
    assert "dense_reference" not in text
