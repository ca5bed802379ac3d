"""The rig, poses, triangulation (eq. 1) and its covariance (eq. 7): numbers equal to the C++
ones (`nbv detect --json` computes them for a rendered pair) and to the equations."""
import math

import numpy as np
import pytest

import nbv
from conftest import run_json, run_nbv


def test_rig_defaults_are_the_papers():
    rig = nbv.StereoRig()
    assert (rig.image_width, rig.image_height) == (1024, 768)
    assert rig.focal_px == 512.0 / math.tan(35.0 * math.pi / 180.0)
    assert (rig.cx, rig.cy, rig.baseline_m) == (512.0, 384.0, 0.05)
    assert rig.isValid()
    assert rig.alpha() == 0.5 * 1024 / rig.focal_px
    assert rig.fovApexDepth() == 0.05 / (2 * rig.alpha())


def test_pose_frames_and_wrapping():
    p = nbv.Pose2(1.0, 2.0, 3 * math.pi)
    assert p.theta == pytest.approx(math.pi)
    assert -math.pi < p.theta <= math.pi
    R = nbv.rotationCtoG(0.3)
    s, c = math.sin(0.3), math.cos(0.3)
    assert np.array_equal(R, [[s, c], [-c, s]])
    q = nbv.Pose2(0.5, -1.0, 0.3)
    x = q.toGlobal([0.1, 2.0])
    assert np.allclose(q.toCamera(x), [0.1, 2.0], atol=1e-15)
    assert tuple(q) == (0.5, -1.0, q.theta) and q.theta == pytest.approx(0.3, abs=1e-15)


def test_quantize_and_project():
    assert nbv.quantize(10.2) == 10.5
    assert nbv.quantize(-0.1) == -0.5
    rig = nbv.StereoRig()
    u_l, u_r = nbv.project(rig, [0.1, 2.0])
    f, b, cx = rig.focal_px, rig.baseline_m, rig.cx
    assert u_l == f * (0.1 + b / 2) / 2.0 + cx
    assert u_r == f * (0.1 - b / 2) / 2.0 + cx
    assert nbv.inCommonView(rig, [0.0, 2.0])
    assert not nbv.inCommonView(rig, [5.0, 1.0])


def test_triangulate_is_eq_1_and_its_jacobian():
    rig = nbv.StereoRig()
    x_l, x_r = 20.5, 3.5
    p, J = nbv.triangulate(rig, x_l, x_r)
    b, f, d = rig.baseline_m, rig.focal_px, x_l - x_r
    assert np.allclose(p, [b * (x_l + x_r) / (2 * d), b * f / d], rtol=1e-15, atol=0)
    assert np.allclose(J, b / d**2 * np.array([[-x_r, x_l], [-f, f]]), rtol=1e-15, atol=0)
    U = nbv.cameraCovariance(J, nbv.PixelNoise(0.25))
    Q = np.diag([0.25**2, 0.25**2])
    assert np.allclose(U, J @ Q @ J.T, rtol=1e-14, atol=0)
    assert np.array_equal(U, U.T)
    # covarianceAt(p) is the same covariance written as a function of p
    assert np.allclose(nbv.covarianceAt(rig, nbv.PixelNoise(), p), U, rtol=1e-12, atol=0)


def test_measure_columns_is_the_global_measurement():
    rig, noise = nbv.StereoRig(), nbv.PixelNoise()
    pose = nbv.Pose2(0.2, -0.1, 0.4)
    m = nbv.measureColumns(rig, noise, pose, 530.7, 511.2)
    assert (m.u_left, m.u_right) == (530.7, 511.2)
    assert m.x_left == nbv.quantize(530.7) - rig.cx and m.x_right == nbv.quantize(511.2) - rig.cx
    p, J = nbv.triangulate(rig, m.x_left, m.x_right)
    assert np.array_equal(m.p_cam, p)
    R = pose.R_CtoG()
    assert np.allclose(m.x_G, R @ p + pose.r, rtol=1e-15, atol=1e-17)
    assert np.allclose(m.U_G, R @ nbv.cameraCovariance(J, noise) @ R.T, rtol=1e-12, atol=1e-20)


def test_measurement_equals_nbv_detect(tmp_path, default_scene):
    """`nbv detect --json` on a rendered pair: nbv.detectStereoPair finds the same tags with the
    same columns, and each fusion's rig-frame estimate after the one observation is the same to
    the bit; the kalman one is measureColumns' x_G and U_G from the rig frame's pose. The
    library's default considers no calibration uncertainty, nbv detect's the stated one: the
    command is asked for none, to compare the same computation."""
    run_nbv("render", "--scene", default_scene, "--out", tmp_path / "pair")
    scene = nbv.loadScene(default_scene)
    nbv.saveRigFile(tmp_path / "rig.yaml", nbv.RigFile(scene.rig))
    out = run_json("detect", tmp_path / "pair" / "left.png", tmp_path / "pair" / "right.png",
                   "--rig", tmp_path / "rig.yaml", "--json", "--calibration-sd", "none")
    left = nbv.readDetectionImage(tmp_path / "pair" / "left.png")
    right = nbv.readDetectionImage(tmp_path / "pair" / "right.png")
    rig = nbv.loadRigFile(tmp_path / "rig.yaml")
    p = nbv.detectStereoPair(left, right, rig)
    assert len(p.tags) == len(out["tags"]) == 4
    assert len(p.detections_left) == out["detections"]["left"]
    for tag, ref in zip(p.tags, out["tags"]):
        m = tag.measurement
        assert m.id == ref["id"]
        assert m.left.centre.tolist() == [ref["left"]["u"], ref["left"]["v"]]
        assert m.right.centre.tolist() == [ref["right"]["u"], ref["right"]["v"]]
        assert m.left.corners.tolist() == ref["left"]["corners"]
        assert m.left.decision_margin == ref["left"]["margin"]
        assert (m.m.x_left, m.m.x_right) == (ref["x_left"], ref["x_right"])
        assert set(nbv.toString(f) for f in tag.fused) == set(ref["fusions"])
        for f, e in tag.fused.items():
            r = ref["fusions"][nbv.toString(f)]
            assert e.mean.tolist() == [r["x"], r["z"]], f
            assert e.cov.tolist() == r["cov"], f
        # the same measurement through the measurement path alone
        mc = nbv.measureColumns(rig.rig, nbv.PixelNoise(), nbv.rigFramePose(), m.left.centre[0],
                                m.right.centre[0])
        k = ref["fusions"]["kalman"]
        assert mc.x_G.tolist() == [k["x"], k["z"]]
        assert mc.U_G.tolist() == k["cov"]
    assert [r.reason_name for r in p.rejections] == [r["reason"] for r in out["rejected"]]
