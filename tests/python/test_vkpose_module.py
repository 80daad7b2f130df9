"""The Python module (build/python on PYTHONPATH) on the bundled example: the same pose as the
CLI (VKPOSE_CLI), both depth encodings, and its errors as Python exceptions."""
import gc
import json
import os
import pathlib
import subprocess
import sys
import threading

import cv2
import numpy as np
import pytest

import vkpose

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "ape"


def camera():
    k = json.loads((EXAMPLE / "camera.json").read_text())
    return k["fx"], k["fy"], k["cx"], k["cy"]


@pytest.fixture(scope="module")
def estimator():
    return vkpose.Estimator(str(EXAMPLE / "model.vkpw"))


@pytest.fixture(scope="module")
def depth():
    return cv2.imread(str(EXAMPLE / "depth.png"), cv2.IMREAD_UNCHANGED)


@pytest.fixture(scope="module")
def cli_objects():
    out = subprocess.run([os.environ["VKPOSE_CLI"], "estimate", "--model", str(EXAMPLE / "model.vkpw"),
                          "--depth", str(EXAMPLE / "depth.png"), "--camera", str(EXAMPLE / "camera.json")],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)["objects"]


def test_uint16_pose_equals_the_cli(estimator, depth, cli_objects):
    assert depth.dtype == np.uint16
    poses = estimator.estimate(depth, camera(), depth_scale_mm=1.0)
    assert [p.name for p in poses] == [o["name"] for o in cli_objects] == ["ape"]
    p, o = poses[0], cli_objects[0]
    assert p.found and o["found"]
    assert p.R.shape == (3, 3) and p.t.shape == (3,)
    # The CLI prints 9 significant digits: half a unit of the 9th is 5e-9 relative (for t's z
    # beyond 1 m that is more than 1e-9 absolute).
    np.testing.assert_allclose(p.R, np.array(o["R"]), rtol=0, atol=1e-8)
    np.testing.assert_allclose(p.t, np.array(o["t"]), rtol=5e-9, atol=1e-12)
    assert p.score == pytest.approx(o["score"], abs=1e-8)
    assert p.points == o["n_points"]


def test_float32_metres_equal_uint16(estimator, depth):
    want = estimator.estimate(depth, camera())
    metres = np.where(depth > 0, depth.astype(np.float32) * np.float32(0.001), np.float32(np.nan))
    got = estimator.estimate(metres, camera())
    np.testing.assert_array_equal(got[0].R, want[0].R)
    np.testing.assert_array_equal(got[0].t, want[0].t)
    # A non-contiguous view is copied, not misread.
    wide = np.zeros((depth.shape[0], depth.shape[1] * 2), np.uint16)
    wide[:, ::2] = depth
    np.testing.assert_array_equal(estimator.estimate(wide[:, ::2], camera())[0].t, want[0].t)


def test_threads_share_an_estimator(estimator, depth):
    want = estimator.estimate(depth, camera())[0].t
    results = []
    threads = [threading.Thread(target=lambda: results.append(estimator.estimate(depth, camera())[0].t)) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 2
    for r in results:
        np.testing.assert_array_equal(r, want)


def test_errors_are_exceptions_with_the_message(estimator, depth):
    with pytest.raises(RuntimeError, match="nope.vkpw"):
        vkpose.Estimator("nope.vkpw")
    with pytest.raises(RuntimeError, match="--precision|expected auto, fp32 or fp16"):
        vkpose.Estimator(str(EXAMPLE / "model.vkpw"), precision="fp8")
    with pytest.raises(RuntimeError, match="expected a uint16 array"):
        estimator.estimate(depth.astype(np.int32), camera())
    with pytest.raises(RuntimeError, match="depth_scale_mm: a float32 depth is in metres"):
        estimator.estimate(depth.astype(np.float32), camera(), depth_scale_mm=1.0)
    with pytest.raises(RuntimeError, match="the frame is 40x30, smaller than the model.s 160x120 window"):
        estimator.estimate(depth[:30, :40], camera())
    with pytest.raises(RuntimeError, match="focal"):
        estimator.estimate(depth, (0, 500, 80, 60))
    with pytest.raises(RuntimeError, match="does not fit the device's memory budget"):
        vkpose.Estimator(str(EXAMPLE / "model.vkpw"), device_memory_mib=1)


def test_fp16_storage_gives_the_fp32_pose(estimator, depth):
    # The network's own poses (refinement would take both to the same converged pose).
    half = vkpose.Estimator(str(EXAMPLE / "model.vkpw"), precision="fp16", refine="none")
    full = vkpose.Estimator(str(EXAMPLE / "model.vkpw"), precision="fp32", refine="none")
    a, b = full.estimate(depth, camera())[0], half.estimate(depth, camera())[0]
    assert a.found and b.found
    assert np.linalg.norm(a.t - b.t) < 2e-3  # metres
    assert not np.array_equal(a.t, b.t)  # it did run in fp16


def test_a_budget_that_fits_gives_the_same_pose(estimator, depth):
    lean = vkpose.Estimator(str(EXAMPLE / "model.vkpw"), device_memory_mib=64)
    want, got = estimator.estimate(depth, camera()), lean.estimate(depth, camera())
    np.testing.assert_array_equal(got[0].t, want[0].t)


def test_module_facts(estimator):
    assert vkpose.__version__.count(".") == 2
    assert estimator.input_size == (160, 120)
    assert estimator.objects == [(1, "ape")]


def test_a_collected_estimator_releases_its_device():
    gc.collect()
    before = vkpose.live_devices()
    est = vkpose.Estimator(str(EXAMPLE / "model.vkpw"))
    assert vkpose.live_devices() == before + 1
    del est
    gc.collect()
    assert vkpose.live_devices() == before


def test_four_estimators_in_four_threads(estimator, depth):
    want = estimator.estimate(depth, camera())
    results, errors = [None] * 4, []

    def run(k):
        try:
            results[k] = vkpose.Estimator(str(EXAMPLE / "model.vkpw")).estimate(depth, camera())
        except Exception as e:  # reported below, with the thread
            errors.append("thread %d: %r" % (k, e))

    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    for got in results:
        assert [p.found for p in got] == [p.found for p in want]
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a.R, b.R)
            np.testing.assert_array_equal(a.t, b.t)


@pytest.mark.parametrize("fault, error, says", [
    ("submit:2", "DeviceLost", "VK_ERROR_DEVICE_LOST"),
    ("wait:2", "DeviceTimeout", "did not finish within"),
    ("alloc:1", "OutOfDeviceMemory", "does not fit the device's memory budget"),
])
def test_device_faults_are_their_own_exceptions(fault, error, says):
    # A fresh interpreter: $VKPOSE_INJECT_FAULT is read once per process. The 1st submission and
    # wait are the weight upload's, the 2nd the first frame's.
    script = f"""
import cv2, vkpose
depth = cv2.imread({str(EXAMPLE / 'depth.png')!r}, cv2.IMREAD_UNCHANGED)
try:
    est = vkpose.Estimator({str(EXAMPLE / 'model.vkpw')!r})
    est.estimate(depth, {camera()!r})
except vkpose.{error} as e:
    assert isinstance(e, vkpose.DeviceError) and isinstance(e, RuntimeError)
    assert {says!r} in str(e), str(e)
    if "{error}" != "OutOfDeviceMemory":  # the estimator refuses every later frame
        try:
            est.estimate(depth, {camera()!r})
        except vkpose.{error} as again:
            assert "failed at an earlier frame" in str(again), str(again)
        else:
            raise SystemExit("a later frame ran")
    print("raised", type(e).__name__)
else:
    raise SystemExit("no {error}")
"""
    env = dict(os.environ, VKPOSE_INJECT_FAULT=fault)
    r = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "raised " + error in r.stdout


def test_a_bad_model_file_is_an_input_error():
    with pytest.raises(vkpose.InputError, match="README.md"):
        vkpose.Estimator(str(REPO / "README.md"))
