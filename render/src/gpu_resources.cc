#include "renderer_impl.h"

#include <string>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "shaders.h"

namespace selene::render {

void SetVertexLayout(GLuint vao, GLuint vbo, GLuint ibo) {
  glVertexArrayVertexBuffer(vao, 0, vbo, 0, 6 * sizeof(float));
  glVertexArrayElementBuffer(vao, ibo);
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(vao, a);
    glVertexArrayAttribFormat(vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
    glVertexArrayAttribBinding(vao, a, 0);
  }
}

GpuMesh Upload(const Mesh& m) {
  GpuMesh g;
  glCreateVertexArrays(1, &g.vao);
  glCreateBuffers(1, &g.vbo);
  glCreateBuffers(1, &g.ibo);
  glNamedBufferStorage(g.vbo, static_cast<GLsizeiptr>(m.vertices.size() * sizeof(float)), m.vertices.data(), 0);
  glNamedBufferStorage(g.ibo, static_cast<GLsizeiptr>(m.indices.size() * sizeof(uint32_t)), m.indices.data(), 0);
  SetVertexLayout(g.vao, g.vbo, g.ibo);
  g.count = static_cast<GLsizei>(m.indices.size());
  return g;
}

void Free(GpuMesh* g) {
  if (g->vao) glDeleteVertexArrays(1, &g->vao);
  if (g->vbo) glDeleteBuffers(1, &g->vbo);
  if (g->ibo) glDeleteBuffers(1, &g->ibo);
  *g = {};
}

void MakeTarget(Target* t, int w, int h, bool full) {
  if (t->fbo) {
    GLuint tex[3] = {t->radiance, t->position, t->rgb};
    glDeleteTextures(3, tex);
    glDeleteRenderbuffers(1, &t->depth);
    glDeleteFramebuffers(1, &t->fbo);
    if (t->fbo_rgb) glDeleteFramebuffers(1, &t->fbo_rgb);
  }
  *t = {};
  t->width = w;
  t->height = h;
  glCreateFramebuffers(1, &t->fbo);
  auto tex = [&](GLenum fmt, GLenum attach) {
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, 1, fmt, w, h);
    glNamedFramebufferTexture(t->fbo, attach, id, 0);
    return id;
  };
  if (full) {
    t->radiance = tex(GL_RGBA32F, GL_COLOR_ATTACHMENT0);
    t->position = tex(GL_RGBA32F, GL_COLOR_ATTACHMENT1);
    t->rgb = tex(GL_RGBA8, GL_COLOR_ATTACHMENT2);
  } else {
    t->rgb = tex(GL_RGBA8, GL_COLOR_ATTACHMENT0);
  }
  glCreateRenderbuffers(1, &t->depth);
  glNamedRenderbufferStorage(t->depth, GL_DEPTH_COMPONENT32F, w, h);
  glNamedFramebufferRenderbuffer(t->fbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t->depth);
  const GLenum status = glCheckNamedFramebufferStatus(t->fbo, GL_FRAMEBUFFER);
  SELENE_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "render target {}x{} incomplete (0x{:x})", w, h, status);
  if (full) {
    glCreateFramebuffers(1, &t->fbo_rgb);
    glNamedFramebufferTexture(t->fbo_rgb, GL_COLOR_ATTACHMENT2, t->rgb, 0);
    glNamedFramebufferRenderbuffer(t->fbo_rgb, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t->depth);
    const GLenum only[3] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};  // the shader's output 2
    glNamedFramebufferDrawBuffers(t->fbo_rgb, 3, only);
    const GLenum s2 = glCheckNamedFramebufferStatus(t->fbo_rgb, GL_FRAMEBUFFER);
    SELENE_THROW_UNLESS(s2 == GL_FRAMEBUFFER_COMPLETE, "render target {}x{} (8-bit) incomplete (0x{:x})", w, h, s2);
  }
}

void MakeShadowMap(ShadowMap* s, int size) {
  s->size = size;
  glCreateFramebuffers(1, &s->fbo);
  glCreateTextures(GL_TEXTURE_2D, 1, &s->depth);
  glTextureStorage2D(s->depth, 1, GL_DEPTH_COMPONENT32F, size, size);
  glNamedFramebufferTexture(s->fbo, GL_DEPTH_ATTACHMENT, s->depth, 0);
  glNamedFramebufferDrawBuffer(s->fbo, GL_NONE);
  glNamedFramebufferReadBuffer(s->fbo, GL_NONE);
  const GLenum status = glCheckNamedFramebufferStatus(s->fbo, GL_FRAMEBUFFER);
  SELENE_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "shadow map {}^2 incomplete (0x{:x})", size, status);
}

const GlProgram& Variant(Renderer::Impl& m, int kind, bool normal_map, bool shadows, bool soft, bool rover_shadow,
                         bool earth, bool lights) {
  const uint32_t key = static_cast<uint32_t>(kind) | normal_map << 2 | shadows << 3 | soft << 4 | rover_shadow << 5 |
                       earth << 6 | lights << 7;
  auto it = m.variants.find(key);
  if (it != m.variants.end()) return it->second;
  const std::string defines = fmt::format(
      "#version 450 core\n#define KIND {}\n#define NORMAL_MAP {}\n#define SHADOWS {}\n#define SOFT {}\n"
      "#define ROVER_SHADOW {}\n#define EARTH {}\n#define LIGHTS {}\n",
      kind, int(normal_map), int(shadows), int(soft), int(rover_shadow), int(earth), int(lights));
  GlProgram p(fmt::format("scene (variant {})", key), shaders::kSceneVertex, defines + shaders::kSceneFragment);
  return m.variants.emplace(key, std::move(p)).first->second;
}

}  // namespace selene::render
