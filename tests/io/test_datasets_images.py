"""Image sources: io.image_folder and io.video on images written into tmp_path,
io.kitti on the real excerpts (poses, calibration, images) and on truncated copies."""
import numpy as np
import pytest
from PIL import Image

from groups.io.datasets.image_folder import ImageFolder, decode_image, list_images
from groups.io.datasets.kitti import Kitti, planar_poses, read_kitti_calib, read_kitti_poses
from groups.io.datasets.video import Video
from neurosim import BuildError, EndOfData
from neurosim.testing import make_group


def build(cls, **params):
    """The source built and bound by neurosim.testing (not stepped)."""
    return make_group(cls, params)


def run(g):
    """Every output of the source, stacked over its steps to the end."""
    return g.play()


def _write_frames(folder, n=12, size=(20, 30), ext="png"):
    folder.mkdir(parents=True, exist_ok=True)
    frames = []
    for k in range(n):
        a = np.zeros(size + (3,), np.uint8)
        a[..., 0] = 10 * k                      # red ramps with k
        a[:, : 3 + k, 1] = 200                  # a green bar grows with k
        frames.append(a)
        Image.fromarray(a).save(folder / f"img{k}.{ext}")   # unpadded: natural order matters
    return frames


# ------------------------------------------------------------ image folder
def test_image_folder_order_range_every_and_end(tmp_path):
    frames = _write_frames(tmp_path / "f")
    g = build(ImageFolder, path=str(tmp_path / "f"), color="rgb", range=[2, 11], every=3, fps=5.0)
    assert g.length() == 3
    out = run(g)
    assert out["image"].shape == (3, 20, 30, 3) and out["image"].dtype == np.float32
    np.testing.assert_allclose(out["image"][1], frames[5] / 255.0, atol=1e-6)      # img5, not img10
    assert out["index"][:, 0].tolist() == [2, 5, 8]
    np.testing.assert_allclose(out["timestamp"][:, 0], [0.4, 1.0, 1.6])
    with pytest.raises(EndOfData):
        g.step()


def test_image_folder_grey_resize_and_lazy_decoding(tmp_path):
    frames = _write_frames(tmp_path / "f", ext="jpg")
    eager = run(build(ImageFolder, path=str(tmp_path / "f"), size=[10, 15]))
    lazy = run(build(ImageFolder, path=str(tmp_path / "f"), size=[10, 15], preload=False))
    assert eager["image"].shape == (12, 10, 15)
    np.testing.assert_array_equal(eager["image"], lazy["image"])
    grey = decode_image(tmp_path / "f" / "img3.jpg")
    luma = (frames[3] @ np.array([0.299, 0.587, 0.114])) / 255.0
    assert np.abs(grey - luma).mean() < 0.02                      # JPEG loss only


def test_image_folder_sixteen_bit(tmp_path):
    a = (np.arange(20 * 30).reshape(20, 30) * 100).astype(np.uint16)
    Image.fromarray(a).save(tmp_path / "x.png")
    np.testing.assert_allclose(decode_image(tmp_path / "x.png"), a / 65535.0, atol=1e-6)


def test_image_folder_rejects_a_truncated_image(tmp_path):
    _write_frames(tmp_path / "f", n=4)
    p = tmp_path / "f" / "img2.png"
    p.write_bytes(p.read_bytes()[:-40])
    with pytest.raises(BuildError, match=r"img2\.png: cannot (decode|read) the image"):
        build(ImageFolder, path=str(tmp_path / "f"))


def test_image_folder_errors_name_the_path(tmp_path):
    with pytest.raises(BuildError, match="nowhere: not found"):
        build(ImageFolder, path=str(tmp_path / "nowhere"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(BuildError, match="empty: no image matches"):
        build(ImageFolder, path=str(tmp_path / "empty"))
    _write_frames(tmp_path / "mixed", n=2)
    Image.fromarray(np.zeros((5, 5), np.uint8)).save(tmp_path / "mixed" / "img9.png")
    with pytest.raises(BuildError, match=r"img9\.png: image is 5×5 px but img0\.png is 30×20"):
        build(ImageFolder, path=str(tmp_path / "mixed"))
    with pytest.raises(BuildError, match=r"range \[0, 9\) does not fit the 3 items"):
        build(ImageFolder, path=str(tmp_path / "mixed"), size=[5, 5], range=[0, 9])
    assert list_images(tmp_path / "mixed")[-1].name == "img9.png"


# ------------------------------------------------------------------ video
def _write_gif(path, n=8):
    import imageio.v3 as iio
    frames = np.zeros((n, 16, 24, 3), np.uint8)
    for k in range(n):
        frames[k, :, : 2 + 2 * k] = 255
    iio.imwrite(path, frames, duration=50, loop=0)
    return frames


def test_video_frames_and_timestamps(tmp_path):
    frames = _write_gif(tmp_path / "v.gif")
    g = build(Video, path=str(tmp_path / "v.gif"), range=[1, 8], every=2)
    out = run(g)
    assert out["image"].shape == (4, 16, 24)
    np.testing.assert_allclose(out["image"][1], frames[3, :, :, 0] / 255.0, atol=1e-6)
    np.testing.assert_allclose(out["timestamp"][:, 0], [0.05, 0.15, 0.25, 0.35])
    lazy = run(build(Video, path=str(tmp_path / "v.gif"), range=[1, 8], every=2, preload=False))
    np.testing.assert_array_equal(lazy["image"], out["image"])


def test_video_rejects_truncated_and_unknown_files(tmp_path):
    _write_gif(tmp_path / "v.gif")
    data = (tmp_path / "v.gif").read_bytes()
    (tmp_path / "cut.gif").write_bytes(data[: len(data) // 2])
    with pytest.raises(BuildError, match=r"cut\.gif: cannot (open|decode)"):
        run(build(Video, path=str(tmp_path / "cut.gif")))
    (tmp_path / "x.mp4").write_bytes(b"not a video at all")
    with pytest.raises(BuildError, match=r"x\.mp4: cannot open the video"):
        build(Video, path=str(tmp_path / "x.mp4"))
    with pytest.raises(BuildError, match="missing.avi: not found"):
        build(Video, path=str(tmp_path / "missing.avi"))


# ------------------------------------------------------------------ KITTI
@pytest.fixture(scope="module")
def kitti(shared_data):
    return shared_data / "kitti_excerpts"


@pytest.mark.data
@pytest.mark.parametrize("seq,fx,size", [("kitti_fx718_seq_first51", 718.856, (376, 1241)),
                                         ("kitti_fx707_seq_first51", 707.0912, (370, 1226))])
def test_kitti_poses_calibration_and_images(kitti, seq, fx, size):
    poses = read_kitti_poses(kitti / seq / "poses.txt")
    assert poses.shape == (51, 4, 4)
    np.testing.assert_allclose(poses[:, 3], np.tile([0, 0, 0, 1.0], (51, 1)))
    np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-9)
    rot = poses[:, :3, :3]
    np.testing.assert_allclose(rot @ rot.transpose(0, 2, 1), np.tile(np.eye(3), (51, 1, 1)), atol=1e-5)
    calib = read_kitti_calib(kitti / seq / "calib.txt")
    assert sorted(calib) == ["P0", "P1"]                 # the excerpts hold P0 and P1, unlabelled
    assert calib["P0"][0, 0] == pytest.approx(fx)
    g = build(Kitti, sequence=seq, range=[0, 51], every=10)
    assert g.sequence.baseline == pytest.approx(0.537, abs=0.002)   # KITTI stereo baseline
    out = run(g)
    assert out["image"].shape == (6,) + size
    np.testing.assert_allclose(out["pose_matrix"], poses[::10])
    np.testing.assert_allclose(out["intrinsics"][0, 0], fx, rtol=1e-6)
    np.testing.assert_allclose(out["timestamp"][:, 0], np.arange(0, 51, 10) / 10.0)
    # 51 frames at 10 Hz: ~52 m (fx718, with a right turn of ~90°) or ~60 m straight (fx707)
    path = np.hypot(*np.diff(planar_poses(poses)[:, :2], axis=0).T).sum()
    assert 45 < path < 65
    turn = np.degrees(planar_poses(poses)[-1, 2])
    assert (turn < -80) if fx > 710 else (abs(turn) < 5)


@pytest.mark.data
def test_kitti_resize_scales_intrinsics(kitti):
    out = run(build(Kitti, size=[188, 620], range=[0, 2]))
    assert out["image"].shape == (2, 188, 620)
    fx, fy, cx, cy = out["intrinsics"][0]
    assert fx == pytest.approx(718.856 * 620 / 1241, rel=1e-5) and cy == pytest.approx(185.2157 * 188 / 376, rel=1e-5)


@pytest.mark.data
def test_kitti_rejects_truncated_files(kitti, tmp_path):
    src = kitti / "kitti_fx707_seq_first51"
    d = tmp_path / "seq"
    d.mkdir()
    (d / "image_l").symlink_to(src / "image_l", target_is_directory=True)
    (d / "calib.txt").write_bytes((src / "calib.txt").read_bytes())
    poses = (src / "poses.txt").read_bytes()
    (d / "poses.txt").write_bytes(poses[: len(poses) // 2])            # cut mid-line
    with pytest.raises(BuildError, match=r"poses\.txt:\d+: the file is truncated.*expected 12 fields"):
        build(Kitti, path=str(d))
    (d / "poses.txt").write_bytes(poses[: poses.rfind(b"\n", 0, len(poses) // 2) + 1])   # whole lines
    with pytest.raises(BuildError, match=r"poses\.txt: 2\d poses for 51 images .*truncated"):
        build(Kitti, path=str(d))
    (d / "poses.txt").write_bytes(poses)
    calib = (src / "calib.txt").read_bytes()
    (d / "calib.txt").write_bytes(calib[: len(calib) // 4])
    with pytest.raises(BuildError, match=r"calib\.txt:1: expected 12 numbers for P0.*truncated"):
        build(Kitti, path=str(d))
