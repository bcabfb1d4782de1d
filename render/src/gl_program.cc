#include "selene/render/gl_program.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <vector>

#include "selene/runtime/check.h"

namespace selene::render {

namespace {

std::string ShaderLog(GLuint s) {
  GLint n = 0;
  glGetShaderiv(s, GL_INFO_LOG_LENGTH, &n);
  std::vector<char> log(static_cast<size_t>(std::max(n, 1)));
  glGetShaderInfoLog(s, static_cast<GLsizei>(log.size()), nullptr, log.data());
  return log.data();
}

GLuint Compile(const std::string& name, GLenum type, const std::string& source) {
  const GLuint s = glCreateShader(type);
  const char* src = source.c_str();
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = ShaderLog(s);
    glDeleteShader(s);
    throw Error(fmt::format("shader '{}' ({}) failed to compile: {}", name,
                            type == GL_VERTEX_SHADER ? "vertex" : "fragment", log));
  }
  return s;
}

}  // namespace

GlProgram::GlProgram(const std::string& name, const std::string& vs, const std::string& fs) {
  const GLuint v = Compile(name, GL_VERTEX_SHADER, vs);
  GLuint f = 0;
  try {
    f = Compile(name, GL_FRAGMENT_SHADER, fs);
  } catch (...) {
    glDeleteShader(v);
    throw;
  }
  id_ = glCreateProgram();
  glAttachShader(id_, v);
  glAttachShader(id_, f);
  glLinkProgram(id_);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(id_, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint n = 0;
    glGetProgramiv(id_, GL_INFO_LOG_LENGTH, &n);
    std::vector<char> log(static_cast<size_t>(std::max(n, 1)));
    glGetProgramInfoLog(id_, static_cast<GLsizei>(log.size()), nullptr, log.data());
    glDeleteProgram(id_);
    id_ = 0;
    throw Error(fmt::format("shader '{}' failed to link: {}", name, log.data()));
  }
}

GlProgram::~GlProgram() {
  if (id_ != 0) glDeleteProgram(id_);
}

GlProgram& GlProgram::operator=(GlProgram&& o) noexcept {
  if (this != &o) {
    if (id_ != 0) glDeleteProgram(id_);
    id_ = o.id_;
    o.id_ = 0;
  }
  return *this;
}

int GlProgram::Uniform(const char* name) const { return glGetUniformLocation(id_, name); }

}  // namespace selene::render
