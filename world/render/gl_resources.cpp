#include "world/render/gl_resources.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace dt::gl {

GLuint compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("shader compile failed: ") + log);
  }
  return s;
}

GLuint program(const char* vs, const char* fs) {
  GLuint p = glCreateProgram();
  GLuint a = compile(GL_VERTEX_SHADER, vs), b = compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, a);
  glAttachShader(p, b);
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("shader link failed: ") + log);
  }
  glDeleteShader(a);
  glDeleteShader(b);
  return p;
}

Instance makeInstance(const Eigen::Matrix4f& m, const Eigen::Vector4f& tint, uint32_t id,
                      float sun) {
  Instance in;
  std::copy(m.data(), m.data() + 16, in.m);  // column-major, as GL wants
  for (int i = 0; i < 4; ++i) in.tint[i] = tint[i];
  in.id = id;
  in.sun = sun;
  return in;
}

void GpuMesh::upload(const Mesh& m) {
  count = static_cast<GLsizei>(m.vertices.size());
  glCreateVertexArrays(1, &vao);
  glCreateBuffers(1, &vbo);
  glNamedBufferStorage(vbo, static_cast<GLsizeiptr>(m.vertices.size() * sizeof(Vertex)),
                       m.vertices.data(), 0);
  glCreateBuffers(1, &ibo);
  glVertexArrayVertexBuffer(vao, 0, vbo, 0, sizeof(Vertex));
  glVertexArrayVertexBuffer(vao, 1, ibo, 0, sizeof(Instance));
  glVertexArrayBindingDivisor(vao, 1, 1);
  auto attr = [&](GLuint loc, GLint n, GLenum type, GLboolean norm, GLuint off, GLuint binding,
                  bool integer) {
    glEnableVertexArrayAttrib(vao, loc);
    if (integer)
      glVertexArrayAttribIFormat(vao, loc, n, type, off);
    else
      glVertexArrayAttribFormat(vao, loc, n, type, norm, off);
    glVertexArrayAttribBinding(vao, loc, binding);
  };
  attr(0, 3, GL_FLOAT, GL_FALSE, offsetof(Vertex, pos), 0, false);
  attr(1, 3, GL_FLOAT, GL_FALSE, offsetof(Vertex, normal), 0, false);
  attr(2, 2, GL_FLOAT, GL_FALSE, offsetof(Vertex, uv), 0, false);
  attr(3, 4, GL_UNSIGNED_BYTE, GL_TRUE, offsetof(Vertex, rgba), 0, false);
  attr(4, 2, GL_UNSIGNED_BYTE, GL_FALSE, offsetof(Vertex, semantic), 0, true);
  for (int c = 0; c < 4; ++c)
    attr(5 + c, 4, GL_FLOAT, GL_FALSE, offsetof(Instance, m) + 16 * c, 1, false);
  attr(9, 4, GL_FLOAT, GL_FALSE, offsetof(Instance, tint), 1, false);
  attr(10, 1, GL_UNSIGNED_INT, GL_FALSE, offsetof(Instance, id), 1, true);
  attr(11, 1, GL_FLOAT, GL_FALSE, offsetof(Instance, sun), 1, false);
}

void GpuMesh::setInstances(const std::vector<Instance>& inst) {
  glNamedBufferData(ibo, static_cast<GLsizeiptr>(inst.size() * sizeof(Instance)), inst.data(),
                    GL_STREAM_DRAW);
}

void GpuMesh::release() {
  glDeleteVertexArrays(1, &vao);
  glDeleteBuffers(1, &vbo);
  glDeleteBuffers(1, &ibo);
}

void Targets::create(int width, int height) {
  w = width;
  h = height;
  glCreateFramebuffers(1, &fbo);
  auto tex = [&](GLenum fmt) {
    GLuint t;
    glCreateTextures(GL_TEXTURE_2D, 1, &t);
    glTextureStorage2D(t, 1, fmt, w, h);
    return t;
  };
  colour = tex(GL_RGBA8);
  ids = tex(GL_R32UI);
  glCreateRenderbuffers(1, &zbuf);
  // Float depth (read back as metres) and a stencil: which shadow plane a pixel shows.
  glNamedRenderbufferStorage(zbuf, GL_DEPTH24_STENCIL8, w, h);
  glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, colour, 0);
  glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT1, ids, 0);
  glNamedFramebufferRenderbuffer(fbo, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, zbuf);
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glNamedFramebufferDrawBuffers(fbo, 2, bufs);
  if (glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("incomplete render framebuffer");
  const auto pbo = [&](size_t bytes_per_pixel) {
    GLuint b;
    glCreateBuffers(1, &b);
    glNamedBufferStorage(b, static_cast<GLsizeiptr>(bytes_per_pixel) * w * h, nullptr,
                         GL_MAP_READ_BIT);
    return b;
  };
  pbo_rgb = pbo(4);
  pbo_depth = pbo(4);
  pbo_ids = pbo(4);
}

}  // namespace dt::gl
