find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GIF 5 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
# The CLI source is compiled in so that the tests can check `dmcf render`'s flags and exit codes directly.
dmcf_add_test(test_render LABEL eval
  SOURCES test_render.cpp ${PROJECT_SOURCE_DIR}/src/cli/cmd_render.cpp
  LIBS dmcf_render dmcf_cli_args GIF::GIF PkgConfig::FONTCONFIG PkgConfig::LIBAV ${HDF5_C_LIBRARIES})
target_include_directories(test_render SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
