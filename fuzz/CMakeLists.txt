# libFuzzer targets (LAMINATE_FUZZ=ON, clang). One executable per target; the
# seed corpus is fuzz/corpus/<target>/; scripts/ci/fuzz.sh runs each for a
# bounded time. Built on their own (cmake --build B --target fuzz), the rest
# of the tree is only compiled as far as they need it.
set(LAMINATE_FUZZERS scene_json_fuzzer scene_binary_fuzzer)
if(TARGET laminate_rest_request)
  list(APPEND LAMINATE_FUZZERS rest_request_fuzzer)
endif()
foreach(name ${LAMINATE_FUZZERS})
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scene_json_fuzzer PRIVATE laminate_convert)
target_link_libraries(scene_binary_fuzzer PRIVATE laminate_convert)
if(TARGET rest_request_fuzzer)
  target_link_libraries(rest_request_fuzzer PRIVATE laminate_rest_request)
endif()
add_custom_target(fuzz DEPENDS ${LAMINATE_FUZZERS})
