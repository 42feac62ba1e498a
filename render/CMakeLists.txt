# The rendering core: OSMesa context, GL renderer and views, ImGui HUD, PNG and MP4 writers,
# the render thread. Never links another part of grainscope (engine or app/): it draws gs::render::Frame,
# plain data an observer copies out of the engine.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# Debian's prebuilt ImGui OpenGL3 backend (inside libimgui.a) loads libGL.so.1 itself and fails
# on OSMesa (shared/notes/stack.md): compile the backend's source from the package with a custom
# loader (the gl* prototypes that libOSMesa exports). Its objects win over the archive's.
pkg_get_variable(IMGUI_INCLUDEDIR imgui includedir)
find_file(GS_IMGUI_OPENGL3_SOURCE imgui_impl_opengl3.cpp
          PATHS /usr/share/doc/libimgui-dev/examples/backends NO_DEFAULT_PATH REQUIRED)
add_library(gs_imgui_opengl3 OBJECT ${GS_IMGUI_OPENGL3_SOURCE})
target_compile_definitions(gs_imgui_opengl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM GL_GLEXT_PROTOTYPES)
target_compile_options(gs_imgui_opengl3 PRIVATE "SHELL:-include GL/gl.h" -w)
target_include_directories(gs_imgui_opengl3 PRIVATE ${IMGUI_INCLUDEDIR}/backends)
target_link_libraries(gs_imgui_opengl3 PRIVATE PkgConfig::IMGUI PkgConfig::OSMESA)
set_target_properties(gs_imgui_opengl3 PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(grainscope_render STATIC
  colormap.cpp
  gl_context.cpp
  views.cpp
  mapping.cpp
  layout.cpp
  renderer.cpp
  scene_builder.cpp
  # the views, one file each (registered in views/list.h)
  views/ke.cpp
  views/ke_nonaffine.cpp
  views/ke_hot.cpp
  views/velocity.cpp
  views/sliding.cpp
  views/boxes.cpp
  views/forces.cpp
  views/status.cpp
  views/rotation.cpp
  views/displacement.cpp
  hud.cpp
  png.cpp
  movie.cpp
  pipeline.cpp
  $<TARGET_OBJECTS:gs_imgui_opengl3>
)
gs_part_headers(grainscope_render render ${CMAKE_CURRENT_SOURCE_DIR})
# The views (views/*.cpp) include the core's headers by bare name, as the core does.
target_include_directories(grainscope_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(grainscope_render PRIVATE ${IMGUI_INCLUDEDIR}/backends)
target_compile_definitions(grainscope_render PRIVATE GL_GLEXT_PROTOTYPES)
# Link order matters: libOSMesa provides every gl* entry point; libGL (glvnd) must never come
# ahead of it (its stubs would silently swallow the calls), so nothing here links OpenGL::GL.
target_link_libraries(grainscope_render
  PRIVATE PkgConfig::IMGUI PkgConfig::STB PkgConfig::FFMPEG ZLIB::ZLIB
  PUBLIC PkgConfig::OSMESA Threads::Threads)

# Layering: the render library knows no engine and no app.
get_target_property(_render_links grainscope_render LINK_LIBRARIES)
foreach(_lib IN LISTS _render_links)
  if(_lib MATCHES "^grainscope_" OR _lib MATCHES "OpenGL::GL|^GL$")
    message(FATAL_ERROR "render/ must not link ${_lib}")
  endif()
endforeach()

# Micro-benchmark: draw, HUD, PNG, encode per frame (bench/results/*-render-frame.txt).
add_executable(grainscope_bench_render ${CMAKE_CURRENT_SOURCE_DIR}/../bench/render_frame.cpp)
target_link_libraries(grainscope_bench_render PRIVATE grainscope_render)
