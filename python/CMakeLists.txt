# The Python module `levelmorph` (pybind11): the same operations and names as the Lua bindings, from the
# scripting API layer lm_api (include/levelmorph/api.h, docs/SCRIPTING.md). Built into
# ${CMAKE_BINARY_DIR}/python, so
#   PYTHONPATH=build/python python3 -c "import levelmorph"
# works from the build tree; `cmake --install` puts it into LM_PYTHON_SITE.

# Debian's interpreter is the one with python3-numpy and python3-pytest; prefer it over a pyenv shim that
# may come first in PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "levelmorph: Python module skipped (python3-dev not found)")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  message(STATUS "levelmorph: Python module skipped (pybind11-dev not found)")
  return()
endif()

pybind11_add_module(levelmorph_py MODULE NO_EXTRAS levelmorph_py.cpp)  # no LTO: quick links
set_target_properties(levelmorph_py PROPERTIES OUTPUT_NAME levelmorph
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(levelmorph_py PRIVATE lm_api levelmorph_core)

set(LM_PYTHON_SITE "${Python3_SITEARCH}" CACHE PATH "where `cmake --install` puts the levelmorph Python module")
install(TARGETS levelmorph_py LIBRARY DESTINATION ${LM_PYTHON_SITE})

# The top level enables testing only after this folder; tests added here need it now.
enable_testing()
# Each python/tests/test_*.py is one ctest (label python), run by Debian's pytest against the build tree.
file(GLOB lm_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
foreach(t ${lm_py_tests})
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME Python.${n} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
  set_tests_properties(Python.${n} PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;LM_CLI=$<TARGET_FILE:levelmorph>;LM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endforeach()
