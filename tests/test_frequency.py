"""Frequency response of the linear channels (``hexmca bode``)."""
import math

import numpy as np
import pytest

from hexmca.cli import main
from hexmca.frequency import bode_table, linear_channels
from hexmca.parameters import ClassicalParams


def test_channel_asymptotes():
    """High-pass: 0 at DC, the scale factor at high frequency; the surge path's
    HP + LP sum tends to the scale factor at both ends (tilt at DC, surge above)."""
    p = ClassicalParams()
    ch = linear_channels(p)
    rows = {(r[0], r[1]): r for r in bode_table(p, omega=[1e-3, 1e3])}
    assert rows[("translational_highpass", 1e-3)][2] < 1e-6
    assert rows[("translational_highpass", 1e3)][2] == pytest.approx(0.2, rel=1e-3)
    assert rows[("rotational_highpass", 1e3)][2] == pytest.approx(0.5, rel=1e-3)
    assert rows[("surge_path", 1e-3)][2] == pytest.approx(0.2, rel=1e-3)
    assert rows[("surge_path", 1e3)][2] == pytest.approx(0.2, rel=1e-3)
    assert rows[("tilt_coordination", 1e-3)][2] == pytest.approx(0.2 / 9.80665, rel=1e-4)
    # first-order high-pass: 45 deg and 1/sqrt(2) of its gain at the cut-off
    r = bode_table(p, omega=[p.rotational_hp.omega_b])
    rot = next(x for x in r if x[0] == "rotational_highpass")
    assert rot[2] == pytest.approx(0.5 / math.sqrt(2), rel=1e-9) and rot[3] == pytest.approx(45.0, abs=1e-9)
    assert set(ch) == {"translational_highpass", "tilt_coordination", "rotational_highpass", "surge_path",
                       "pitch_path"}


def test_bode_command_writes_files(tmp_path):
    assert main(["bode", "--mca", "classical", "--out", str(tmp_path)]) == 0
    data = np.genfromtxt(tmp_path / "bode_classical.csv", delimiter=",", names=True, dtype=None,
                         encoding="utf-8")
    assert set(data.dtype.names) == {"channel", "omega_rad_s", "magnitude", "phase_deg"}
    assert (tmp_path / "bode_classical.png").stat().st_size > 1000
