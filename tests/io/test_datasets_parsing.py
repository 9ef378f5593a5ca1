"""Unit tests of the dataset helpers that need no real data: text parsing and its
errors, selection, kinematics, SE(2), ground-truth predicates, the offset
estimator and the monotone track matcher."""
import numpy as np
import pytest

from groups.io.datasets import ground_truth as gt
from groups.io.datasets.base import interval_sums, select_indices
from groups.io.datasets.g2o import se2_between, se2_compose, se2_inverse
from groups.io.datasets.geo import haversine, latlon_to_local
from groups.io.datasets.kinematics import increments_from_poses, integrate_increments, wrap_angle
from groups.io.datasets.nordland_alignment import (estimate_offset, monotone_nearest,
                                                   monotone_nearest_reference)
from groups.io.datasets.parsing import parse_numeric, read_lines
from neurosim import BuildError


# ------------------------------------------------------------------ parsing
@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r"])
def test_read_lines_any_line_ending(tmp_path, eol):
    p = tmp_path / "a.txt"
    p.write_bytes(eol.join(["1 2", "", "3 4", "5 6"]).encode() + eol.encode())
    text = read_lines(p, "pairs")
    assert text.lines == ["1 2", "3 4", "5 6"]
    assert text.linenos.tolist() == [1, 3, 4]
    assert text.last_terminated
    np.testing.assert_array_equal(parse_numeric(text, slice(None), 2, "pairs"), [[1, 2], [3, 4], [5, 6]])


def test_truncated_last_line_is_named(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("1 2 3\n4 5 6\n7 8")
    with pytest.raises(BuildError, match=r"a\.txt:3: the file is truncated.*expected 3 fields"):
        parse_numeric(read_lines(p, "triples"), slice(None), 3, "triples")


def test_malformed_inner_line_is_named(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("1 2 3\n4 x 6\n7 8 9\n")
    with pytest.raises(BuildError, match=r"a\.txt:2: malformed line: expected numbers.*'x'"):
        parse_numeric(read_lines(p, "triples"), slice(None), 3, "triples")


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(BuildError, match="nothere.txt: not found"):
        read_lines(tmp_path / "nothere.txt", "a log")
    (tmp_path / "empty.txt").write_text("\n\n")
    with pytest.raises(BuildError, match="empty.txt: the file is empty"):
        read_lines(tmp_path / "empty.txt", "a log")


def test_selection_and_interval_sums():
    np.testing.assert_array_equal(select_indices(10, [2, 9], 3, "g"), [2, 5, 8])
    with pytest.raises(BuildError, match=r"range \[5, 20\) does not fit the 10 items"):
        select_indices(10, [5, 20], 1, "g")
    cum = np.cumsum(np.ones(10))
    np.testing.assert_array_equal(interval_sums(cum, np.array([2, 5, 8])), [0, 3, 3])


# --------------------------------------------------------------- kinematics
def test_increments_roundtrip_on_an_arc():
    # a circle of radius 10 m walked in 100 steps
    phi = np.linspace(0, np.pi, 101)
    poses = np.stack([10 * np.sin(phi), 10 - 10 * np.cos(phi), phi], axis=1)
    d = increments_from_poses(poses)
    np.testing.assert_allclose(d[1:, 1], np.pi / 100)
    back = integrate_increments(d[1:], poses[0])
    np.testing.assert_allclose(back, poses[1:], atol=1e-9)


def test_se2_algebra():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(50, 3))
    b = rng.normal(size=(50, 3))
    rel = se2_between(a, b)
    np.testing.assert_allclose(se2_compose(a, rel)[:, :2], b[:, :2], atol=1e-12)
    np.testing.assert_allclose(wrap_angle(se2_compose(a, rel)[:, 2] - b[:, 2]), 0, atol=1e-12)
    np.testing.assert_allclose(se2_compose(a, se2_inverse(a)), 0, atol=1e-12)


def test_local_projection_keeps_distances_from_origin():
    origin = (63.43674, 10.40070)
    lat, lon = np.array([64.0, 65.5, 67.28]), np.array([11.0, 13.0, 14.39])
    xy = latlon_to_local(lat, lon, origin)
    np.testing.assert_allclose(np.hypot(*xy.T), haversine(origin[0], origin[1], lat, lon), rtol=1e-12)
    assert xy[2, 1] > 400e3          # Bodø is ~430 km north of Trondheim


# ------------------------------------------------------------- ground truth
def test_same_place_predicates():
    assert gt.same_place_frames([10, 10, 10], [9, 12, 11], tolerance=1).tolist() == [True, False, True]
    m = gt.frame_ground_truth_matrix(5, tolerance=1)
    assert m.sum() == 5 + 2 * 4 and m[2, 1] and not m[0, 2]
    a = np.array([[0.0, 0.0], [5.0, 0.0]])
    b = np.array([[0.0, 2.9], [0.0, 0.0]])
    assert gt.same_place_metric(a, b, 3.0).tolist() == [True, False]
    assert gt.same_place_metric(a, b, 3.0, pairwise=True).tolist() == [[True, True], [False, False]]
    t = np.array([0.0, 10.0])
    xy = np.array([[0.0, 0.0], [10.0, 0.0]])
    np.testing.assert_allclose(gt.positions_at([5.0], t, xy), [[5.0, 0.0]])
    assert gt.loop_truth([1.0, 9.0], [2.0, 1.0], t, xy, 1.5).tolist() == [True, False]
    np.testing.assert_allclose(gt.headings_at([0.5], [0, 1], [np.pi - 0.1, -np.pi + 0.1]), -np.pi, atol=1e-9)


def test_revisits_finds_the_return():
    phi = np.linspace(0, 2 * np.pi, 101)
    pos = np.stack([np.cos(phi), np.sin(phi)], axis=1) * 10
    pairs = gt.revisits(pos, radius=0.5, min_separation=10)
    assert len(pairs) and all(i > j + 10 for i, j in pairs)
    assert {tuple(p) for p in pairs} >= {(100, 0)}


# ------------------------------------------------------- Nordland alignment
def test_offset_estimator_recovers_a_synthetic_shift():
    """A train that stops now and then; the frames (every 10 s) see the stops
    `shift` seconds after the GPS does. The estimator must find the shift."""
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 6000.0)
    v = np.full(len(t), 20.0)
    for start in rng.choice(np.arange(200, 5600, 400), size=10, replace=False):
        v[start:start + rng.integers(40, 200)] = 0.0
    dist = np.concatenate([[0.0], np.cumsum(v[1:])])
    for shift in (-237.0, 0.0, 168.0, 503.0):
        frames = np.arange(10.0, 6000.0 + shift, 10.0)
        frames = frames[(frames - shift > 0) & (frames - shift < 5990)]
        moved = np.interp(frames[1:] - shift, t, dist) - np.interp(frames[:-1] - shift, t, dist)
        diff = np.where(moved > 1, 0.1 + 0.02 * rng.random(len(moved)), 0.002 * rng.random(len(moved)))
        est = estimate_offset(frames, diff, np.ones(len(diff), bool), t, dist, search=(-900, 900))
        assert abs(est.offset - shift) <= 2, (shift, est.offset)
        assert est.score > 0.8


def test_monotone_nearest_matches_reference():
    rng = np.random.default_rng(0)
    # a winding track that never comes back on itself (a railway), 1 m apart
    heading = np.cumsum(rng.normal(scale=0.05, size=3000)).clip(-1.2, 1.2)
    ref = np.cumsum(np.stack([np.cos(heading), np.sin(heading)], axis=1), axis=0)
    q = ref[::7] + rng.normal(scale=0.1, size=(len(ref[::7]), 2))
    i1, d1 = monotone_nearest(q, ref, 200)
    i2, d2 = monotone_nearest_reference(q, ref, 200)
    np.testing.assert_array_equal(i1, i2)
    np.testing.assert_allclose(d1, d2)
    assert (np.diff(i1) >= 0).all()
    assert np.abs(i1 - np.arange(0, 3000, 7)).max() <= 1
