"""Rig files (every format `nbv rig` reads), scenes, the renderer and the detector on numpy images
(tags, columns, rejections with their reasons), against the nbv executable's outputs."""
from pathlib import Path

import numpy as np
import pytest

import nbv
from conftest import SOURCE, run_nbv

CAMCHAIN = SOURCE / "tests" / "fuzz" / "corpus" / "rig" / "seed_kalibr_camchain.yaml"


def rig_tuple(r):
    return (r.image_width, r.image_height, r.focal_px, r.cx, r.cy, r.baseline_m)


def test_rig_of_another_tool_as_nbv_rig_reads_it(tmp_path):
    run_nbv("rig", CAMCHAIN, "--out", tmp_path / "rig.yaml")
    written = nbv.loadRigFile(tmp_path / "rig.yaml")
    rf, info = nbv.readRig(CAMCHAIN)
    assert info.format == "Kalibr camchain" and str(CAMCHAIN) in info.files[0]
    assert rig_tuple(rf.rig) == rig_tuple(written.rig)
    assert rf.hasModel and rf.canRectify and rf.distortion == "radtan"
    # loadRigFile takes any format too
    assert rig_tuple(nbv.loadRigFile(CAMCHAIN).rig) == rig_tuple(rf.rig)
    with pytest.raises(ValueError, match="image_size"):
        nbv.readRig(CAMCHAIN, image_size=(0, 480))
    with pytest.raises(ValueError, match="must be >= 0"):
        nbv.readRig(CAMCHAIN, baseline_units_m=-1.0)
    # the folder and pair forms of a spec, as nbv rig takes them
    folder = tmp_path / "folder"
    folder.mkdir()
    nbv.saveRigFile(folder / "rig.yaml", rf)
    assert rig_tuple(nbv.readRig(folder)[0].rig) == rig_tuple(rf.rig)
    nbv.saveRigFile(tmp_path / "again.yaml", rf)
    assert rig_tuple(nbv.loadRigFile(tmp_path / "again.yaml").rig) == rig_tuple(rf.rig)


def test_scene_file(default_scene, tmp_path):
    s = nbv.loadScene(default_scene)
    assert len(s.tags) == 4 and s.family == "tag36h11"
    assert set(s.truth()) == {t.id for t in s.tags}
    nbv.saveScene(tmp_path / "s.yaml", s)
    t = nbv.loadScene(tmp_path / "s.yaml")
    assert [x.position.tolist() for x in t.tags] == [x.position.tolist() for x in s.tags]
    r = nbv.randomScene(n_targets=5, seed=3)
    assert len(r.tags) == 5


def test_render_equals_nbv_render(tmp_path, default_scene):
    pose = "-1.4,0.05,0.1"
    run_nbv("render", "--scene", default_scene, "--pose", pose, "--out", tmp_path)
    scene = nbv.loadScene(default_scene)
    left, right = nbv.render(scene, [-1.4, 0.05, 0.1])
    assert left.dtype == np.uint8 and left.shape == (768, 1024)
    assert np.array_equal(left, nbv.readDetectionImage(tmp_path / "left.png"))
    assert np.array_equal(right, nbv.readDetectionImage(tmp_path / "right.png"))
    stereo = nbv.StereoRenderer(scene)
    l2, r2 = stereo.render(nbv.Pose2(-1.4, 0.05, 0.1))
    assert np.array_equal(l2, left) and np.array_equal(r2, right)
    eye = nbv.CameraRenderer(scene)
    windows = [(100, 200, 64, 48), (500, 300, 80, 90)]
    w = eye.renderWindows((-1.4, 0.05, 0.1), nbv.Eye.Left, windows)
    for x, y, ww, hh in windows:
        assert np.array_equal(w[y:y + hh, x:x + ww], left[y:y + hh, x:x + ww])
    buf = np.full((768, 1024), 7, np.uint8)
    assert eye.render((-1.4, 0.05, 0.1), nbv.Eye.Right, out=buf) is buf
    assert np.array_equal(buf, right)
    assert eye.renderWindows((-1.4, 0.05, 0.1), nbv.Eye.Left, windows, out=buf) is buf
    assert np.array_equal(buf, w)
    with pytest.raises(ValueError, match=r"shape \(768, 1024\)"):
        eye.render((0, 0, 0), nbv.Eye.Left, out=np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="dtype uint8"):
        eye.render((0, 0, 0), nbv.Eye.Left, out=np.zeros((768, 1024)))
    mask = np.ones_like(w, dtype=bool)
    for x, y, ww, hh in windows:
        mask[y:y + hh, x:x + ww] = False
    assert not w[mask].any()


@pytest.fixture(scope="module")
def pair():
    scene = nbv.loadScene(str(SOURCE / "data" / "scenes" / "default.yaml"))
    left, right = nbv.render(scene)
    return scene, left, right


def test_detector_and_association(pair):
    scene, left, right = pair
    det = nbv.AprilTagDetector(nbv.DetectorOptions())
    dl, dr = det.detect(left), det.detect(right)
    assert sorted(d.id for d in dl) == sorted(t.id for t in scene.tags)
    for d in dl:
        assert d.corners.shape == (4, 2) and d.decision_margin > 30
        assert np.all(d.corners.min(axis=0) <= d.centre) and np.all(d.centre <= d.corners.max(axis=0))
    res = nbv.associate(dl, dr, scene.rig, nbv.PixelNoise(), scene.start)
    assert [m.id for m in res.measurements] == sorted(d.id for d in dl) and not res.rejections
    for m in res.measurements:
        true = scene.truth()[m.id]
        assert np.linalg.norm(m.m.x_G - true) < 0.1  # integer pixels at 1.5 m, b = 5 cm
        assert (m.m.u_left, m.m.u_right) == (m.left.centre[0], m.right.centre[0])
    same = nbv.measureStereoPair(det, left, right, scene.rig, nbv.PixelNoise(), scene.start)
    assert [m.m.x_G.tolist() for m in same.measurements] == [m.m.x_G.tolist() for m in res.measurements]
    # BGR images are converted to grey, as the C++ detector does
    bgr = np.repeat(left[:, :, None], 3, axis=2)
    assert [d.centre.tolist() for d in det.detect(bgr)] == [d.centre.tolist() for d in dl]


def test_rejections_and_their_reasons(pair):
    scene, left, right = pair
    rig = nbv.RigFile(scene.rig)
    blank = np.full_like(right, 128)
    p = nbv.detectStereoPair(left, blank, rig)
    assert not p.tags
    assert {r.reason for r in p.rejections} == {nbv.RejectReason.OneImageOnly}
    assert {r.reason_name for r in p.rejections} == {"one_image_only"}
    assert all(r.detail for r in p.rejections)
    swapped = nbv.detectStereoPair(right, left, rig)
    assert {nbv.toString(r.reason) for r in swapped.rejections} == {"non_positive_disparity"}
    o = nbv.PairDetectionOptions()
    o.known_ids = [0, 1]
    known = nbv.detectStereoPair(left, right, rig, o)
    assert [t.measurement.id for t in known.tags] == [0, 1]
    assert {r.reason_name for r in known.rejections} == {"unknown_id"}
    # the caller's own detector feeds nbv's association and triangulation
    mine_l = [nbv.TagDetection(9, [600.3, 384.0]), nbv.TagDetection(9, [600.9, 384.0])]
    res = nbv.associate(mine_l, [nbv.TagDetection(9, [590.2, 384.0])], scene.rig)
    assert [r.reason_name for r in res.rejections] == ["duplicate_id"]
    res = nbv.associate([mine_l[0]], [nbv.TagDetection(9, [590.2, 384.0])], scene.rig)
    assert res.measurements[0].m.x_left == nbv.quantize(600.3) - scene.rig.cx
