"""Each fusion (create, update, estimate, covariance, the cells' set) and the planner (one step:
the next best view and the flow's pose, each method), against the equations and, to the bit,
against what `nbv run` computed: its observations.csv fed to the Python fusions gives its
estimates, and the Python planner fed those gives its trajectory."""
import math

import numpy as np
import pytest

import nbv
from conftest import read_csv, run_nbv


def exact_observation(rig, pose, target):
    """The point simulator's observation: the true target's continuous columns."""
    u_l, u_r = nbv.project(rig, pose.toCamera(target))
    return nbv.Observation(pose, nbv.measureColumns(rig, nbv.PixelNoise(), pose, u_l, u_r))


POSES = [nbv.Pose2(-1.5 + 0.02 * k, 0.01 * k, 0.02 * k) for k in range(6)]
TARGET = np.array([0.1, 0.05])


def test_kalman_is_eq_3_to_6():
    rig = nbv.StereoRig()
    f = nbv.KalmanFusion(rig, nbv.PixelNoise())
    assert f.kind() == nbv.Fusion.Kalman and f.empty()
    prior = None
    for pose in POSES:
        obs = exact_observation(rig, pose, TARGET)
        e = f.update(7, obs)
        if prior is None:
            assert e.mean.tolist() == obs.m.x_G.tolist() and e.cov.tolist() == obs.m.U_G.tolist()
            expected = e
        else:
            expected = nbv.fuse(prior, obs.m.x_G, obs.m.U_G)
            assert e.mean.tolist() == expected.mean.tolist()
            assert e.cov.tolist() == expected.cov.tolist()
            info = nbv.fusedCovariance(prior.cov, obs.m.U_G)
            assert np.allclose(e.cov, info, rtol=1e-9, atol=0)
            assert np.trace(e.cov) <= np.trace(prior.cov)
        prior = expected
    assert f.size() == len(f) == 1 and f.ids() == [7]
    assert f.estimate(7).tolist() == f.find(7).mean.tolist()
    assert f.covariance(7).tolist() == f.find(7).cov.tolist()
    assert f.find(8) is None and f.setOf(7) is None
    with pytest.raises(KeyError):
        f.estimate(8)
    P = f.predictCovariance(7, POSES[-1])
    assert np.trace(P) < np.trace(f.covariance(7))


def test_cells_hold_the_truth_and_give_their_vertices():
    rig = nbv.StereoRig()
    f = nbv.CellFusion(rig, nbv.CellOptions(margin_px=0.0))
    for pose in POSES:
        e = f.update(3, exact_observation(rig, pose, TARGET))
    s = f.setOf(3)
    assert s.contains(TARGET)
    poly = s.polygon
    assert poly.ndim == 2 and poly.shape[1] == 2 and poly.shape[0] >= 3
    x, y = poly[:, 0], poly[:, 1]
    shoelace = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert shoelace > 0  # counter-clockwise
    assert shoelace == pytest.approx(s.area_m2, rel=1e-9)
    assert np.allclose(e.mean, poly.mean(axis=0), atol=np.sqrt(s.area_m2))  # inside the set
    assert e.updates == len(POSES)
    same = nbv.makeFusion(nbv.Fusion.Cells, rig, nbv.CellOptions(0.0))
    assert isinstance(same, nbv.CellFusion)


def test_subpixel_refuses_what_it_cannot_use():
    rig = nbv.StereoRig()
    f = nbv.SubpixelFusionMap(rig, nbv.DetectorNoise())
    m = nbv.StereoMeasurement()
    m.u_left, m.u_right = 500.2, 510.7  # disparity < 0 at the first observation
    e = f.update(1, nbv.Observation(POSES[0], m, 0))
    assert e.updates == 0 and f.rejected() == 1 and f.lastRejection() != ""
    assert f.find(1) is None
    for k, pose in enumerate(POSES):
        e = f.update(1, nbv.Observation(pose, exact_observation(rig, pose, TARGET).m, k))
    assert e.updates == len(POSES) and np.linalg.norm(e.mean - TARGET) < 1e-3


@pytest.mark.parametrize("method", ["supremum", "centroid", "circle", "straight", "oracle"])
def test_planner_one_step(method):
    rig = nbv.StereoRig()
    f = nbv.KalmanFusion(rig)
    pose = nbv.Pose2(-1.5, 0.0, 0.0)
    for i, t in enumerate([[0.1, 0.05], [-0.2, 0.3], [0.3, -0.25]]):
        f.update(i, exact_observation(rig, pose, np.array(t)))
    options = nbv.PlannerOptions()
    planner = nbv.makePlanner(method, options)
    r = planner.plan(pose, f.estimateList(), f)
    assert r.travel_m <= options.step_m * (1 + 1e-9)
    assert np.linalg.norm(r.pose.r - pose.r) == pytest.approx(r.travel_m, abs=1e-15)
    if method in ("supremum", "centroid"):
        assert r.predicted_trace > 0 and np.all(np.isfinite(r.p_nbv))
        assert r.min_g > 0
    # the same decision from a fresh planner, with the estimates taken from the fusion
    again = nbv.makePlanner(nbv.Method(method), options).plan(pose, f)
    assert tuple(again.pose) == tuple(r.pose)


def test_next_best_view_is_a_step_down_the_gradient():
    rig, noise = nbv.StereoRig(), nbv.PixelNoise()
    prior = np.diag([1e-4, 4e-4])
    R = nbv.rotationCtoG(0.0)
    p = np.array([0.1, 1.5])
    h, grad = nbv.fusedTrace(rig, noise, prior, R, p)
    q = nbv.nextBestView(rig, noise, prior, R, p, 1e-4)
    assert np.linalg.norm(q - p) == pytest.approx(1e-4, rel=1e-9)
    assert np.allclose((p - q) / 1e-4, grad / np.linalg.norm(grad), atol=1e-12)
    assert nbv.fusedTrace(rig, noise, prior, R, q)[0] < h


def _floats(row, keys):
    return [float(row[k]) for k in keys]


@pytest.mark.parametrize("fusion", ["kalman", "cells", "subpixel"])
def test_fusions_and_planner_reproduce_nbv_run(tmp_path, default_scene, fusion):
    """nbv run drives with `fusion` for 40 frames; its observations fed to nbv's fusions from
    Python give its estimates to the bit, and the planner its poses and next best views."""
    out = tmp_path / "run"
    run_nbv("run", "--scene", default_scene, "--steps", 40, "--fusion", fusion, "--out", out,
            "--quiet")
    scene = nbv.loadScene(default_scene)
    opts = nbv.sessionOptions(scene, tmp_path / "unused", fusion=fusion)
    kinds = [nbv.Fusion.Kalman, nbv.Fusion.Cells, nbv.Fusion.Subpixel]
    fusions = {k: nbv.makeFusion(k, opts.rig, opts.cells, opts.detector_noise, opts.noise)
               for k in kinds}
    driving = fusions[nbv.Fusion(fusion)]
    planner_options = opts.planner
    planner_options.rig, planner_options.noise = opts.rig, opts.noise
    planner = nbv.makePlanner(opts.method, planner_options)
    rows = read_csv(out / "observations.csv")
    traj = read_csv(out / "trajectory.csv")
    assert len(traj) == 40 and len(rows) > 100
    for k, t in enumerate(traj):
        pose = nbv.Pose2(*_floats(t, ["x", "y", "theta"]))
        for r in (r for r in rows if int(r["frame"]) == k):
            assert _floats(r, ["cam_x", "cam_y", "cam_theta"]) == list(pose)
            m = nbv.measureColumns(opts.rig, opts.noise, pose, float(r["u_left"]),
                                   float(r["u_right"]))
            assert [m.x_left, m.x_right] == _floats(r, ["x_left", "x_right"])
            obs = nbv.Observation(pose, m, k)
            for f in fusions.values():
                f.update(int(r["tag_id"]), obs)
            e = driving.find(int(r["tag_id"]))
            assert e is not None
            assert e.mean.tolist() == _floats(r, ["est_x", "est_y"])
            assert [e.cov[0, 0], e.cov[0, 1], e.cov[1, 1]] == _floats(
                r, ["cov_xx", "cov_xy", "cov_yy"])
        if driving.empty():
            assert t["p_x"] == ""
            continue
        plan = planner.plan(pose, driving)
        assert [plan.p_nbv[0], plan.p_nbv[1], plan.predicted_trace] == _floats(
            t, ["p_x", "p_z", "objective"])
        if k + 1 < len(traj):
            assert list(plan.pose) == _floats(traj[k + 1], ["x", "y", "theta"])
