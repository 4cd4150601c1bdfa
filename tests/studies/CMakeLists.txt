# Studies: the pure analysis and plans (always), and the study service
# through the real server (when it is built).
add_executable(study_analysis_tests analysis_test.cc plan_test.cc)
target_include_directories(study_analysis_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(study_analysis_tests PRIVATE laminate_study_plan GTest::gtest_main)
gtest_discover_tests(study_analysis_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS studies)
