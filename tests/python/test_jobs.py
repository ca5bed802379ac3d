"""Whole jobs from Python: nbv.run, a Python loop over the library (render, detect, fuse, plan),
nbv.study and nbv.simulate give what `nbv run`, `nbv study` and `nbv simulate` give: the same
files, byte for byte, but for the wall times."""
import json
from pathlib import Path

import numpy as np
import pytest

import nbv
import nbv_loop
from conftest import read_csv, run_nbv

TIMES = {"loop", "render_and_detect", "overhead_fraction"}


def without_times(x):
    """A JSON value without its wall times (the only thing two equal runs differ in)."""
    if isinstance(x, dict):
        return {k: without_times(v) for k, v in x.items()
                if "second" not in k and k not in TIMES}
    if isinstance(x, list):
        return [without_times(v) for v in x]
    return x


def same_json(a, b):
    assert without_times(json.loads(Path(a).read_text())) == without_times(
        json.loads(Path(b).read_text()))


def same_csv_but(a, b, column):
    ra, rb = read_csv(a), read_csv(b)
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb):
        x.pop(column), y.pop(column)
        assert x == y


@pytest.fixture(scope="module")
def nbv_run(tmp_path_factory):
    """`nbv run` on the default scene, 30 frames (its defaults: centroid, subpixel fusion)."""
    out = tmp_path_factory.mktemp("cli") / "run"
    scene = Path(__file__).resolve().parents[2] / "data" / "scenes" / "default.yaml"
    run_nbv("run", "--scene", scene, "--steps", 30, "--out", out, "--quiet")
    return scene, out


def test_run_equals_nbv_run(nbv_run, tmp_path):
    scene, ref = nbv_run
    r = nbv.run(str(scene), steps=30, out=tmp_path / "py")
    for f in ("observations.csv", "trajectory.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (ref / f).read_bytes(), f
    same_json(tmp_path / "py" / "summary.json", ref / "summary.json")
    assert r.frames == 30 and not r.stopped and r.fps > 0
    assert r.out_dir == str(tmp_path / "py")
    assert set(r.files) == {"summary", "observations", "trajectory"}
    assert r.summary["frames"] == 30
    assert r.fusion == nbv.Fusion.Subpixel and r.targets_localized == 4
    assert set(r.fusions) == {nbv.Fusion.Kalman, nbv.Fusion.Cells, nbv.Fusion.Subpixel}
    assert set(r.sets) == set(r.truth) == {0, 1, 2, 3}
    # the final estimates are the last rows of observations.csv
    last = {int(row["tag_id"]): row for row in read_csv(ref / "observations.csv")}
    for i, e in r.estimates.items():
        assert e.mean.tolist() == [float(last[i]["est_x"]), float(last[i]["est_y"])]
    assert r.distance_m == r.summary["distance_m"]


def test_run_with_options_equals_nbv_run(tmp_path, default_scene):
    args = dict(method="supremum", fusion="cells", pixels="integer", prediction="fusion",
                flow="constant", step_mm=0.2)
    run_nbv("run", "--scene", default_scene, "--steps", 20, "--out", tmp_path / "cli", "--quiet",
            "--method", "supremum", "--fusion", "cells", "--pixels", "integer", "--prediction",
            "fusion", "--flow", "constant", "--step-mm", 0.2)
    r = nbv.run(default_scene, steps=20, out=tmp_path / "py", **args)
    for f in ("observations.csv", "trajectory.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert r.fusion == nbv.Fusion.Cells and nbv.Fusion.Subpixel not in r.fusions


def test_python_loop_equals_nbv_run(nbv_run, tmp_path):
    """The short closed loop written in Python (nbv_loop.py: the renderer's windows, the
    trackers, Session.processFrame) writes the observations and trajectory of nbv run."""
    scene, ref = nbv_run
    for parallel in (True, False):
        out = tmp_path / ("par" if parallel else "seq")
        session, fps = nbv_loop.python_loop(str(scene), 30, out, parallel_eyes=parallel)
        for f in ("observations.csv", "trajectory.csv"):
            assert (out / f).read_bytes() == (ref / f).read_bytes(), (f, parallel)
        assert session.frames() == 30 and fps > 0
        assert session.fullDetections() >= 2  # both eyes' first frame
        assert session.windowDetections() > 0  # then the trackers' windows
        assert session.fusion(nbv.Fusion.Cells).setOf(0) is not None
        assert session.fusion().kind() == nbv.Fusion.Subpixel


def test_session_checks_its_input(tmp_path, default_scene):
    scene = nbv.loadScene(default_scene)
    s = nbv.Session(nbv.sessionOptions(scene, tmp_path / "s"))
    with pytest.raises(ValueError, match="rig's size 1024x768"):
        s.detectEye(nbv.Eye.Left, np.zeros((10, 10), np.uint8))
    img = np.zeros((768, 1024), np.uint8)
    with pytest.raises(ValueError, match="frame must be >= 0"):
        s.processFrame(-1, scene.start, img, img, [], [])
    rep = s.processFrame(0, scene.start, img, img, [], [])
    assert not rep.planned and tuple(rep.plan.pose) == tuple(scene.start)
    bad = nbv.sessionOptions(scene, tmp_path / "t")
    bad.rig.focal_px = float("nan")
    with pytest.raises(ValueError):
        nbv.Session(bad)


def test_study_equals_nbv_study(tmp_path):
    args = ["--scenes", 1, "--steps", 5, "--methods", "centroid,straight", "--fusions", "kalman",
            "--threads", 1]
    run_nbv("study", *args, "--out", tmp_path / "cli", "--quiet")
    s = nbv.study(tmp_path / "py", scenes=1, steps=5, methods=["centroid", nbv.Method.Straight],
                  fusions="kalman", threads=1)
    for f in sorted((tmp_path / "cli").rglob("*")):
        if f.is_file() and f.name != "timing.json":
            assert (tmp_path / "py" / f.relative_to(tmp_path / "cli")).read_bytes() == \
                f.read_bytes(), f.name
    assert len(s.scenes) == 1 and len(s.scenes[0].runs) == 2 and not s.stopped
    run = s.scenes[0].runs[0]
    assert run.method == nbv.Method.Centroid and run.fusion == nbv.Fusion.Kalman
    assert run.poses.shape == (5, 3) and run.error_m.shape == (5, 4)
    assert run.distance_m.shape == (5,)
    assert len(s.curves) == 2 and s.summary is not None
    # scene files instead of random layouts: all of them unless a range is given
    data = Path(__file__).resolve().parents[2] / "data" / "scenes"
    files = [data / "random_n4_seed1.yaml", data / "random_n4_seed2.yaml"]
    run_nbv("study", "--scene", *files, "--steps", 3, "--methods", "centroid", "--fusions",
            "kalman", "--threads", 1, "--out", tmp_path / "cli2", "--quiet")
    two = nbv.study(tmp_path / "py2", scene_files=files, steps=3, methods="centroid",
                    fusions="kalman", threads=1)
    assert [x.scene for x in two.scenes] == [0, 1]
    assert (tmp_path / "py2" / "per_scene.csv").read_bytes() == \
        (tmp_path / "cli2" / "per_scene.csv").read_bytes()


def test_simulate_equals_nbv_simulate(tmp_path):
    run_nbv("simulate", "--trials", 2, "--iterations", 100, "--threads", 1, "--out",
            tmp_path / "cli", "--quiet")
    sim = nbv.simulate(tmp_path / "py", trials=2, iterations=100, threads=1)
    for f in sorted((tmp_path / "cli").rglob("*")):
        if not f.is_file():
            continue
        mine = tmp_path / "py" / f.relative_to(tmp_path / "cli")
        if f.suffix == ".json":
            same_json(mine, f)
        elif f.name == "methods.csv":
            same_csv_but(mine, f, "seconds")
        else:
            assert mine.read_bytes() == f.read_bytes(), f.name
    assert len(sim.trials) == 2 and len(sim.curves) == 8
    m = sim.trials[0].methods[0]
    assert m.trajectory.shape == (101, 3) and m.checkpoints[-1].label == "end"
    assert sim.trials[0].targets.shape == (4, 2)
    # in memory only, without files
    again = nbv.simulate(trials=1, iterations=50, threads=1, methods="centroid")
    assert again.out_dir == "" and again.files == {} and again.summary is None


def test_progress_and_its_exceptions(tmp_path, default_scene):
    seen = []
    r = nbv.run(default_scene, steps=10, out=tmp_path / "a", progress=seen.append)
    assert seen and seen[-1].frame == 9 and seen[-1].frames == 10 and r.frames == 10

    def stop(p):
        raise RuntimeError("stopped by the callback")

    with pytest.raises(RuntimeError, match="stopped by the callback"):
        nbv.run(default_scene, steps=2000, out=tmp_path / "b", progress=stop)
    # the loop stopped at once and wrote what it had
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["stopped_early"] and summary["frames"] < 2000
    done = []
    nbv.simulate(trials=2, iterations=20, threads=1, progress=lambda d, t: done.append((d, t)))
    assert done[-1] == (2, 2)


def test_ctrl_c_stops_a_run_with_its_outputs(tmp_path, default_scene):
    """SIGINT in the middle of nbv.run: the loop stops after its frame, writes summary.json with
    stopped_early, then KeyboardInterrupt reaches the caller (as `nbv run` exits with 130)."""
    import os
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "run"
    code = ("import nbv, sys\n"
            "try:\n"
            "    nbv.run(sys.argv[1], steps=100000, out=sys.argv[2], progress=lambda p: print("
            "'frame', p.frame, flush=True))\n"
            "except KeyboardInterrupt:\n"
            "    print('interrupted', flush=True)\n")
    p = subprocess.Popen([sys.executable, "-c", code, default_scene, str(out)],
                         stdout=subprocess.PIPE, text=True, env=os.environ.copy())
    assert p.stdout.readline().startswith("frame")  # running
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    rest, _ = p.communicate(timeout=60)
    assert p.returncode == 0 and rest.strip().endswith("interrupted")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stopped_early"] and 0 < summary["frames"] < 100000
