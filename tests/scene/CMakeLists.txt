# Scene JSON, conversion, validation, hashing, result conversion and the CLI.
file(GLOB LAMINATE_SCENE_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(scene_tests ${LAMINATE_SCENE_TESTS})
target_link_libraries(scene_tests PRIVATE laminate_convert laminate_tools GTest::gtest_main)
target_compile_definitions(scene_tests PRIVATE
  LAMINATE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  LAMINATE_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz"
  LAMINATE_SIM_PATH="$<TARGET_FILE:laminate_sim>")
add_dependencies(scene_tests laminate_sim)
gtest_discover_tests(scene_tests TEST_PREFIX "scene." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS scene)
