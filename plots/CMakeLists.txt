# Figures as PNG bytes (PLplot, pngcairo driver): pure, no files or protos.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
add_library(laminate_plots STATIC figure.cc figures.cc)
target_include_directories(laminate_plots PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(laminate_plots
  PUBLIC absl::statusor absl::status
  PRIVATE PkgConfig::PLPLOT absl::strings absl::str_format)
