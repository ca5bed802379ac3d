"""Bad input raises Python exceptions with nbv's messages and never crashes the interpreter:
wrong shapes, dtypes, NaN, empty images, invalid objects, missing or malformed files."""
import math

import numpy as np
import pytest

import nbv
from conftest import run_nbv

NAN = float("nan")


def test_vectors_and_matrices():
    rig = nbv.StereoRig()
    with pytest.raises(ValueError, match=r"p_cam must have 2 entries .*\(3,\)"):
        nbv.project(rig, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="p_cam must be finite, got nan"):
        nbv.project(rig, [NAN, 2.0])
    with pytest.raises(ValueError, match="real numbers"):
        nbv.project(rig, ["a", "b"])
    with pytest.raises(ValueError, match="array of numbers, got None"):
        nbv.project(rig, None)
    with pytest.raises(ValueError, match=r"J_p_x must have shape \(2, 2\)"):
        nbv.cameraCovariance(np.zeros(4))
    with pytest.raises(ValueError, match="must be finite"):
        nbv.cameraCovariance(np.array([[1.0, math.inf], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="in front of the rig"):
        nbv.covarianceAt(rig, nbv.PixelNoise(), [0.0, -1.0])
    # float32, int and Fortran-ordered input are converted, not refused
    assert nbv.project(rig, np.array([0.1, 2.0], dtype=np.float32)).u_left > 0
    J = np.asfortranarray(np.array([[1.0, 2.0], [3.0, 4.0]]))
    assert np.array_equal(nbv.cameraCovariance(J, nbv.PixelNoise(1.0)), J @ J.T)


def test_triangulation_messages_are_nbvs():
    rig = nbv.StereoRig()
    with pytest.raises(ValueError, match=r"disparity -4 px <= 0 \(x_left 1, x_right 5\)"):
        nbv.triangulate(rig, 1.0, 5.0)
    with pytest.raises(ValueError, match="x_left must be finite"):
        nbv.triangulate(rig, NAN, 5.0)
    with pytest.raises(ValueError, match="beyond"):
        nbv.triangulate(rig, 1e300, 5.0)
    with pytest.raises(ValueError, match="u_left must be finite"):
        nbv.measureColumns(rig, nbv.PixelNoise(), (0, 0, 0), NAN, 1.0)
    with pytest.raises(ValueError, match="disparity"):
        nbv.measureColumns(rig, nbv.PixelNoise(), (0, 0, 0), 10.0, 20.0)
    with pytest.raises(ValueError, match=r"Pose2 or \(x, y, theta\)"):
        nbv.measureColumns(rig, nbv.PixelNoise(), (0, 0), 20.0, 10.0)
    with pytest.raises(ValueError, match="theta must be finite"):
        nbv.Pose2(0.0, 0.0, NAN)
    with pytest.raises(ValueError, match="pixel noise"):
        nbv.PixelNoise(0.0)


def test_invalid_rigs_and_options():
    bad = nbv.StereoRig()
    bad.focal_px = -1.0
    assert not bad.isValid()
    with pytest.raises(ValueError, match="rig: .*focal"):
        bad.check()
    for make in (lambda: nbv.KalmanFusion(bad), lambda: nbv.CellFusion(bad),
                 lambda: nbv.SubpixelFusionMap(bad), lambda: nbv.makeFusion("kalman", bad),
                 lambda: nbv.triangulate(bad, 20.0, 10.0)):
        with pytest.raises(ValueError, match="focal"):
            make()
    nan_rig = nbv.StereoRig()
    nan_rig.baseline_m = NAN
    with pytest.raises(ValueError):
        nbv.KalmanFusion(nan_rig)
    with pytest.raises(ValueError, match="cell margin"):
        nbv.CellFusion(nbv.StereoRig(), nbv.CellOptions(margin_px=-1.0))
    noise = nbv.DetectorNoise()
    noise.phi_bias = 2.0
    with pytest.raises(ValueError, match="detector noise"):
        nbv.SubpixelFusionMap(nbv.StereoRig(), noise)
    with pytest.raises(ValueError, match="unknown fusion 'kalmann'"):
        nbv.makeFusion("kalmann")
    with pytest.raises(ValueError, match="unknown method"):
        nbv.makePlanner("best")
    o = nbv.PlannerOptions()
    o.step_m = -1.0
    with pytest.raises(ValueError, match="step"):
        nbv.makePlanner(nbv.Method.Centroid, o)
    d = nbv.DetectorOptions()
    d.family = "tag99h99"
    with pytest.raises(ValueError, match="tag99h99"):
        nbv.AprilTagDetector(d)
    d = nbv.DetectorOptions()
    d.threads = 10**6
    with pytest.raises(ValueError, match=r"threads must be in \[1, 64\]"):
        nbv.AprilTagDetector(d)


def test_fusion_and_planner_inputs():
    f = nbv.KalmanFusion()
    m = nbv.StereoMeasurement()
    m.u_left = NAN
    with pytest.raises(ValueError, match="u_left must be finite"):
        f.update(1, nbv.Observation((0, 0, 0), m))
    with pytest.raises(ValueError, match=r"x_G must have 2 entries"):
        m.x_G = [1.0]
    planner = nbv.makePlanner("centroid")
    with pytest.raises(ValueError, match="at least one estimate"):
        planner.plan((0, 0, 0), [])
    with pytest.raises(ValueError, match="at least one estimate"):
        planner.plan((0, 0, 0), f)
    with pytest.raises(ValueError, match="positive definite"):
        planner.plan((0, 0, 0), [nbv.TargetEstimate([1.0, 0.0], np.zeros((2, 2)))])
    with pytest.raises(ValueError, match="cov must be finite"):
        nbv.TargetEstimate([1.0, 0.0], [[NAN, 0], [0, 1]])


def test_images():
    det = nbv.AprilTagDetector()
    with pytest.raises(ValueError, match="dtype uint8"):
        det.detect(np.zeros((100, 100), dtype=np.float32))
    with pytest.raises(ValueError, match="dtype uint8"):
        det.detect(np.zeros((100, 100), dtype=np.uint16))
    with pytest.raises(ValueError, match="is empty"):
        det.detect(np.zeros((0, 100), dtype=np.uint8))
    with pytest.raises(ValueError, match="shape"):
        det.detect(np.zeros((10, 10, 2), dtype=np.uint8))
    with pytest.raises(ValueError, match="shape"):
        det.detect(np.zeros(100, dtype=np.uint8))
    with pytest.raises(ValueError, match="below the detector's minimum of 16 px"):
        det.detect(np.zeros((2, 2), dtype=np.uint8))
    with pytest.raises(ValueError, match="numpy array"):
        det.detect([[1, 2], [3, 4]])
    # a non-contiguous view is copied, not misread
    big = np.zeros((200, 400), dtype=np.uint8)
    assert det.detect(big[:, ::2]) == []
    rig = nbv.RigFile(nbv.StereoRig())
    with pytest.raises(ValueError, match="same shape"):
        nbv.detectStereoPair(np.zeros((768, 1024), np.uint8), np.zeros((768, 1000), np.uint8), rig)
    with pytest.raises(ValueError, match="1024x768"):
        nbv.detectStereoPair(np.zeros((50, 60), np.uint8), np.zeros((50, 60), np.uint8), rig)


def test_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        nbv.loadRigFile(tmp_path / "missing.yaml")
    with pytest.raises(FileNotFoundError):
        nbv.loadScene(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("%YAML:1.0\nimage_width: 1024\nfocal_px: [\n")
    with pytest.raises(ValueError) as e:
        nbv.loadRigFile(bad)
    # the same message as the nbv executable's (a file it cannot use: exit 1, its one class)
    cli = run_nbv("detect", bad, bad, "--rig", bad, check=False)
    assert cli.returncode == 1 and str(e.value) in cli.stderr
    scene = tmp_path / "scene.yaml"
    scene.write_text("%YAML:1.0\nname: x\ntags: 3\n")
    with pytest.raises(ValueError, match="scene.yaml"):
        nbv.loadScene(scene)
    with pytest.raises(OSError):
        nbv.saveRigFile(tmp_path / "no" / "such" / "dir" / "rig.yaml", nbv.RigFile())
    with pytest.raises(FileNotFoundError):
        nbv.readDetectionImage(tmp_path / "none.png")


def test_jobs_refuse_bad_values(tmp_path, default_scene):
    with pytest.raises(ValueError, match="steps: the number of frames must be >= 1, got 0"):
        nbv.run(default_scene, steps=0, out=tmp_path / "a")
    with pytest.raises(ValueError, match="method: unknown 'best'"):
        nbv.run(default_scene, steps=5, out=tmp_path / "a", method="best")
    with pytest.raises(ValueError, match="give pixels='subpixel'"):
        nbv.run(default_scene, steps=5, out=tmp_path / "a", pixels="integer")
    with pytest.raises(ValueError, match="step_mm"):
        nbv.run(default_scene, steps=5, out=tmp_path / "a", step_mm=float("nan"))
    with pytest.raises(TypeError, match="unexpected keyword argument 'methd'"):
        nbv.run(default_scene, steps=5, out=tmp_path / "a", methd="centroid")
    with pytest.raises(ValueError, match="out: give the output folder"):
        nbv.run(default_scene, steps=5)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x.txt").write_text("x")
    with pytest.raises(FileExistsError, match="force=True"):
        nbv.run(default_scene, steps=5, out=tmp_path / "full")
    with pytest.raises(ValueError, match="the number of trials must be >= 1, got 0"):
        nbv.simulate(trials=0)
    with pytest.raises(ValueError, match="subpixel needs detected columns"):
        nbv.simulate(trials=1, fusions="subpixel")
    with pytest.raises(ValueError, match="the number of scenes must be >= 1"):
        nbv.study(tmp_path / "s", scenes=0)
    with pytest.raises(ValueError, match="fusions: "):
        nbv.study(tmp_path / "s", fusions="kalman,nope")
