# Tests of the CI's own tools (scripts/ci): a filter that silently counts
# nothing would let a sanitizer stage pass on real reports.
find_program(BASH_PROGRAM bash)
if(BASH_PROGRAM)
  add_test(NAME tsan_own_reports_filter
           COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/tsan_own_reports_test.sh)
  set_tests_properties(tsan_own_reports_filter PROPERTIES LABELS scripts TIMEOUT 60)
endif()
