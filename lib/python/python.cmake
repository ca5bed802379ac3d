# The Python module `nbv` (lib/python/, lib/doc/python.md): decided here, before the libraries are
# defined, because a module links them into a shared object and so needs them position
# independent. On when NBV_BUILD_PYTHON is on and pybind11, the Python 3 headers and NumPy are
# found (Debian: pybind11-dev python3-dev python3-numpy); otherwise left out with a message.
# Included by the top-level CMakeLists.txt; sets NBV_PYTHON (the module is built).
option(NBV_BUILD_PYTHON
       "Build the Python module nbv (needs pybind11, the Python 3 headers and NumPy, else off)" ON)
set(NBV_PYTHON OFF)
if(NOT NBV_BUILD_PYTHON)
  message(STATUS "nbv: Python module left out (NBV_BUILD_PYTHON=OFF)")
elseif(NOT NBV_BUILD_RENDER)
  message(STATUS "nbv: Python module left out: it needs NBV_BUILD_RENDER (the closed loop)")
elseif(NBV_SANITIZE)
  # The extension would be loaded by an uninstrumented python3: ASan must then be preloaded
  # (LD_PRELOAD=libasan.so) into the interpreter, which the test suite does not do.
  message(STATUS "nbv: Python module left out under NBV_SANITIZE (ASan inside the Python "
                 "interpreter needs its runtime preloaded into python3)")
elseif(NBV_FUZZ)
  message(STATUS "nbv: Python module left out under NBV_FUZZ")
else()
  find_package(Python3 3.7 COMPONENTS Interpreter Development.Module NumPy)
  if(NOT Python3_FOUND AND NOT DEFINED CACHE{Python3_EXECUTABLE} AND EXISTS /usr/bin/python3)
    # The python3 first on the PATH (pyenv, a virtualenv) lacks the headers or NumPy: try the
    # system's interpreter, the one Debian's python3-dev and python3-numpy are for.
    message(STATUS "nbv: ${_Python3_EXECUTABLE} has no headers or NumPy, trying /usr/bin/python3")
    foreach(var _Python3_EXECUTABLE _Python3_INCLUDE_DIR _Python3_LIBRARY_RELEASE
                _Python3_NumPy_INCLUDE_DIR _Python3_INTERPRETER_PROPERTIES
                _Python3_INTERPRETER_SIGNATURE _Python3_DEVELOPMENT_MODULE_SIGNATURE
                _Python3_NUMPY_SIGNATURE)
      unset(${var} CACHE)
    endforeach()
    set(Python3_EXECUTABLE /usr/bin/python3)
    find_package(Python3 3.7 COMPONENTS Interpreter Development.Module NumPy)
  endif()
  if(Python3_FOUND)
    set(PYBIND11_FINDPYTHON ON)  # pybind11 takes the Python3 found above
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(NOT Python3_FOUND)
    message(STATUS "nbv: Python module left out: Python 3 with its headers and NumPy not found "
                   "(Debian: python3-dev python3-numpy; another interpreter: "
                   "-DPython3_EXECUTABLE=...)")
  elseif(NOT pybind11_FOUND)
    message(STATUS "nbv: Python module left out: pybind11 not found (Debian: pybind11-dev)")
  else()
    set(NBV_PYTHON ON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the libraries are linked into the module
    message(STATUS "nbv: Python module on (${Python3_EXECUTABLE}, Python ${Python3_VERSION}, "
                   "pybind11 ${pybind11_VERSION})")
  endif()
endif()
