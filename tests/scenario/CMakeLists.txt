# End-to-end scenario tests: they run the trigait binary on the scenario files (label scenario).
# The program <stem>_tests from <stem>_test.cc.
function(trigait_end_to_end_test stem)
  set(target ${stem}_tests)
  add_executable(${target} ${stem}_test.cc)
  target_link_libraries(${target} PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_options(${target} PRIVATE ${TRIGAIT_WARNINGS})
  target_compile_definitions(${target} PRIVATE
      TRIGAIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TRIGAIT_BINARY="$<TARGET_FILE:trigait>"
      TRIGAIT_TEST_OUT="${CMAKE_BINARY_DIR}/scenario_test_out")
  add_dependencies(${target} trigait)
endfunction()

trigait_end_to_end_test(scenario)
gtest_discover_tests(scenario_tests PROPERTIES LABELS scenario TIMEOUT 900 DISCOVERY_TIMEOUT 60)

# The live test measures real time, so it runs alone, never beside another test.
trigait_end_to_end_test(live)
gtest_discover_tests(live_tests PROPERTIES LABELS scenario RUN_SERIAL TRUE TIMEOUT 120
                     DISCOVERY_TIMEOUT 60)

# Interop with Debian's chrony 4.3 (chronyd taken out of its package in the test's set-up; it
# never touches the clock): real time again, so alone.
trigait_end_to_end_test(interop)
gtest_discover_tests(interop_tests PROPERTIES LABELS interop RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 60)

# A one-node Slurm from Debian's packages (taken out of them in the test's set-up, never
# installed) runs a sweep's job array: alone, like the other real-time tests.
trigait_end_to_end_test(slurm)
gtest_discover_tests(slurm_tests PROPERTIES LABELS slurm RUN_SERIAL TRUE TIMEOUT 300
                     DISCOVERY_TIMEOUT 60)

# The fault scenarios (scenarios/faults/): render-free, about 10 ms of wall time per second.
trigait_end_to_end_test(fault)
gtest_discover_tests(fault_tests PROPERTIES LABELS scenario TIMEOUT 300 DISCOVERY_TIMEOUT 60)

# trigait relay with real processes over loopback (real time: alone).
trigait_end_to_end_test(relay)
gtest_discover_tests(relay_tests PROPERTIES LABELS scenario RUN_SERIAL TRUE TIMEOUT 120
                     DISCOVERY_TIMEOUT 60)

# A bounded flood at a live server on loopback (real time: alone). It links the rig library to
# make its datagrams.
trigait_end_to_end_test(flood)
target_link_libraries(flood_tests PRIVATE trigait_rig)
gtest_discover_tests(flood_tests PROPERTIES LABELS scenario RUN_SERIAL TRUE TIMEOUT 120
                     DISCOVERY_TIMEOUT 60)
