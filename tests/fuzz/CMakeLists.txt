# libFuzzer targets (TRIGAIT_FUZZ in the top-level CMakeLists.txt; scripts/fuzz builds and runs
# them): the program <name> from <name>.cc, linked with libFuzzer's main and the libraries it
# fuzzes (built by the top level with -fsanitize=fuzzer-no-link,address,undefined, so the
# coverage that guides the fuzzer reaches into them). Each into build-fuzz/fuzz/.
function(trigait_fuzz_target name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE ${TRIGAIT_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

trigait_fuzz_target(wire_decode_fuzz trigait_rig)
trigait_fuzz_target(server_datagram_fuzz trigait_rig trigait_netsim)
trigait_fuzz_target(scenario_fuzz trigait_harness)
trigait_fuzz_target(auth_trailer_fuzz trigait_rig)

# The wire targets' seed datagrams, made with rig::Encode (not run by scripts/fuzz: the checked-in
# corpus changes only when someone runs this and commits the files):
#   build-fuzz/fuzz/make_fuzz_corpus tests/fuzz/corpus
add_executable(make_fuzz_corpus make_fuzz_corpus.cc)
target_compile_options(make_fuzz_corpus PRIVATE ${TRIGAIT_WARNINGS})
target_link_options(make_fuzz_corpus PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(make_fuzz_corpus PRIVATE trigait_rig)
set_target_properties(make_fuzz_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
