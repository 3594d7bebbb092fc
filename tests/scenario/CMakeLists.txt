# End-to-end scenario tests: they run the trigait binary on the scenario files (label scenario).
add_executable(scenario_tests scenario_test.cc)
target_link_libraries(scenario_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_options(scenario_tests PRIVATE ${TRIGAIT_WARNINGS})
target_compile_definitions(scenario_tests PRIVATE
    TRIGAIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TRIGAIT_BINARY="$<TARGET_FILE:trigait>"
    TRIGAIT_TEST_OUT="${CMAKE_BINARY_DIR}/scenario_test_out")
add_dependencies(scenario_tests trigait)
gtest_discover_tests(scenario_tests PROPERTIES LABELS scenario TIMEOUT 900 DISCOVERY_TIMEOUT 60)
