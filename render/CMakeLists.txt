# render/: GL (OSMesa, EGL), shaders, images, PNG, video, colour maps. Knows no physics: it
# links nothing from src/.
find_package(PkgConfig REQUIRED)
macro(grainreel_require_pkg var module debian)
  pkg_check_modules(${var} IMPORTED_TARGET ${module})
  if(NOT ${var}_FOUND)
    message(FATAL_ERROR "${module} not found: run scripts/setup.sh (apt-get install ${debian})")
  endif()
endmacro()
grainreel_require_pkg(OSMESA osmesa libosmesa6-dev)
grainreel_require_pkg(EGL egl libegl-dev)
grainreel_require_pkg(LIBPNG libpng libpng-dev)
grainreel_require_pkg(FREETYPE freetype2 libfreetype-dev)
grainreel_require_pkg(CAIRO cairo libcairo2-dev)
grainreel_require_pkg(LIBAV "libavcodec;libavformat;libswscale;libavutil"
                      "libavcodec-dev libavformat-dev libswscale-dev libavutil-dev")

# Shaders are embedded into the binary, so an installed grainreel needs no source tree.
set(GRAINREEL_SHADERS
  ${PROJECT_SOURCE_DIR}/shaders/disc.vert
  ${PROJECT_SOURCE_DIR}/shaders/disc.frag
  ${PROJECT_SOURCE_DIR}/shaders/segment.vert
  ${PROJECT_SOURCE_DIR}/shaders/segment.frag
  ${PROJECT_SOURCE_DIR}/shaders/text.vert
  ${PROJECT_SOURCE_DIR}/shaders/text.frag
)
set(GRAINREEL_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/render/EmbeddedShaders.hpp)
add_custom_command(
  OUTPUT ${GRAINREEL_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${GRAINREEL_SHADER_HEADER} "-DSHADERS=${GRAINREEL_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake
  DEPENDS ${GRAINREEL_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/EmbedShaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)  # keeps the ;-list in -DSHADERS one argument (the shell would split it)

add_library(grainreel_render STATIC
  ColorMap.cpp
  GlContext.cpp
  HeatMap.cpp
  ImageCompare.cpp
  PlotFrame.cpp
  PlotLayout.cpp
  PlotSvg.cpp
  PlotText.cpp
  PlotTicks.cpp
  PlotPdf.cpp
  Png.cpp
  Renderer.cpp
  Utf8.cpp
  VideoDecoder.cpp
  VideoEncoder.cpp
  ${GRAINREEL_SHADER_HEADER}
)
target_include_directories(grainreel_render PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(grainreel_render PRIVATE
  GRAINREEL_DEFAULT_FONT="/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
target_link_libraries(grainreel_render
  PRIVATE PkgConfig::OSMESA PkgConfig::EGL PkgConfig::LIBPNG PkgConfig::FREETYPE PkgConfig::LIBAV PkgConfig::CAIRO)
