cmake_minimum_required(VERSION 3.20)
project(rotclean VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(ROTCLEAN_TESTS "Build the tests" ON)
option(ROTCLEAN_BENCH "Build the benchmarks" ON)
option(ROTCLEAN_SANITIZE "Build everything with AddressSanitizer and UBSan" OFF)
option(ROTCLEAN_FUZZ "Build the libFuzzer target rotclean_fuzz (needs clang)" OFF)

include(GNUInstallDirs)

# Every dependency is a Debian package; say which one when it is missing.
macro(rotclean_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "rotclean needs ${pkg}: install the Debian package '${debian}' "
                        "(or run tools/setup.sh)")
  endif()
endmacro()

rotclean_require(glm libglm-dev)
rotclean_require(nlohmann_json nlohmann-json3-dev)
rotclean_require(CLI11 libcli11-dev)
rotclean_require(meshoptimizer libmeshoptimizer-dev)
rotclean_require(Eigen3 libeigen3-dev NO_MODULE)
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h)
if(NOT TINYGLTF_INCLUDE_DIR)
  message(FATAL_ERROR "rotclean needs tinygltf: install the Debian package 'libtinygltf-dev' "
                      "(or run tools/setup.sh)")
endif()

# Sanitizers apply to every target defined below (library, CLI, tests), so a report from any of
# them fails the run; -fno-sanitize-recover makes UBSan stop at the first finding.
if(ROTCLEAN_SANITIZE OR ROTCLEAN_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(ROTCLEAN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ROTCLEAN_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang, libclang-rt-14-dev)")
  endif()
  # Coverage instrumentation for the library too, so libFuzzer sees inside the loader.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(ROTCLEAN_WARNINGS -Wall -Wextra)

# The library: one .cpp per public header, private helpers beside them.
file(GLOB ROTCLEAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rotclean ${ROTCLEAN_SOURCES})
add_library(rotclean::rotclean ALIAS rotclean)
target_include_directories(rotclean
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${TINYGLTF_INCLUDE_DIR})
target_link_libraries(rotclean PUBLIC glm::glm PRIVATE nlohmann_json::nlohmann_json
                      meshoptimizer::meshoptimizer)
# Eigen (header-only) is used inside the library only (diff's SVG: PCA of a vertex path); the
# BUILD_INTERFACE wrapper keeps it out of the exported package.
target_link_libraries(rotclean PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
target_compile_options(rotclean PRIVATE ${ROTCLEAN_WARNINGS})
set_target_properties(rotclean PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The quaternion fast paths are loops GCC vectorizes only when sqrt need not set errno (they never
# take the root of a negative number, so results are the same; see src/vector_kernel.hpp).
set_source_files_properties(src/quat_fast.cpp src/measure_lanes.cpp PROPERTIES COMPILE_OPTIONS
                                                                  -fno-math-errno)
# The lossless bound's kernel selects with comparisons; it never reads FP exception flags, so they
# may be evaluated speculatively (values are the same) and GCC if-converts and vectorizes it.
set_source_files_properties(src/lossless_bound.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math")

# The command line.
file(GLOB ROTCLEAN_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli/*.cpp)
add_executable(rotclean_cli ${ROTCLEAN_CLI_SOURCES})
set_target_properties(rotclean_cli PROPERTIES OUTPUT_NAME rotclean)
target_link_libraries(rotclean_cli PRIVATE rotclean CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(rotclean_cli PRIVATE ${ROTCLEAN_WARNINGS})
target_compile_definitions(rotclean_cli PRIVATE ROTCLEAN_VERSION="${PROJECT_VERSION}")

# Synthetic motion-capture clips (tools/gen): one small library shared by rotclean_gen and the
# benchmarks, so a benchmark needs no file.
add_library(rotclean_genclip STATIC tools/gen/gen_clip.cpp)
target_include_directories(rotclean_genclip PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen)
target_link_libraries(rotclean_genclip PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(rotclean_genclip PRIVATE ${ROTCLEAN_WARNINGS})
# The CLI's heap settings too: --roundtrip is the baseline the peers script compares `clean` with.
add_executable(rotclean_gen tools/gen/main.cpp tools/cli/heap_tuning.cpp)
target_include_directories(rotclean_gen PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli)
target_link_libraries(rotclean_gen PRIVATE rotclean rotclean_genclip CLI11::CLI11)
target_compile_options(rotclean_gen PRIVATE ${ROTCLEAN_WARNINGS})

# Install and export a CMake package: find_package(rotclean) + rotclean::rotclean.
install(TARGETS rotclean EXPORT rotcleanTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS rotclean_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/rotclean DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT rotcleanTargets NAMESPACE rotclean:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotclean)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/rotcleanConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/rotcleanConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotclean)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rotcleanConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rotcleanConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/rotcleanConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rotclean)

if(ROTCLEAN_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_dependencies(rotclean_tests rotclean_gen)  # test_gen runs it beside the CLI
endif()

if(ROTCLEAN_BENCH)
  rotclean_require(benchmark libbenchmark-dev)
  file(GLOB ROTCLEAN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/bench/*.cpp)
  if(ROTCLEAN_BENCH_SOURCES)
    add_executable(rotclean_bench ${ROTCLEAN_BENCH_SOURCES})
    target_link_libraries(rotclean_bench PRIVATE rotclean rotclean_genclip benchmark::benchmark
                          benchmark::benchmark_main)
  endif()
endif()

if(ROTCLEAN_FUZZ)
  file(GLOB ROTCLEAN_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/*.cpp)
  if(ROTCLEAN_FUZZ_SOURCES)
    add_executable(rotclean_fuzz ${ROTCLEAN_FUZZ_SOURCES})
    target_link_libraries(rotclean_fuzz PRIVATE rotclean)
    target_include_directories(rotclean_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_compile_options(rotclean_fuzz PRIVATE -fsanitize=fuzzer ${ROTCLEAN_WARNINGS})
    target_link_options(rotclean_fuzz PRIVATE -fsanitize=fuzzer)
  endif()
endif()
