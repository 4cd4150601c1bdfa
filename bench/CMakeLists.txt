# Benchmark and validation programs: they print figures; nothing here is a test.
add_executable(validate_published validate_published.cc)
target_link_libraries(validate_published PRIVATE laminate_convert laminate_solver)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/solver_bench.cc)
  add_executable(solver_bench solver_bench.cc)
  target_link_libraries(solver_bench PRIVATE laminate_convert laminate_solver)
endif()
