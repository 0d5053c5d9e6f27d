add_executable(apps_tests test_cli.cpp)
target_link_libraries(apps_tests PRIVATE hopnav_test_support nlohmann_json::nlohmann_json)
add_dependencies(apps_tests hopnav)
gtest_discover_tests(apps_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS apps)

# The distributed sampler and the documented Python reader, where mpiexec and h5py are present
# (the system python3 first: a pyenv or venv python on PATH may lack h5py).
find_package(Python3 COMPONENTS Interpreter)
set(hopnav_python "")
foreach(candidate /usr/bin/python3 ${Python3_EXECUTABLE})
  if(NOT hopnav_python AND EXISTS ${candidate})
    execute_process(COMMAND ${candidate} -c "import h5py, numpy" RESULT_VARIABLE failed OUTPUT_QUIET ERROR_QUIET)
    if(failed EQUAL 0)
      set(hopnav_python ${candidate})
    endif()
  endif()
endforeach()
if(MPIEXEC_EXECUTABLE AND hopnav_python)
  add_test(NAME sample_distributed_and_python
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sample_distributed.sh $<TARGET_FILE:hopnav> ${MPIEXEC_EXECUTABLE} ${hopnav_python}
            ${PROJECT_SOURCE_DIR}/docs/formats.md)
  set_tests_properties(sample_distributed_and_python PROPERTIES LABELS apps TIMEOUT 300)
else()
  message(STATUS "no mpiexec or no python3 with h5py: the distributed-sampling and Python-reader test is skipped")
endif()

# Train + evaluate end to end on the q16 Itokawa model (skipped, exit 77, without the shape data).
if(hopnav_python)
  add_test(NAME train_evaluate_end_to_end
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_evaluate.sh $<TARGET_FILE:hopnav> "${HOPNAV_SHAPES_DIR}" ${hopnav_python})
  set_tests_properties(train_evaluate_end_to_end PROPERTIES LABELS apps TIMEOUT 400 SKIP_RETURN_CODE 77)
endif()

# hopnav demo --quick: the whole pipeline on the built-in body, outputs checked (about a minute).
if(hopnav_python)
  add_test(NAME demo_quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_quick.sh $<TARGET_FILE:hopnav> ${hopnav_python})
  set_tests_properties(demo_quick PROPERTIES LABELS apps TIMEOUT 600)
endif()

# The hostile corpus (tests/hostile): every bad file refused by the CLI with one line, exit 1,
# nothing written, shape files within 1 s + 1 s per 100 MB (about 20 s).
if(hopnav_python)
  add_test(NAME hostile_inputs
    COMMAND ${hopnav_python} ${PROJECT_SOURCE_DIR}/tests/hostile/run_hostile.py $<TARGET_FILE:hopnav> "${HOPNAV_SHAPES_DIR}")
  set_tests_properties(hostile_inputs PROPERTIES LABELS "apps;robustness" TIMEOUT 300)
endif()

# Learned at least as good as the heuristic on a generated body whose seed comes from the commit
# (demo --quick with 100,000 hops and 200 runs; about two minutes).
if(hopnav_python)
  add_test(NAME learned_vs_heuristic
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/learned_vs_heuristic.sh $<TARGET_FILE:hopnav> ${PROJECT_SOURCE_DIR} ${hopnav_python})
  # About 4.5 min alone; it timed out at 600 s beside other tests and a training job on 2 cores.
  set_tests_properties(learned_vs_heuristic PROPERTIES LABELS apps TIMEOUT 900)
endif()

# The interactive value-map page in headless Chromium (skipped, exit 77, where chromium is absent).
if(hopnav_python)
  find_program(HOPNAV_CHROMIUM chromium)
  add_test(NAME web_page COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/web_page.sh $<TARGET_FILE:hopnav> ${hopnav_python} ${HOPNAV_CHROMIUM})
  set_tests_properties(web_page PROPERTIES LABELS apps TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
