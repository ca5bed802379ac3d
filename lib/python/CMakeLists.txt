# The Python module `nbv` (lib/doc/python.md): pybind11 bindings of the libraries, one source per
# group of objects. Built into <build>/python, so `PYTHONPATH=build/python python3 -c 'import nbv'`
# works without installing; `cmake --install` puts it into the Python site-packages under the
# prefix (NBV_PYTHON_INSTALL_DIR). Added by the top-level CMakeLists.txt when python.cmake found
# pybind11, the Python headers and NumPy.
file(GLOB nbv_python_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no LTO or stripping (the libraries are not built for LTO); visibility set below.
pybind11_add_module(nbv_python MODULE NO_EXTRAS ${nbv_python_srcs})
set_target_properties(nbv_python PROPERTIES OUTPUT_NAME nbv
                                            LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python
                                            CXX_VISIBILITY_PRESET hidden
                                            VISIBILITY_INLINES_HIDDEN ON)
# pybind11's and Python's headers come from imported targets, so they are SYSTEM includes and the
# project's warnings (-Werror) apply to the bindings only.
target_link_libraries(nbv_python PRIVATE $<BUILD_INTERFACE:nbv_options> nbv_study)

# Debian's interpreter reads <prefix>/lib/python3.X/dist-packages (/usr/local by default); other
# Pythons the standard lib/python3.X/site-packages.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(nbv_python_site lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
else()
  set(nbv_python_site lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
endif()
set(NBV_PYTHON_INSTALL_DIR ${nbv_python_site}
    CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
install(TARGETS nbv_python LIBRARY DESTINATION ${NBV_PYTHON_INSTALL_DIR})

# tests/python/test_*.py, one ctest test per file (label python), run by pytest from the build
# tree. They compare with the nbv executable, so they need it (NBV_BUILD_APP).
if(NBV_BUILD_TESTS AND NBV_BUILD_APP)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE nbv_no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(nbv_no_pytest)
    message(STATUS "nbv: Python tests not registered: pytest not found (Debian: python3-pytest)")
  else()
    file(GLOB nbv_python_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
    set(nbv_python_env
        PYTHONPATH=${CMAKE_BINARY_DIR}/python NBV_BINARY=$<TARGET_FILE:nbv>
        NBV_DATA_DIR=${NBV_DATA_DIR} PYTHONDONTWRITEBYTECODE=1
        # test_install.py: cmake --install of this build into a scratch prefix
        NBV_CMAKE=${CMAKE_COMMAND} NBV_BUILD_DIR=${CMAKE_BINARY_DIR}
        NBV_PYTHON_INSTALL_DIR=${NBV_PYTHON_INSTALL_DIR})
    foreach(test_file ${nbv_python_tests})
      get_filename_component(test_name ${test_file} NAME_WE)
      add_test(NAME python_${test_name}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
               WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
      set_tests_properties(python_${test_name} PROPERTIES LABELS python TIMEOUT 900
                                                          ENVIRONMENT "${nbv_python_env}")
    endforeach()
  endif()
endif()
