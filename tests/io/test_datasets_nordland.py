"""Nordland on the real data: GPS parsing and cleaning, the frame↔GPS alignment
(value on the real data, recovery of a known shift), GPS-derived odometry
against the GPS track, the source group, and errors on truncated copies.

Figures measured on the staged data (stated here, asserted below):
- summer offset: 168 s (stop correlation r = 0.930; tunnels agree at 167–168 s);
- winter: no constant offset fits (best r ≈ 0.33); track matching gives r ≈ 0.89;
- 1 Hz odometry integrated over the first 1 000 s of GPS: max distance to the GPS
  position at the same time 115 m (summer, 22.1 km travelled) and 92 m (winter,
  16.2 km); with the 10-s frame steps over frames 170–1170: 365 m and 290 m.
"""
import logging

import numpy as np
import pytest

from groups.io.datasets import nordland as N
from groups.io.datasets.kinematics import integrate_increments
from groups.io.datasets.nordland_alignment import (estimate_offset, frame_differences, tunnel_agreement)
from groups.io.datasets.nordland_gps import read_nordland_gps
from neurosim import BuildError, EndOfData
from neurosim.testing import make_group


def build(cls, **params):
    """The source built and bound by neurosim.testing (not stepped)."""
    return make_group(cls, params)


def run(g):
    """Every output of the source, stacked over its steps to the end."""
    return g.play()


pytestmark = pytest.mark.data


@pytest.fixture(scope="module")
def root(shared_data):
    return shared_data / "nordland"


def _copy_root(tmp_path, root, gps_bytes: dict[str, bytes]):
    """A Nordland root in tmp_path: frame folders linked (not copied), GPS logs as given."""
    for season in ("summer", "winter"):
        (tmp_path / season).symlink_to(root / season, target_is_directory=True)
    (tmp_path / "gps").mkdir()
    for season, data in gps_bytes.items():
        (tmp_path / "gps" / f"{season}.csv").write_bytes(data)
    return tmp_path


# ---------------------------------------------------------------- GPS log
def test_gps_parsing_handles_cr_endings_and_the_malformed_row(root):
    g = read_nordland_gps(root / "gps" / "summer.csv")
    assert g.skipped_lines == (7192,)                 # "322.28,-0.36,1.41,0,,"
    assert 33900 < len(g) < 33973
    assert (np.diff(g.t) > 0).all()
    assert g.t[-1] == pytest.approx(39033, abs=1)       # 10.8 h
    assert 63.4 < g.lat.min() and g.lat.max() < 67.4           # Trondheim … Bodø
    assert g.speed.max() < 36                          # m/s (0.01 kn)
    with pytest.raises(BuildError, match=r"summer\.csv:7192: malformed row '322\.28,-0\.36,1\.41,0,,'"):
        read_nordland_gps(root / "gps" / "summer.csv", max_bad_rows=0)


def test_gps_impossible_winter_speeds_are_repaired(root):
    g = read_nordland_gps(root / "gps" / "winter.csv")
    assert g.repaired_speed_lines == (18368, 18369, 18370)
    k = np.searchsorted(g.lines, 18368)
    assert 20 < g.speed[k] < 30                      # from the positions, not 26 345 m/s
    assert g.skipped_lines == ()


# ------------------------------------------------------------- alignment
@pytest.mark.slow
def test_summer_offset_from_stops_and_tunnels(root):
    numbers, frames = N.season_frames(root, "summer")
    g = N.season_gps(root, "summer")
    d, valid = frame_differences(frames)
    est = estimate_offset(numbers, d, valid, g.t, g.track_distance())
    assert est.offset == 168.0
    assert est.score > 0.9
    # the peak is broad (the frame difference follows the speed, not only the stops)
    # but unique: ±10 s costs 0.006-0.015 of correlation, nothing beyond ±60 s comes close
    near = np.abs(est.offsets - 168) == 10
    assert (est.scores[near] < est.score - 0.005).all()
    assert np.nanmax(est.scores[np.abs(est.offsets - 168) > 60]) < est.score - 0.2
    # an independent cue: dark (tunnel) frames fall into the GPS gaps at the same offset
    offs = np.arange(150.0, 186.0)
    tun = tunnel_agreement(numbers, frames.reshape(len(frames), -1).mean(1), g, offs)
    assert abs(offs[np.argmax(tun)] - 168) <= 1
    # the blank first frames (10…170) precede the first fix: GPS time < 0 there
    assert (numbers[:16] - est.offset < 0).all() and numbers[16] - est.offset >= 0


@pytest.mark.slow
def test_offset_recovers_a_known_shift_of_the_real_log(root, tmp_path):
    """Dropping the first 137 rows of the summer log starts it 137 s later: the
    estimated offset must grow by exactly 137 s."""
    rows = (root / "gps" / "summer.csv").read_bytes().split(b"\r")
    assert rows[1].startswith(b"5380000,") and rows[138].startswith(b"5401700,")   # no gap in between
    shifted = b"\r".join(rows[:1] + rows[138:])
    r = _copy_root(tmp_path, root, {"summer": shifted})
    al = N.align_season(r, "summer")
    assert al.offset == 168.0 + 137.0


@pytest.mark.slow
def test_winter_needs_track_matching(root):
    numbers, frames = N.season_frames(root, "winter")
    g = N.season_gps(root, "winter")
    d, valid = frame_differences(frames)
    est = estimate_offset(numbers, d, valid, g.t, g.track_distance())
    assert est.score < 0.5                      # no constant offset explains the winter stops
    al = N.align_season(root, "winter")
    assert al.method == "track" and al.score > 0.9  # fraction of frames matched within 30 m
    assert (np.diff(al.gps_time) >= 0).all()
    implied = numbers - al.gps_time
    assert implied.max() - implied.min() > 500      # the winter video is warped by minutes
    # with the warp, the winter GPS distance between frames explains the winter frame stills
    s = g.track_distance()
    moved = np.interp(al.gps_time[1:], g.t, s) - np.interp(al.gps_time[:-1], g.t, s)
    m = valid & (al.gps_time[:-1] > 0)
    r = np.corrcoef(np.log(d[m] + 1e-3), np.log1p(moved[m]))[0, 1]
    assert r > 0.85
    # and frame N of winter is where frame N of summer is (identity ground truth, metric)
    sa = N.align_season(root, "summer")
    ps = sa.gps.odometry_at(sa.gps_time)["xy"]
    pw = g.odometry_at(al.gps_time)["xy"]
    ok = (sa.gps_time > 0) & (sa.gps.fix_age(sa.gps_time) < 3) & (g.fix_age(al.gps_time) < 3)
    dist = np.hypot(*(ps[ok] - pw[ok]).T)
    assert np.median(dist) < 10 and np.percentile(dist, 95) < 25


# --------------------------------------------------------------- odometry
@pytest.mark.parametrize("season,bound", [("summer", 150.0), ("winter", 150.0)])
def test_gps_odometry_integrated_over_1000_s_stays_near_the_track(root, season, bound):
    g = build(N.NordlandGPSSource, season=season, range=[0, 1001])
    out = run(g)
    assert len(out["delta"]) == 1001
    pose = out["pose"].astype(np.float64)
    est = integrate_increments(out["delta"].astype(np.float64), pose[0])
    err = np.hypot(*(est[:, :2] - pose[:, :2]).T)
    travelled = out["delta"][:, 0].sum()
    assert travelled > 15000                         # the train really went somewhere
    assert err.max() < bound, f"max {err.max():.1f} m over {travelled:.0f} m"
    # the speed field and the positions agree on the distance to 0.2 %
    gps = g.gps
    k = np.searchsorted(gps.t, 1000.0)
    assert travelled == pytest.approx(gps.track_distance()[k], rel=2e-3)


def test_frame_odometry_over_the_first_1000_s(root):
    g = build(N.Nordland, season="summer", range=[16, 117])        # frames 170 … 1170
    out = run(g)
    assert out["frame"][0, 0] == 170 and out["frame"][-1, 0] == 1170
    est = integrate_increments(out["delta"].astype(np.float64), out["pose"][0].astype(np.float64))
    err = np.hypot(*(est[:, :2] - out["pose"][:, :2]).T)
    assert err.max() < 450.0                         # measured 365 m over 22.2 km (10-s steps)
    np.testing.assert_allclose(out["odometry"][1:], out["delta"][1:] / 10.0, rtol=1e-5, atol=1e-6)


# ------------------------------------------------------------------ group
@pytest.mark.slow
def test_nordland_group_outputs(root):
    g = build(N.Nordland, season="winter", range=[100, 110], every=2)
    assert g.length() == 5
    out = run(g)
    assert out["image"].shape == (5, 32, 64) and out["image"].dtype == np.float32
    assert 0 <= out["image"].min() and out["image"].max() <= 1
    assert out["frame"][:, 0].tolist() == [1010, 1030, 1050, 1070, 1090]
    assert out["gt_valid"].all()
    with pytest.raises(EndOfData):
        g.step()
    # summer and winter frame N are the same place (within GPS noise)
    s = run(build(N.Nordland, season="summer", range=[100, 110], every=2))
    assert np.hypot(*(s["pose"][:, :2] - out["pose"][:, :2]).T).max() < 25
    # rgb, resized, without GPS
    g2 = build(N.Nordland, season="summer", range=[0, 3], color="rgb", size=[16, 32], gps=False)
    o2 = run(g2)
    assert o2["image"].shape == (3, 16, 32, 3) and "pose" not in o2


def test_explicit_offset_overrides_the_estimate(root):
    out = run(build(N.Nordland, season="summer", range=[50, 52], gps_offset=100.0))
    assert out["gps_time"][:, 0].tolist() == [410.0, 420.0]


# ----------------------------------------------------------------- errors
def test_truncated_gps_mid_row_is_rejected(root, tmp_path):
    data = (root / "gps" / "summer.csv").read_bytes()
    cut = data[: len(data) // 2]
    cut = cut[: cut.rfind(b"\r") + 9]                # stop 8 bytes into a row
    r = _copy_root(tmp_path, root, {"summer": cut})
    with pytest.raises(BuildError) as e:
        build(N.Nordland, root=str(r), season="summer")
    msg = str(e.value)
    assert "summer.csv:" in msg and "truncated" in msg and "expected 6 comma-separated integers" in msg


def test_frames_past_the_end_of_the_gps_log_play_with_odometry_unavailable(root, tmp_path, caplog):
    """A log that ends before the frames (cut at a row boundary: a third of the
    summer log, ~11,000 s) is no build error (issue 19): the frames past its end
    play with the pose held at the last fix, Δ = 0 and gt_valid false, reported
    once, naming the log and the frames; a network that reads no GPS needs no log."""
    data = (root / "gps" / "summer.csv").read_bytes()
    cut = data[: data.rfind(b"\r", 0, len(data) // 3) + 1]
    r = _copy_root(tmp_path, root, {"summer": cut})
    with caplog.at_level(logging.WARNING, logger="groups.io.datasets.nordland"):
        out = run(build(N.Nordland, root=str(r), season="summer", gps_offset=168.0, range=[1000, 1300]))
        run(build(N.Nordland, root=str(r), season="summer", gps_offset=168.0, range=[1000, 1300]))
    end = N.season_gps(r, "summer").t[-1]
    past = out["gps_time"][:, 0] > end
    assert 50 < past.sum() < 300 and past[-1] and not past[0]
    assert not out["gt_valid"][past].any() and out["gt_valid"][~past].mean() > 0.9
    k = int(np.argmax(past))
    assert (out["delta"][k + 1:] == 0).all() and (out["odometry"][k + 1:] == 0).all()
    assert (out["pose"][k:] == out["pose"][k]).all()
    assert (out["delta"][1:k, 0] > 0).mean() > 0.5                  # the covered frames move
    msgs = [m.getMessage() for m in caplog.records if "no GPS fix" in m.getMessage()]
    assert len(msgs) == 1, msgs                                       # once for the same log and frames
    first = int(out["frame"][past][0, 0])
    assert f"{past.sum()} past its end" in msgs[0] and f"images-{first:05d}" in msgs[0]
    assert str(r / "gps" / "summer.csv") in msgs[0]
    # the frames alone play without reading the log
    assert build(N.Nordland, root=str(r), season="summer", gps=False, range=[0, 2]).length() == 2


def test_truncated_frame_is_rejected(root, tmp_path):
    (tmp_path / "summer").mkdir()
    for n in (10, 20, 30):
        src = (root / "summer" / f"images-{n:05d}.png").read_bytes()
        (tmp_path / "summer" / f"images-{n:05d}.png").write_bytes(src if n != 30 else src[: len(src) // 2])
    with pytest.raises(BuildError, match=r"images-00030\.png: cannot (decode|read) the image"):
        build(N.Nordland, root=str(tmp_path), season="summer", gps=False, preload=True)


def test_missing_season_is_named(root, tmp_path):
    with pytest.raises(BuildError, match=r"param season: no season 'spring' in .*\(seasons there: .*summer"):
        build(N.Nordland, root=str(root), season="spring", gps=False)
