"""Any camera: vkpose's mapping of a depth image of another size onto the model's input equals the
numpy reference (weights_converter/reference/camera_mapping.py) bit for bit, on a real Kinect frame,
a cropped-and-resized version of it and synthetic 848x480, 1280x720 and 320x240 frames; the poses
of mapped frames are those of the frames the network sees, in the original camera's frame. The
resize tests use the tiny parity model (its file records no input geometry, so it is resized
unchecked); the bundled window model searches whole frames at its trained focal length."""
import json
import os
import pathlib
import sys

import cv2
import numpy as np
import pytest

import vkpose

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
from weights_converter.reference import camera_mapping  # noqa: E402

EXAMPLE = REPO / "examples" / "ape"
TINY = REPO / "tests" / "data" / "tiny" / "model.vkpw"
KINECT = REPO / "tests" / "data" / "real" / "pcl_kinect_milk_scene" / "depth_mm.png"
KINECT_K = (525.0, 525.0, 319.5, 239.5)


@pytest.fixture(scope="module")
def est():
    return vkpose.Estimator(str(EXAMPLE / "model.vkpw"))


@pytest.fixture(scope="module")
def resizing():
    return vkpose.Estimator(str(TINY))


def example():
    k = json.loads((EXAMPLE / "camera.json").read_text())
    return cv2.imread(str(EXAMPLE / "depth.png"), cv2.IMREAD_UNCHANGED), (k["fx"], k["fy"], k["cx"], k["cy"])


def frames():
    kinect = cv2.imread(str(KINECT), cv2.IMREAD_UNCHANGED)
    crop = kinect[30:450, 20:620]  # 600x420, then stretched to 848x480 (another camera's shape)
    resized = cv2.resize(crop, (848, 480), interpolation=cv2.INTER_NEAREST)
    sx, sy = 848 / 600, 480 / 420
    resized_k = (525.0 * sx, 525.0 * sy, (319.5 - 20 + 0.5) * sx - 0.5, (239.5 - 30 + 0.5) * sy - 0.5)
    rng = np.random.default_rng(3)
    out = [("kinect 640x480", kinect, KINECT_K), ("kinect crop resized 848x480", resized, resized_k)]
    for w, h in ((848, 480), (1280, 720), (320, 240), (161, 119)):
        d = rng.integers(300, 1500, size=(h, w), dtype=np.uint16)
        d[rng.random((h, w)) < 0.2] = 0
        out.append((f"synthetic {w}x{h}", d, (0.9 * w, 0.9 * w, w / 2 - 0.3, h / 2 + 0.7)))
    return out


@pytest.mark.parametrize("name,depth,K", frames(), ids=lambda v: v if isinstance(v, str) else "")
def test_mapped_input_equals_the_reference(resizing, name, depth, K):
    W, H = resizing.input_size
    got_depth, got_k = resizing.model_input(depth, K)
    want_depth, want_k = camera_mapping.map_frame(depth, K, W, H)
    assert got_depth.shape == (H, W)
    np.testing.assert_array_equal(got_depth, want_depth)
    assert got_k == want_k  # float64, the same operations


def test_real_frame_pose_is_the_pose_of_the_reference_mapped_frame(resizing):
    W, H = resizing.input_size
    kinect = cv2.imread(str(KINECT), cv2.IMREAD_UNCHANGED)
    mapped, K = camera_mapping.map_frame(kinect, KINECT_K, W, H)
    want = resizing.estimate(np.ascontiguousarray(mapped), K)
    got = resizing.estimate(kinect, KINECT_K)
    for g, w in zip(got, want):
        assert g.found == w.found
        np.testing.assert_array_equal(g.R, w.R)
        np.testing.assert_array_equal(g.t, w.t)


def pose_close(got, want):
    assert want[0].found and got[0].found
    np.testing.assert_allclose(got[0].R, want[0].R, atol=1e-6)
    np.testing.assert_allclose(got[0].t, want[0].t, atol=1e-7)


def test_upscaled_camera_gives_the_original_pose(est):
    depth, (fx, fy, cx, cy) = example()
    want = est.estimate(depth, (fx, fy, cx, cy))
    # The same scene seen by a camera of twice the resolution (each pixel 2x2).
    big = np.repeat(np.repeat(depth, 2, axis=0), 2, axis=1)
    pose_close(est.estimate(big, (2 * fx, 2 * fy, (cx + 0.5) * 2 - 0.5, (cy + 0.5) * 2 - 0.5)), want)


def test_wider_camera_gives_the_original_pose(est):
    depth, (fx, fy, cx, cy) = example()
    want = est.estimate(depth, (fx, fy, cx, cy))
    # The frame inside a wider 16:9 image (853x480), the extra columns without measurement: the
    # proposals and windows move with it.
    wide = np.zeros((480, 853), np.uint16)
    wide[:, 106:746] = depth
    pose_close(est.estimate(wide, (fx, fy, cx + 106, cy)), want)


@pytest.fixture(scope="module")
def cropping():
    return vkpose.Estimator(str(EXAMPLE / "model.vkpw"), fit="crop")


@pytest.mark.parametrize("origin", [None, (0, 0), (37, 250), (480, 360)])
def test_crop_window_equals_the_reference(origin):
    est = vkpose.Estimator(str(EXAMPLE / "model.vkpw"), fit="crop", crop=origin)
    kinect = cv2.imread(str(KINECT), cv2.IMREAD_UNCHANGED)
    got_depth, got_k = est.model_input(kinect, KINECT_K)
    want_depth, want_k = camera_mapping.map_frame(kinect, KINECT_K, 160, 120, fit="crop", crop=origin)
    np.testing.assert_array_equal(got_depth, want_depth)
    assert got_k == want_k
    x0, y0 = origin or ((640 - 160) // 2, (480 - 120) // 2)
    np.testing.assert_array_equal(got_depth, kinect[y0:y0 + 120, x0:x0 + 160])


def test_unmappable_camera_is_a_clear_error(est, resizing, cropping):
    with pytest.raises(RuntimeError, match=r"the depth image is 100x200, the model takes 160x120: the 160x120 crop "
                                           r"window at \(-30, 40\) does not fit in the image"):
        cropping.estimate(np.full((200, 100), 800, np.uint16), (500, 500, 50, 100))
    with pytest.raises(RuntimeError, match="needs fit=\"crop\""):
        vkpose.Estimator(str(EXAMPLE / "model.vkpw"), crop=(1, 2))
    with pytest.raises(RuntimeError, match="the depth image is 60x40, the model takes 160x120: covering it needs an "
                                           "upscale by 3, at most 2 is allowed"):
        resizing.estimate(np.full((40, 60), 800, np.uint16), (500, 500, 30, 20))
    with pytest.raises(RuntimeError, match=r"the frame is 60x40 \(69x46 at the trained focal length\), smaller than "
                                           r"the model's 160x120 window"):
        est.estimate(np.full((40, 60), 800, np.uint16), (500, 500, 30, 20))
    with pytest.raises(RuntimeError, match=r"a focal length of fx 1000, fy 1000 px; it was trained at fx 572.41"):
        vkpose.Estimator(str(EXAMPLE / "model.vkpw"), fit="crop").estimate(np.full((480, 640), 800, np.uint16),
                                                                          (1000, 1000, 320, 240))
    with pytest.raises(ValueError, match="the depth image is 60x40, the model takes 160x120"):
        camera_mapping.map_frame(np.zeros((40, 60), np.uint16), (500, 500, 30, 20), 160, 120)


# Colour models (image_modality rgb): the tiny colour golden set that CTest makes (golden.tiny_rgb).
RGB_GOLDEN = pathlib.Path(os.environ.get("VKPOSE_GOLDEN_RGB_DIR", REPO / "build" / "golden" / "tiny_rgb"))


@pytest.fixture(scope="module")
def colour():
    if not (RGB_GOLDEN / "model.vkpw").exists():
        pytest.fail(f"{RGB_GOLDEN}: no colour golden set (ctest makes it in golden.tiny_rgb)")
    k = json.loads((RGB_GOLDEN / "camera.json").read_text())
    depth = cv2.imread(str(RGB_GOLDEN / "depth.png"), cv2.IMREAD_UNCHANGED)
    rgb = np.ascontiguousarray(cv2.imread(str(RGB_GOLDEN / "color.png"))[:, :, ::-1])
    return vkpose.Estimator(str(RGB_GOLDEN / "model.vkpw")), depth, rgb, (k["fx"], k["fy"], k["cx"], k["cy"])


@pytest.mark.parametrize("w,h", [(320, 240), (848, 480), (213, 120), (161, 119)])
def test_colour_is_mapped_with_the_depth_like_the_reference(colour, w, h):
    est, _, _, _ = colour
    W, H = est.input_size
    rng = np.random.default_rng(w * h)
    depth = rng.integers(300, 1500, size=(h, w), dtype=np.uint16)
    rgb = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
    f = 572.4114 / max(W / w, H / h)  # the focal length the model records, once resized
    K = (f, f, w / 2 - 0.3, h / 2 + 0.7)
    got_depth, got_k, got_rgb = est.model_input(depth, K, color=rgb)
    want_depth, want_k = camera_mapping.map_frame(depth, K, W, H)
    want_rgb, _ = camera_mapping.map_frame(rgb, K, W, H)
    np.testing.assert_array_equal(got_depth, want_depth)
    np.testing.assert_array_equal(got_rgb, want_rgb)
    assert got_k == want_k


def test_upscaled_colour_camera_gives_the_original_pose(colour):
    est, depth, rgb, (fx, fy, cx, cy) = colour
    assert est.color_input
    want = est.estimate(depth, (fx, fy, cx, cy), color=rgb)
    big = lambda a: np.ascontiguousarray(np.repeat(np.repeat(a, 2, axis=0), 2, axis=1))  # noqa: E731
    got = est.estimate(big(depth), (2 * fx, 2 * fy, (cx + 0.5) * 2 - 0.5, (cy + 0.5) * 2 - 0.5), color=big(rgb))
    pose_close(got, want)
    # The colour image matters: a mirrored one gives another pose (else this test proves nothing).
    other = est.estimate(big(depth), (2 * fx, 2 * fy, (cx + 0.5) * 2 - 0.5, (cy + 0.5) * 2 - 0.5),
                         color=big(np.ascontiguousarray(rgb[:, ::-1])))
    assert not np.allclose(other[0].t, want[0].t, atol=1e-6)


def test_colour_of_another_size_is_a_clear_error(colour):
    est, depth, rgb, K = colour
    with pytest.raises(RuntimeError, match=r"the colour image is 80x60, the depth image 160x120"):
        est.estimate(depth, K, color=np.ascontiguousarray(rgb[::2, ::2]))
    with pytest.raises(RuntimeError, match=r"color: expected a \(height, width, 3\) RGB array"):
        est.estimate(depth, K, color=np.zeros((120, 160), np.uint8))
    with pytest.raises(RuntimeError, match="was trained on colour images"):
        est.estimate(depth, K)
