#!/usr/bin/env python3
"""Speed of a Python loop over the library (nbv_loop.py: render, detect, fuse, plan) against
`nbv run` on the same scene and frame count, both measured in this one run (not run by ctest).

  PYTHONPATH=build/python python3 tests/python/bench_loop.py --nbv build/bin/nbv --frames 500

Prints the frames per second of each: nbv run's own report (summary.json frames_per_second), the
Python loop's (frames over the loop's wall time, as nbv run counts it) and nbv.run's; the
observations of all three are checked to be equal."""
import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import nbv
import nbv_loop

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nbv", default=str(HERE.parents[1] / "build" / "bin" / "nbv"))
    ap.add_argument("--scene", default=str(HERE.parents[1] / "data" / "scenes" / "default.yaml"))
    ap.add_argument("--frames", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=1, help="alternate the measurements this often")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rows = []
        for k in range(a.repeat):
            cli = tmp / f"cli{k}"
            subprocess.run([a.nbv, "run", "--scene", a.scene, "--steps", str(a.frames), "--out",
                            str(cli), "--quiet"], check=True, capture_output=True)
            cli_fps = json.loads((cli / "summary.json").read_text())["frames_per_second"]
            loop = tmp / f"loop{k}"
            _, loop_fps = nbv_loop.python_loop(a.scene, a.frames, loop)
            run = nbv.run(a.scene, steps=a.frames, out=tmp / f"run{k}")
            for f in ("observations.csv", "trajectory.csv"):
                ref = (cli / f).read_bytes()
                assert (loop / f).read_bytes() == ref and (tmp / f"run{k}" / f).read_bytes() == ref
            rows.append((cli_fps, loop_fps, run.fps))
        print(f"scene {a.scene}, {a.frames} frames (observations equal in all three)")
        print(f"{'nbv run':>10} {'py loop':>10} {'nbv.run':>10} {'run/loop':>9}  [frames/s]")
        for cli_fps, loop_fps, run_fps in rows:
            print(f"{cli_fps:10.1f} {loop_fps:10.1f} {run_fps:10.1f} {cli_fps / loop_fps:9.3f}")


if __name__ == "__main__":
    main()
