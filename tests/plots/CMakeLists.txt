find_package(PNG REQUIRED)
add_executable(plots_tests plots_test.cc)
target_link_libraries(plots_tests PRIVATE laminate_plots PNG::PNG GTest::gtest_main)
gtest_discover_tests(plots_tests DISCOVERY_TIMEOUT 60)
