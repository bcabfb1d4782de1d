// A linked GLSL program (vertex + fragment), with compile and link errors
// reported as selene::Error carrying the program's name and the driver's log.
// Needs a current GlContext.
#pragma once

#include <cstdint>
#include <string>

namespace selene::render {

class GlProgram {
 public:
  GlProgram() = default;
  // Throws selene::Error "shader 'name' (fragment) failed to compile: <log>"
  // or "... failed to link: <log>".
  GlProgram(const std::string& name, const std::string& vertex_source, const std::string& fragment_source);
  ~GlProgram();
  GlProgram(GlProgram&& o) noexcept : id_(o.id_) { o.id_ = 0; }
  GlProgram& operator=(GlProgram&& o) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;

  uint32_t id() const { return id_; }
  // Location of a uniform; -1 when the program has none by that name (the
  // driver may drop unused ones, so this is not an error).
  int Uniform(const char* name) const;

 private:
  uint32_t id_ = 0;
};

}  // namespace selene::render
