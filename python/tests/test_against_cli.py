"""Every function of the package against the CLI on the same input, to 1e-12 (relative to the
column's scale where the values are not O(1)), except where the CLI's file holds less precision
(the EXR's float32, compared at float32 precision; see test_sky_stokes_vs_exr)."""

import json
import math
import tomllib

import numpy as np
import pytest

import skypol
from conftest import ROOT, cli, load_json, read_csv
from exr import attr_text, read_exr

TOL = 1e-12


def close(a, b, tol=TOL, what=""):
    """Equal to `tol` times max(1, |b|), NaN where the other is NaN."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} vs {b.shape}"
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    assert (nan_a == nan_b).all(), f"{what}: NaN at different rows ({np.flatnonzero(nan_a != nan_b)[:5]})"
    ok = ~nan_a
    err = np.abs(a[ok] - b[ok]) / np.maximum(1.0, np.abs(b[ok]))
    assert err.size == 0 or err.max() <= tol, f"{what}: max rel. difference {err.max():.3e} at {np.argmax(err)}"


def test_scenario_check_is_skypol_check():
    out = cli("check").stdout
    body = out.split("\n", 1)[1]
    sc = skypol.Scenario.default()
    assert sc.check() == tomllib.loads(body)
    assert tomllib.loads(sc.to_toml()) == tomllib.loads(body)
    path = ROOT / "skies" / "turntable-morning.toml"
    a, b = skypol.Scenario.from_toml(str(path)), skypol.Scenario.from_toml(path.read_text())
    assert a.check() == b.check() == tomllib.loads(cli("check", path).stdout.split("\n", 1)[1])
    assert a.source == str(path) and b.source == "<scenario text>"


def fisheye_view(size, col, row):
    """skypol_render::Fisheye::view_of_pixel, as the module docs define it (equidistant, north
    up, east left, pixel centres)."""
    r = size / 2
    u, v = (col + 0.5 - r) / r, (row + 0.5 - r) / r
    rho = math.hypot(u, v)
    if rho >= 1:
        return None
    if rho == 0:
        return (0.0, 0.0, 1.0)
    th = rho * math.pi / 2
    return (-u / rho * math.sin(th), -v / rho * math.sin(th), math.cos(th))


def test_sky_stokes_and_render_vs_exr(tmp_path):
    """`skypol render`'s sky.exr holds float32 (24-bit significand, relative spacing 2^-23):
    `Sky.render` is compared bit for bit with it (it returns the same float32 widened to float64)
    on the default, cloudy scenario; `Sky.stokes` (float64 point values) at the same pixels at the
    EXR's precision, |exr - x| <= 2^-24 |x| (one rounding to float32) plus 1e-12 of the channel's
    maximum, on a cloud-free scenario: the renderer filters a cloud layer over each pixel's
    footprint near the horizon (docs/FIGURES.md), which point values do not."""
    size = 48
    cli("render", "--out", tmp_path / "r", "--size", size, "--quiet")
    exr, attrs = read_exr(tmp_path / "r" / "sky.exr")
    t = float(attr_text(attrs, "skypol_t_unix_s"))
    sc = skypol.Scenario.default()
    assert t == sc.start_unix_s
    maps = skypol.Sky(sc).render(size)
    for ch in ["S0", "S1", "S2", "DoP", "AoP"]:
        a, b = maps[ch], exr[ch].astype(np.float64)
        assert a.shape == b.shape == (size, size)
        assert np.array_equal(np.isnan(a), np.isnan(b)), ch
        assert np.array_equal(a[~np.isnan(a)], b[~np.isnan(b)]), f"{ch}: render() differs from sky.exr"
    clear = ROOT / "skies" / "turntable-morning.toml"
    assert "[clouds]" not in clear.read_text()
    cli("render", clear, "--out", tmp_path / "c", "--size", size, "--quiet")
    exr, attrs = read_exr(tmp_path / "c" / "sky.exr")
    t = float(attr_text(attrs, "skypol_t_unix_s"))
    sky = skypol.Sky(skypol.Scenario.from_toml(str(clear)))
    pix = [(c, r) for r in range(size) for c in range(size) if fisheye_view(size, c, r) is not None]
    dirs = np.array([fisheye_view(size, c, r) for c, r in pix])
    st = sky.stokes(dirs, t)
    assert st.shape == (len(pix), 4) and st.dtype == np.float64
    for k, ch in enumerate(["S0", "S1", "S2"]):
        ref = np.array([exr[ch][r, c] for c, r in pix], dtype=np.float64)
        scale = np.abs(ref).max()
        bound = 2.0**-24 * np.abs(st[:, k]) + TOL * scale
        err = np.abs(st[:, k] - ref)
        assert (err <= bound).all(), f"{ch}: {err.max():.3e} > f32 rounding at {np.argmax(err - bound)}"
    # The spectral output sums to the integrated one with the band weights.
    spec = sky.stokes(dirs, t, bands="spectral")
    w = sky.bands["weights_nm"]
    assert spec.shape == (len(pix), len(w), 4)
    close(np.einsum("nbk,b->nk", spec, w), st, 1e-12, "spectral sum")
    # The native basis: same S0 and polarized intensity, basis perpendicular to the view.
    nat, basis = sky.stokes(dirs, t, basis="native")
    close(nat[:, 0], st[:, 0], 1e-14, "native S0")
    close(np.hypot(nat[:, 1], nat[:, 2]), np.hypot(st[:, 1], st[:, 2]), 1e-12, "native |S12|")
    assert np.abs(np.einsum("nk,nk->n", basis, dirs)).max() < 1e-12
    # Into the caller's buffers: the same values, the same arrays back.
    buf, bbuf = np.full_like(nat, np.nan), np.full_like(basis, np.nan)
    r, rb = sky.stokes(dirs, t, basis="native", out=buf, basis_out=bbuf)
    assert r is buf and rb is bbuf and np.array_equal(buf, nat) and np.array_equal(bbuf, basis)
    buf = np.empty_like(st)
    assert sky.stokes(dirs, t, out=buf) is buf and np.array_equal(buf, st)
    # The header writes the sun with 6 decimals (degrees): compared at that precision.
    az, zen = sky.sun(t)
    assert abs(math.degrees(az) - float(attr_text(attrs, "skypol_sun_azimuth_deg"))) <= 5e-7
    assert abs(math.degrees(zen) - float(attr_text(attrs, "skypol_sun_zenith_deg"))) <= 5e-7


def volts(cols):
    return skypol.volts_of(cols)


def test_simulate_vs_samples_csv(default_sim):
    _, csv_cols = default_sim
    cols = skypol.simulate(skypol.Scenario.default())
    assert list(cols) == list(csv_cols), "the columns and their order are samples.csv's"
    for name, ref in csv_cols.items():
        got = cols[name]
        if name == "utc":
            assert list(got) == ref
        elif name.startswith("code") or name == "flags":
            assert got.dtype == np.uint32 and np.array_equal(got.astype(np.float64), ref), name
        else:
            close(got, ref, TOL, name)
    # The same seed argument as --seed.
    other = skypol.simulate(skypol.Scenario.default(), seed=7)
    assert not np.array_equal(other["v1_v"], cols["v1_v"])


@pytest.mark.parametrize("method", ["ls", "lambrinos", "zhao", "wls"])
def test_solve_vs_cli(default_sim, tmp_path, method):
    d, cols = default_sim
    cli("solve", d / "samples.csv", "--method", method, "--out", tmp_path / "a.csv", "--quiet")
    ref = read_csv(tmp_path / "a.csv")
    got = skypol.solve(volts(cols), method=method)
    close(np.degrees(got["phi_rad"]), ref["phi_deg"], TOL, "phi_deg")
    for k, c in [("d", "d"), ("residual_v", "residual_v"), ("condition", "condition")]:
        close(got[k], ref[c], TOL, c)
    assert [skypol.solve_flag_names(int(f)) for f in got["flags"]] == ref["flags"]


def test_solve_with_units_and_calib_vs_cli(turntable_sim, tmp_path):
    d, cols = turntable_sim
    cli("calibrate", d / "samples.csv", "--rotation-column", "rotation_deg", "--out", tmp_path / "c.json", "--quiet")
    nominal = [0, 90, 60, 150, 120, 210]
    for flags, kwargs in [
        (["--calib", tmp_path / "c.json"], {"calib": tmp_path / "c.json"}),
        (["--calib", tmp_path / "c.json"], {"calib": skypol.Calibration.from_json(tmp_path / "c.json")}),
        (["--nominal-deg", ",".join(map(str, nominal))], {"units": nominal}),
        (["--sensor", "polns-xian2014"], {"units": "polns-xian2014"}),
    ]:
        cli("solve", d / "samples.csv", *flags, "--out", tmp_path / "a.csv", "--quiet")
        ref = read_csv(tmp_path / "a.csv")
        got = skypol.solve(volts(cols), **kwargs)
        close(np.degrees(got["phi_rad"]), ref["phi_deg"], TOL, f"phi_deg {kwargs}")
        close(got["d"], ref["d"], TOL, f"d {kwargs}")


def calib_equal(got: dict, ref: dict, path=""):
    """Two calib.json documents equal to 1e-12 in every number, and in every other value."""
    if isinstance(ref, dict):
        assert set(got) == set(ref), f"{path}: keys {set(got) ^ set(ref)}"
        for k in ref:
            calib_equal(got[k], ref[k], f"{path}.{k}")
    elif isinstance(ref, list):
        assert len(got) == len(ref), path
        for i, (a, b) in enumerate(zip(got, ref)):
            calib_equal(a, b, f"{path}[{i}]")
    elif isinstance(ref, float) or isinstance(got, float):
        close(got, ref, TOL, path)
    else:
        assert got == ref, path


@pytest.mark.parametrize("method", ["gn", "lm", "lssvm"])
def test_calibrate_vs_cli_and_round_trip(turntable_sim, tmp_path, method):
    d, cols = turntable_sim
    path = tmp_path / "calib.json"
    cli("calibrate", d / "samples.csv", "--rotation-column", "rotation_deg", "--method", method, "--out", path, "--quiet")
    # The CLI's conversion of the rotation column: degrees times pi / 180.
    rot = cols["rotation_deg"] * (math.pi / 180.0)
    cal = skypol.calibrate(volts(cols), rot, method=method, source=str(d / "samples.csv"))
    ref = load_json(path)
    got = json.loads(cal.to_json())
    ref_src, got_src = ref.pop("data_source"), got.pop("data_source")
    assert got_src["path"] == ref_src["path"] and got_src["n_measurements"] == ref_src["n_measurements"]
    assert got_src["n_distinct_angles"] == ref_src["n_distinct_angles"]
    calib_equal(got, ref)
    # Round trip: the CLI's file read back serialises to the same bytes, and compares equal.
    back = skypol.Calibration.from_json(path)
    assert back.to_json() == path.read_text()
    assert skypol.Calibration.from_json(back.to_json()) == back
    cal.save(tmp_path / "py.json")
    assert skypol.Calibration.from_json(tmp_path / "py.json") == cal
    if method != "lssvm":
        close(cal.installation_errors_deg, np.array(ref["installation_errors_deg"]), TOL, "eps")
        close(cal.biases_v, np.array(ref["biases_v"]), TOL, "biases")
        assert len(cal.history) == len(ref["indicator_history"])


def test_heading_vs_cli(default_sim, tmp_path):
    d, cols = default_sim
    site = skypol.Scenario.default().check()["site"]
    lat, lon, alt = site["latitude_deg"], site["longitude_deg"], site.get("altitude_m", 0.0)
    out = tmp_path / "h.csv"
    cli(
        "heading", d / "samples.csv", "--site", f"{lat},{lon},{alt}", "--utc-column", "utc",
        "--pitch-column", "imu_pitch_deg", "--roll-column", "imu_roll_deg",
        "--compass-column", "mag_heading_deg", "--truth-column", "heading_true_deg", "--out", out, "--quiet",
    )
    ref = read_csv(out)
    got = skypol.heading(
        volts(cols), (lat, lon, alt), utc=cols["utc"], t_s=cols["t_s"],
        pitch_deg=cols["imu_pitch_deg"], roll_deg=cols["imu_roll_deg"], compass_deg=cols["mag_heading_deg"],
        truth_deg=cols["heading_true_deg"], phi_true_deg=cols["phi_true_deg"],
    )
    assert list(got) == list(ref)
    for name, r in ref.items():
        if name in ("note", "solve_flags"):
            # A column of empty cells reads back as NaN.
            want = r if isinstance(r, list) else ["" for _ in r]
            assert list(got[name]) == want, name
        else:
            close(got[name], r, TOL, name)
    assert np.isfinite(got["heading_deg"]).mean() > 0.9
    # --start-utc with t_s gives the same headings (the CLI's other time source).
    cli(
        "heading", d / "samples.csv", "--site", f"{lat},{lon},{alt}", "--start-utc", cols["utc"][0],
        "--pitch-column", "imu_pitch_deg", "--roll-column", "imu_roll_deg",
        "--compass-column", "mag_heading_deg", "--out", out, "--quiet",
    )
    ref2 = read_csv(out)
    got2 = skypol.heading(
        volts(cols), (lat, lon, alt), start_utc=cols["utc"][0], t_s=cols["t_s"],
        pitch_deg=cols["imu_pitch_deg"], roll_deg=cols["imu_roll_deg"], compass_deg=cols["mag_heading_deg"],
        phi_true_deg=cols["phi_true_deg"],
    )
    close(got2["heading_deg"], ref2["heading_deg"], TOL, "heading_deg (start_utc)")
    close(got2["sun_azimuth_deg"], ref2["sun_azimuth_deg"], TOL, "sun_azimuth_deg (start_utc)")


def test_run_vs_cli(tmp_path):
    cli("run", "--out", tmp_path / "cli", "--quiet")
    ref = load_json(tmp_path / "cli" / "summary.json")
    got = skypol.run(skypol.Scenario.default(), tmp_path / "py")
    assert got == ref
    assert load_json(tmp_path / "py" / "summary.json") == ref
    for name in ["samples.csv", "navigation.csv", "calib.json"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_calibrate_site_vs_cli(turntable_sim, tmp_path):
    """`calibrate(site=..., utc=... | start_utc=..., t_s=...)` against `skypol calibrate --site
    --utc-column | --start-utc` on the turntable under the morning sky, to 1e-12; the modelled sun
    drift changes the result (against the fit without a site)."""
    d, cols = turntable_sim
    rot = cols["rotation_deg"] * (math.pi / 180.0)
    plain = skypol.calibrate(volts(cols), rot)
    for flags, kwargs in [
        (["--utc-column", "utc"], {"utc": cols["utc"]}),
        (["--start-utc", cols["utc"][0]], {"start_utc": cols["utc"][0], "t_s": cols["t_s"]}),
        (["--utc-column", "utc", "--pressure-hpa", "950", "--temperature-c", "30", "--delta-t-s", "67"],
         {"utc": cols["utc"], "pressure_hpa": 950.0, "temperature_c": 30.0, "delta_t_s": 67.0}),
    ]:
        path = tmp_path / "c.json"
        cli("calibrate", d / "samples.csv", "--rotation-column", "rotation_deg", "--site", "28.2,112.9,50",
            *flags, "--out", path, "--quiet")
        cal = skypol.calibrate(volts(cols), rot, site=(28.2, 112.9, 50.0), source=str(d / "samples.csv"), **kwargs)
        ref, got = load_json(path), json.loads(cal.to_json())
        assert ref.pop("data_source")["rotation_column"] == "rotation_deg"
        assert got.pop("data_source")["path"] == str(d / "samples.csv")
        calib_equal(got, ref, f"{flags}")
        shift = np.abs(cal.installation_errors_deg - plain.installation_errors_deg).max()
        assert shift > 1e-6, f"{flags}: the sun drift changed eps by only {shift:.3e} deg"


def test_calibrate_drift_warning_is_the_clis(turntable_sim):
    """Without a site, rows with t_s get the CLI's warning on the unmodelled sun drift (same text
    up to the remedy, which names the arguments instead of the flags)."""
    d, cols = turntable_sim
    rot = cols["rotation_deg"] * (math.pi / 180.0)
    err = cli("calibrate", d / "samples.csv", "--rotation-column", "rotation_deg", "--out", d / "w.json").stderr
    ref = [line for line in err.splitlines() if line.startswith("WARNING")]
    assert len(ref) == 1
    with pytest.warns(UserWarning) as w:
        skypol.calibrate(volts(cols), rot, t_s=cols["t_s"])
    msgs = [str(x.message) for x in w if str(x.message).startswith("WARNING")]
    assert len(msgs) == 1
    assert msgs[0].split("; give ")[0] == ref[0].split("; give ")[0]
    assert "site=" in msgs[0]


def test_stokes_meridian_is_native_rotated():
    """`basis="meridian"` equals the native output rotated in numpy into the local meridian
    (docs/CONVENTIONS.md: reference toward the zenith in the plane of the view and the vertical,
    north at the zenith; rotation angle t from the basis to the meridian about k = -view,
    S1' = cos 2t S1 + sin 2t S2, S2' = -sin 2t S1 + cos 2t S2), over several parallel batches, a
    count not a multiple of 4 and the zenith; integrated and per band; into `out=`. (The light
    fields of the project report in a basis at most rounding away from the meridian, so this
    checks the rotation near the identity; `python/src/stokes_out_tests.rs` checks it against
    `meridian_stokes` for arbitrary bases.)"""
    rng = np.random.default_rng(5)
    n = 3 * 4096 + 7
    z = rng.random(n)
    phi = 2 * np.pi * rng.random(n)
    dirs = np.column_stack([np.sqrt(1 - z * z) * np.sin(phi), np.sqrt(1 - z * z) * np.cos(phi), z])
    dirs[5] = (0.0, 0.0, 1.0)
    sc = skypol.Scenario.default()
    sky, t = skypol.Sky(sc), sc.start_unix_s
    nat, bx = sky.stokes(dirs, t, basis="native")
    nat_b, bx_b = sky.stokes(dirs, t, bands="spectral", basis="native")
    assert np.array_equal(bx, bx_b)
    v = dirs / np.linalg.norm(dirs, axis=1)[:, None]
    m = np.array([0.0, 0.0, 1.0]) - v * v[:, 2:3]
    norm = np.linalg.norm(m, axis=1)
    m = np.where(norm[:, None] < 1e-12, np.array([0.0, 1.0, 0.0]), m / np.maximum(norm, 1e-300)[:, None])
    k = -dirs
    ang = np.arctan2(np.einsum("nk,nk->n", m, np.cross(k, bx)), np.einsum("nk,nk->n", m, bx))
    c2, s2 = np.cos(2 * ang), np.sin(2 * ang)

    def rotated(s):
        out = s.copy()
        cc, ss = (c2, s2) if s.ndim == 2 else (c2[:, None], s2[:, None])
        out[..., 1] = cc * s[..., 1] + ss * s[..., 2]
        out[..., 2] = -ss * s[..., 1] + cc * s[..., 2]
        return out

    mer = sky.stokes(dirs, t)
    buf = np.full_like(mer, np.nan)
    assert sky.stokes(dirs, t, out=buf) is buf and np.array_equal(buf, mer)
    scale = np.abs(nat[:, 0]).max()
    assert np.abs(mer - rotated(nat)).max() <= 1e-12 * scale
    spec = sky.stokes(dirs, t, bands="spectral")
    assert np.abs(spec - rotated(nat_b)).max() <= 1e-12 * np.abs(nat_b[..., 0]).max()
    # At the zenith the reference is north: the rotation takes the basis onto +y.
    assert np.abs(mer[5] - rotated(nat)[5]).max() <= 1e-12 * scale
