"""Bad input raises ValueError naming the key or argument, with the CLI's message where the CLI
has one."""

import math

import numpy as np
import pytest

import skypol
from conftest import ROOT, cli


def test_scenario_error_is_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[site]\nlatitude_deg = 95.0\n")
    p = cli("check", bad, check=False)
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        skypol.Scenario.from_toml(str(bad))
    assert "site.latitude_deg" in str(e.value)
    assert p.stderr.strip() == f"error: {e.value}"
    with pytest.raises(ValueError, match="site.latitude_deg"):
        skypol.Scenario.from_toml("[site]\nlatitude_deg = 95.0\n")
    with pytest.raises(ValueError, match="sampling.rate_hz"):
        skypol.Scenario.from_toml("[sampling]\nrate_hz = -1.0\n")
    with pytest.raises(ValueError, match="cannot read"):
        skypol.Scenario.from_toml(str(tmp_path / "missing.toml"))
    with pytest.raises(ValueError, match="did you mean"):
        skypol.Scenario.from_toml("[site]\nlatitude_dg = 10.0\n")


def test_sky_errors():
    sky = skypol.Sky(skypol.Scenario.default())
    t = skypol.Scenario.default().start_unix_s
    with pytest.raises(ValueError, match=r"dirs_enu: shape \[2, 2\]"):
        sky.stokes(np.zeros((2, 2)), t)
    with pytest.raises(ValueError, match=r"dirs_enu\[1\] = \(1, 1, 0\): not a unit vector"):
        sky.stokes([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]], t)
    with pytest.raises(ValueError, match="t_unix_s"):
        sky.stokes([[0.0, 0.0, 1.0]], math.nan)
    with pytest.raises(ValueError, match="bands"):
        sky.stokes([[0.0, 0.0, 1.0]], t, bands="all")
    with pytest.raises(ValueError, match="basis"):
        sky.stokes([[0.0, 0.0, 1.0]], t, basis="solar")
    with pytest.raises(ValueError, match=r"size 8: must be in \[16, 8192\]"):
        sky.render(8)
    with pytest.raises(ValueError, match="aop_frame"):
        sky.render(16, aop_frame="x")
    with pytest.raises(ValueError, match=r"out: shape \[3, 4\]"):
        sky.stokes([[0.0, 0.0, 1.0]], t, out=np.zeros((3, 4)))
    # Lists and integer arrays are converted; the zenith of a lit sky has S0 > 0.
    assert sky.stokes([[0, 0, 1]], t)[0, 0] > 0


def test_hardware_errors(tmp_path):
    v = np.array([[0.1, 0.2, 0.3], [0.2, 0.1, 0.3]])
    with pytest.raises(ValueError, match="method: "):
        skypol.solve(v, method="nope")
    with pytest.raises(ValueError, match=r"volts\[0, 1\] = NaN"):
        skypol.solve(np.array([[0.1, np.nan, 0.2]]))
    with pytest.raises(ValueError, match="volts: shape"):
        skypol.solve(np.zeros(3))
    with pytest.raises(ValueError, match="units: got 2 values"):
        skypol.solve(v, units=[0, 90])
    with pytest.raises(ValueError, match="no-such-preset"):
        skypol.solve(v, units="no-such-preset")
    c2 = tmp_path / "c2.json"
    c2.write_text('{"installation_angles_deg": [[0,90],[60,150]], "biases_v": [0,0]}')
    with pytest.raises(ValueError, match="calib: calibration for 2 units"):
        skypol.solve(v, calib=c2)
    with pytest.raises(ValueError, match="missing.json"):
        skypol.solve(v, calib=tmp_path / "missing.json")
    with pytest.raises(ValueError, match="method: `x`"):
        skypol.calibrate(v, [0.0, 0.1], method="x")
    with pytest.raises(ValueError, match="rotation_rad: 1 values; need 2"):
        skypol.calibrate(v, [0.0])
    with pytest.raises(ValueError, match="tol"):
        skypol.calibrate(v, [0.0, 0.1], tol=-1.0)
    # All measurements at one angle: unidentifiable, bad input (the CLI's exit code 2).
    with pytest.raises(ValueError, match="distinct"):
        skypol.calibrate(np.tile(v[:1], (20, 1)), np.zeros(20))
    with pytest.raises(ValueError, match="the time"):
        skypol.heading(v, (28.2, 112.9))
    with pytest.raises(ValueError, match="site"):
        skypol.heading(v, (28.2,), start_utc="2014-06-21T02:00:00Z", t_s=[0.0, 1.0])
    with pytest.raises(ValueError, match="pitch_deg and roll_deg"):
        skypol.heading(v, (28.2, 112.9), start_utc="2014-06-21T02:00:00Z", t_s=[0.0, 1.0], pitch_deg=[0.0, 0.0])
    with pytest.raises(ValueError, match="start_utc"):
        skypol.heading(v, (28.2, 112.9), start_utc="yesterday", t_s=[0.0, 1.0])


def test_calibration_error_is_raised_for_divergence():
    # Unpolarized light (all voltages equal): the normal matrix is singular (exit code 3).
    rot = np.radians(np.repeat(np.arange(20) * 9.2072, 3))
    v = np.full((60, 3), 0.5)
    with pytest.raises(skypol.CalibrationError):
        skypol.calibrate(v, rot)


def test_example_script_runs(tmp_path):
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="Agg", SKYPOL_EXAMPLE_OUT=str(tmp_path))
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "notebook.py")], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert p.returncode == 0, p.stderr
    assert "heading error" in p.stdout


def test_stokes_names_the_first_bad_direction_of_many():
    """In parallel batches the first direction that is not a unit vector is named (two bad ones,
    in different batches)."""
    sky = skypol.Sky(skypol.Scenario.default())
    t = skypol.Scenario.default().start_unix_s
    dirs = np.tile([0.0, 0.6, 0.8], (20000, 1))
    dirs[17001] = (0.0, 0.0, 2.0)
    dirs[9000] = (0.0, 0.0, 0.5)
    with pytest.raises(ValueError, match=r"dirs_enu\[9000\] = \(0, 0, 0.5\): not a unit vector"):
        sky.stokes(dirs, t)


def test_calibrate_site_errors():
    v = np.ones((4, 3))
    rot = np.zeros(4)
    utc = ["2014-06-21T02:00:00Z"] * 4
    with pytest.raises(ValueError, match="need site="):
        skypol.calibrate(v, rot, utc=utc)
    with pytest.raises(ValueError, match="the time: give utc="):
        skypol.calibrate(v, rot, site=(28.2, 112.9))
    with pytest.raises(ValueError, match="not both"):
        skypol.calibrate(v, rot, site=(28.2, 112.9), utc=utc, start_utc=utc[0], t_s=np.arange(4.0))
    with pytest.raises(ValueError, match="site: need"):
        skypol.calibrate(v, rot, site=(28.2,), utc=utc)
    with pytest.raises(ValueError, match=r"site \[95.0, 112.9\]"):
        skypol.calibrate(v, rot, site=(95.0, 112.9), utc=utc)
    with pytest.raises(ValueError, match="start_utc needs t_s"):
        skypol.calibrate(v, rot, site=(28.2, 112.9), start_utc=utc[0])
    with pytest.raises(ValueError, match=r"utc\[1\]"):
        skypol.calibrate(v, rot, site=(28.2, 112.9), utc=[utc[0], "noon"] + utc[2:])
    with pytest.raises(ValueError, match="utc: 3 values; need 4"):
        skypol.calibrate(v, rot, site=(28.2, 112.9), utc=utc[:3])
    with pytest.raises(ValueError, match="delta_t_s"):
        skypol.calibrate(v, rot, site=(28.2, 112.9), utc=utc, delta_t_s=math.inf)
    with pytest.raises(ValueError, match=r"t_s\[2\] = NaN: not a finite number"):
        skypol.calibrate(v, rot, t_s=[0.0, 1.0, math.nan, 3.0])
