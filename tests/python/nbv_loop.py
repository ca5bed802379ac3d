"""The closed loop of `nbv run` written in Python over the library: render (only the windows the
tag tracker reads, as nbv run does), detect, then associate, fuse and plan one frame, move.

Shared by test_loop.py (its observations equal nbv run's) and bench_loop.py (its speed)."""
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import nbv


def python_loop(scene_path, steps, out, parallel_eyes=True, **session_keywords):
    """Runs `steps` frames on the scene, writing out/observations.csv, trajectory.csv and
    summary.json as nbv run does; returns (session, frames per second of the loop)."""
    scene = nbv.loadScene(scene_path)
    session = nbv.Session(nbv.sessionOptions(scene, out, **session_keywords))
    renderers = {nbv.Eye.Left: nbv.CameraRenderer(scene), nbv.Eye.Right: nbv.CameraRenderer(scene)}
    width, height = scene.rig.image_width, scene.rig.image_height
    # One image buffer per eye, rendered into frame after frame (as nbv run keeps its own).
    buffers = {eye: np.zeros((height, width), np.uint8) for eye in renderers}

    def sense(eye, pose):
        """One eye: render its tracker's windows only when it has them (or the whole image),
        detect; a window that lost its tag makes the whole image rendered and detected."""
        renderer, tracker = renderers[eye], session.tracker(eye)
        windows = tracker.nextWindows(width, height)
        if not windows:
            image = renderer.render(pose, eye, out=buffers[eye])
            return image, session.detectEye(eye, image)
        image = renderer.renderWindows(pose, eye, windows, out=buffers[eye])
        found = tracker.detectInWindows(image)
        if found is not None:
            return image, found
        image = renderer.render(pose, eye, out=buffers[eye])
        return image, tracker.detectFull(image)

    pose = scene.start
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=1) as right_eye:
        for frame in range(steps):
            if parallel_eyes:  # the right eye on a second thread (the GIL is released inside)
                right = right_eye.submit(sense, nbv.Eye.Right, pose)
                left_image, left_tags = sense(nbv.Eye.Left, pose)
                right_image, right_tags = right.result()
            else:
                left_image, left_tags = sense(nbv.Eye.Left, pose)
                right_image, right_tags = sense(nbv.Eye.Right, pose)
            report = session.processFrame(frame, pose, left_image, right_image, left_tags,
                                          right_tags)
            pose = report.plan.pose
    wall = time.perf_counter() - t0
    fps = steps / wall
    session.finish({"frames_per_second": fps, "python_loop": True})
    return session, fps
