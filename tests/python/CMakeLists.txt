# The Python module's tests (pytest, Debian python3-pytest) through the interpreter it was built
# for, with the build tree's package on PYTHONPATH. pytest's exit 5 (no tests collected) is a
# failure here like any non-zero exit.
execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE hopnav_pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(hopnav_pytest_missing)
  message(STATUS "${Python_EXECUTABLE} has no pytest or numpy: the Python module's tests are skipped")
  return()
endif()
add_test(NAME python_module
  COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -o console_output_style=classic ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_module PROPERTIES LABELS python TIMEOUT 900
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HOPNAV_BINARY=$<TARGET_FILE:hopnav>;HOPNAV_SHAPES_DIR=${HOPNAV_SHAPES_DIR};HOPNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
