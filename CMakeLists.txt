# trigait: a multi-Kinect gait tracking rig and its hardware-in-the-loop simulation harness.
# One library per folder (see docs/architecture.md for the dependency rules). Sources are
# picked up by folder, so adding a file needs no edit here.
cmake_minimum_required(VERSION 3.25)
project(trigait LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TRIGAIT_WERROR "Treat warnings as errors (on in CI)" OFF)
set(TRIGAIT_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(TRIGAIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRIGAIT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(TRIGAIT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang 16+ only; scripts/fuzz)" OFF)

# Warnings for the project's own code only.
set(TRIGAIT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference)
if(TRIGAIT_WERROR)
  list(APPEND TRIGAIT_WARNINGS -Werror)
endif()
if(TRIGAIT_SANITIZE)
  add_compile_options(-fsanitize=${TRIGAIT_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${TRIGAIT_SANITIZE})
endif()
# Fuzzing (tests/fuzz/CMakeLists.txt): every library instrumented for libFuzzer's coverage and
# built with address and undefined-behaviour sanitizers, so the fuzzers reach into them.
if(TRIGAIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    message(FATAL_ERROR "TRIGAIT_FUZZ needs clang 16 or newer (libFuzzer; clang 14 lacks C++20's "
                        "parenthesized aggregate initialization): configure with CC=clang-19 "
                        "CXX=clang++-19, or use scripts/fuzz; the compiler is "
                        "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(tests/fuzz)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
# Debian's libmujoco-dev names libqhull_r's header folder in its target: libqhull-dev is needed.
find_package(mujoco REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# gperftools' tcmalloc (minimal): the trigait program's allocator. Its per-thread caches make the
# small blocks the simulation's loop allocates and its fusion thread frees cheap (glibc's malloc
# takes an arena lock for each); measured in docs/architecture.md's performance section.
pkg_check_modules(TCMALLOC REQUIRED IMPORTED_TARGET libtcmalloc_minimal)
find_package(Threads REQUIRED)
# OpenCV: the camera model's distortion (calib3d: undistortPoints), images (imgproc, imgcodecs).
find_package(OpenCV REQUIRED COMPONENTS core calib3d imgproc imgcodecs)
# Random123 (header-only, librandom123-dev): the counter-based generator of the depth noise.
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
# libdeflate: the wire format's CRC-32 (zlib's checksum, computed with PCLMUL).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# SQLite: the sweep's resumable store (harness/sweep.cc).
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
# libsodium: the rig's authenticated datagrams (rig/datagram_auth.cc: HMAC-SHA-512-256, BLAKE2b
# key derivation).
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

# trigait_library(NAME FOLDER DEPS...): a static library of every .cc file in FOLDER (and
# FOLDER/os for core).
function(trigait_library name)
  cmake_parse_arguments(ARG "" "" "FOLDERS;DEPS" ${ARGN})
  set(sources "")
  foreach(folder ${ARG_FOLDERS})
    file(GLOB folder_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${folder}/*.cc)
    list(APPEND sources ${folder_sources})
  endforeach()
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
    target_compile_options(${name} PRIVATE ${TRIGAIT_WARNINGS})
    target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  else()
    # A folder with headers only.
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
  endif()
endfunction()

trigait_library(trigait_core FOLDERS core core/os DEPS Threads::Threads)
target_include_directories(trigait_core SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
trigait_library(trigait_fusion FOLDERS fusion DEPS Eigen3::Eigen)
trigait_library(trigait_netsim FOLDERS netsim DEPS trigait_core)
trigait_library(trigait_gait FOLDERS gait DEPS trigait_core trigait_fusion)
trigait_library(trigait_rig FOLDERS rig rig/os DEPS trigait_core trigait_fusion Threads::Threads opencv_core opencv_calib3d
                PkgConfig::LIBDEFLATE PkgConfig::SODIUM)
trigait_library(trigait_sim FOLDERS sim DEPS trigait_core mujoco::mujoco Eigen3::Eigen
                PkgConfig::OSMESA Threads::Threads opencv_core opencv_calib3d opencv_imgproc)
trigait_library(trigait_harness FOLDERS harness DEPS trigait_core trigait_fusion trigait_gait trigait_netsim
                trigait_rig trigait_sim yaml-cpp nlohmann_json::nlohmann_json PkgConfig::SQLITE3 opencv_core
                opencv_imgproc opencv_imgcodecs)
# The sim folder needs the project's data folder (mocap clip) at run time; its path is baked in
# as the default and can be overridden with TRIGAIT_DATA_DIR.
target_compile_definitions(trigait_sim PUBLIC TRIGAIT_SOURCE_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
# The report script (tools/report.py) the harness runs; TRIGAIT_TOOLS_DIR overrides it.
target_compile_definitions(trigait_harness PRIVATE TRIGAIT_SOURCE_TOOLS_DIR="${CMAKE_SOURCE_DIR}/tools")

add_executable(trigait apps/trigait_main.cc)
target_compile_options(trigait PRIVATE ${TRIGAIT_WARNINGS})
target_link_libraries(trigait PRIVATE trigait_harness CLI11::CLI11)
# (Not with sanitizers: they bring allocators of their own.)
if(NOT TRIGAIT_SANITIZE)
  target_link_libraries(trigait PRIVATE PkgConfig::TCMALLOC)
endif()
set_target_properties(trigait PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(TRIGAIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test program per folder, from tests/<folder>/*_test.cc.
  foreach(folder core fusion netsim rig sim gait harness)
    file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${folder}/*_test.cc)
    if(test_sources)
      add_executable(${folder}_tests ${test_sources})
      target_compile_options(${folder}_tests PRIVATE ${TRIGAIT_WARNINGS})
      # Each folder's tests link only that folder's library (and core, for test utilities),
      # so one folder's work in progress never blocks another's tests.
      target_link_libraries(${folder}_tests PRIVATE trigait_${folder} trigait_core
                            GTest::gtest_main GTest::gmock)
      target_compile_definitions(${folder}_tests PRIVATE
          TRIGAIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TRIGAIT_BINARY="$<TARGET_FILE:trigait>")
      set(label unit)
      if(folder STREQUAL "harness")
        set(label integration)
      endif()
      gtest_discover_tests(${folder}_tests PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
    endif()
  endforeach()
  # libxml2: the JUnit reports validated against tests/data/junit.xsd (harness tests only).
  pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
  target_link_libraries(harness_tests PRIVATE PkgConfig::LIBXML2)
  # End-to-end scenario tests run the trigait binary (tests/scenario/CMakeLists.txt).
  add_subdirectory(tests/scenario)
endif()

if(TRIGAIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*_bench.cc)
  foreach(bench_source ${bench_sources})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    # bench/<folder>_bench.cc benchmarks trigait_<folder>.
    string(REGEX REPLACE "_bench$" "" bench_folder ${bench_name})
    add_executable(${bench_name} ${bench_source})
    target_link_libraries(${bench_name} PRIVATE trigait_${bench_folder} trigait_core
                          benchmark::benchmark)
  endforeach()
endif()
