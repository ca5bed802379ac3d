"""`cmake --install` puts the module into the Python site-packages under the prefix, where it
imports without the build tree and finds nbv's data (<prefix>/share/nbv) for the default scene."""
import os
import subprocess
import sys

import pytest


def test_installed_module(tmp_path):
    cmake, build = os.environ.get("NBV_CMAKE"), os.environ.get("NBV_BUILD_DIR")
    site = os.environ.get("NBV_PYTHON_INSTALL_DIR")
    assert cmake and build and site, "run by ctest (NBV_CMAKE, NBV_BUILD_DIR, NBV_PYTHON_INSTALL_DIR)"
    prefix = tmp_path / "prefix"
    subprocess.run([cmake, "--install", build, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NBV_DATA")}
    env["PYTHONPATH"] = str(prefix / site)
    code = ("import nbv, sys; print(nbv.__file__); print(nbv.dataDir()); "
            "r = nbv.run(steps=3, out=sys.argv[1]); print(r.frames)")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path / "run")], env=env,
                       cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    module, data, frames = p.stdout.split()
    assert module.startswith(str(prefix / site))
    assert data == str(prefix / "share" / "nbv") and frames == "3"
