# Headless rendering: EGL (Mesa surfaceless on a CPU, or the EGL device
# platform where a GPU exists) with desktop OpenGL 4.5 core through GLVND's
# libOpenGL (which exports every core entry point, so no loader is needed).
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

add_library(selene_render
  src/gl_context.cc
  src/gl_program.cc
  src/image_metrics.cc
  src/photometry.cc
  src/camera.cc
  src/meshes.cc
  src/terrain_mesh.cc
  src/renderer.cc
  src/gpu_resources.cc
  src/shadow_map.cc
  src/scene_draw.cc
  src/render_los.cc
  src/image_file.cc
  src/render_params.cc
  src/render_thread.cc
  src/scene.cc
  src/time_warp.cc
)
add_library(selene::render ALIAS selene_render)
target_include_directories(selene_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(selene_render
  PUBLIC selene::runtime selene::terrain selene::vehicle
  PRIVATE ${OpenCV_LIBS}
  PRIVATE Threads::Threads OpenGL::OpenGL OpenGL::EGL nlohmann_json::nlohmann_json selene_warnings)
# batch compilation in the sanitizer presets (CMakeLists.txt)
selene_unity(selene_render)
