# Rendering: rollout animations (GIF, MP4) and frames (PNG), metric plots. Cairo draws, giflib and libavcodec
# encode. No torch.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(GIF 5 REQUIRED)

add_library(dmcf_render STATIC
  animation_writer.cpp
  canvas.cpp
  colours.cpp
  gif_writer.cpp
  metric_plots.cpp
  render_rollout.cpp
)
target_include_directories(dmcf_render PUBLIC ${PROJECT_SOURCE_DIR}/src)
# Cairo is public: the tests read rendered PNGs back with it.
target_link_libraries(dmcf_render
  PUBLIC PkgConfig::CAIRO
  PRIVATE dmcf_data dmcf_output dmcf_warnings GIF::GIF)
if(DMCF_WITH_VIDEO)
  pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
  target_sources(dmcf_render PRIVATE mp4_writer.cpp)
  target_compile_definitions(dmcf_render PRIVATE DMCF_WITH_VIDEO=1)
  target_link_libraries(dmcf_render PRIVATE PkgConfig::LIBAV)
endif()
