# laminate-worker: the only service process that runs the solver.
find_package(spdlog CONFIG REQUIRED)
add_executable(laminate-worker main.cc worker.cc)
target_include_directories(laminate-worker PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(laminate-worker PRIVATE laminate_grpc laminate_channel laminate_convert laminate_solver
  gRPC::grpc++ spdlog::spdlog absl::time)
install(TARGETS laminate-worker RUNTIME DESTINATION bin)
