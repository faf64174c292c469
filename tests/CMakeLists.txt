find_package(GTest QUIET)
if(NOT GTest_FOUND)
  message(FATAL_ERROR "rotclean's tests need GoogleTest: install the Debian package 'libgtest-dev'")
endif()
find_package(Eigen3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR "rotclean's tests need Eigen: install the Debian package 'libeigen3-dev'")
endif()
include(GoogleTest)

file(GLOB ROTCLEAN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(rotclean_tests ${ROTCLEAN_TEST_SOURCES})
target_link_libraries(rotclean_tests PRIVATE rotclean Eigen3::Eigen GTest::gtest GTest::gtest_main
                      nlohmann_json::nlohmann_json)
target_include_directories(rotclean_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${TINYGLTF_INCLUDE_DIR}
                           ${PROJECT_SOURCE_DIR}/src)
target_compile_options(rotclean_tests PRIVATE -Wall -Wextra)
# Paths the end-to-end tests need: the bundled rigs, the CLI, the validator script.
target_compile_definitions(rotclean_tests PRIVATE
  ROTCLEAN_TESTDATA="${PROJECT_SOURCE_DIR}/testdata"
  ROTCLEAN_CLI="$<TARGET_FILE:rotclean_cli>"
  ROTCLEAN_VALIDATOR="${PROJECT_SOURCE_DIR}/tools/validator/validate.mjs")
add_dependencies(rotclean_tests rotclean_cli)
# A hung test fails after 5 minutes; AddressSanitizer + UBSan slow the code several-fold (the Fox
# malformed suite: 20 s plain, 180 s sanitized), so the sanitized build allows 15.
if(ROTCLEAN_SANITIZE)
  set(ROTCLEAN_TEST_TIMEOUT 900)
else()
  set(ROTCLEAN_TEST_TIMEOUT 300)
endif()
gtest_discover_tests(rotclean_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ROTCLEAN_TEST_TIMEOUT})
