"""Shared fixtures. Tests run against the installed insloop package."""

from __future__ import annotations

import pytest

import insloop

TURN = """
[start]
lat_deg = 55.0
lon_deg = 37.0
alt_m = 500.0
speed_m_s = 40.0
heading_deg = 10.0

[[segment]]
kind = "turn"
duration_s = 20.0
bank_deg = 20.0
climb_rate_m_s = 1.0

[[segment]]
kind = "straight"
duration_s = 10.0
climb_rate_m_s = 0.0
"""


@pytest.fixture(autouse=True)
def _close_figures():
    """Figures a test made and did not embed are closed after it (pyplot
    keeps every open figure alive)."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="session")
def turn_data():
    """30 s of a climbing turn at 100 Hz: truth and ideal IMU."""
    return insloop.generate_trajectory(TURN, rate_hz=100.0)
