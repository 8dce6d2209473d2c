// The OSMesa renderer. The only translation unit of isc3 that includes GL.
//
// One OSMesa context per Renderer draws into its own RGBA buffer (bottom-up rows). With MSAA the scene
// goes to a multisampled framebuffer object that is resolved into the OSMesa buffer. Shaders: lit
// meshes (two directional lights, two-sided, Blinn specular; smooth with normals, or faceted), lines
// widened to screen-space quads by a geometry shader (core profiles have no wide lines), round points
// for markers; text is stroke lines. Robot meshes are drawn by clusters of one colour and one normal
// direction, and clusters that show the camera only their backs are skipped.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include "render/renderer.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <atomic>
#include <initializer_list>
#include <map>
#include <mutex>

#include "core/error.hpp"
#include "render/image_io.hpp"
#include "render/mesh.hpp"
#include "render/stroke_font.hpp"

namespace isc3 {

namespace {

using Mat4f = Eigen::Matrix4f;

// Mesa tears its state down in exit handlers registered when the first context is created. A Renderer
// still alive at that point (a static, a Python object collected late) must not call into GL any more:
// our own handler, registered right after the first context, marks the process as exiting and the
// destructors then leave the memory to the operating system.
std::atomic<bool> g_process_exiting{false};
std::once_flag g_exit_handler_once;
void mark_process_exiting() { g_process_exiting = true; }

// Lit meshes: one colour per draw (meshes are split by material), two vertex layouts. A smooth mesh
// carries normals; a faceted one (the official meshes: face normals in the file) only positions shared
// between its faces, and each pixel takes its face normal from the screen-space derivatives of the
// position, exact on a plane. llvmpipe's vertex work and triangle setup then handle a sixth of the
// vertices and one interpolated vector instead of three.
const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_model;
uniform mat4 u_view_projection;
uniform mat3 u_normal_matrix;
out vec3 v_position;
out vec3 v_normal;
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  v_position = world.xyz;
  v_normal = u_normal_matrix * a_normal;
  gl_Position = u_view_projection * world;
}
)";

const char* kFacetedVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_model;
uniform mat4 u_view_projection;
out vec3 v_position;
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  v_position = world.xyz;
  gl_Position = u_view_projection * world;
}
)";

// Two-sided (mesh files do not all wind consistently): the normal is turned towards the eye.
const char* kLighting = R"(#version 330 core
uniform vec3 u_colour;
uniform vec3 u_eye;
uniform vec3 u_key_light;
uniform vec3 u_fill_light;
out vec4 o_colour;
vec4 lit(vec3 n, vec3 position) {
  vec3 to_eye = normalize(u_eye - position);
  if (dot(n, to_eye) < 0.0) n = -n;
  float key = max(dot(n, u_key_light), 0.0);
  float fill = max(dot(n, u_fill_light), 0.0);
  float h = max(dot(n, normalize(u_key_light + to_eye)), 0.0);
  float h2 = h * h, h4 = h2 * h2, h8 = h4 * h4, h16 = h8 * h8;
  float specular = h16 * h16;  // h^32 by squaring: pow() costs llvmpipe an exp and a log per pixel
  vec3 c = u_colour * (0.30 + 0.55 * key + 0.30 * fill) + vec3(0.22 * specular);
  return vec4(min(c, vec3(1.0)), 1.0);
}
)";

const char* kMeshFragment = R"(
in vec3 v_position;
in vec3 v_normal;
void main() { o_colour = lit(normalize(v_normal), v_position); }
)";

const char* kFacetedFragment = R"(
in vec3 v_position;
void main() { o_colour = lit(normalize(cross(dFdx(v_position), dFdy(v_position))), v_position); }
)";

const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
out vec4 g_colour;
void main() {
  g_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

// Each segment becomes a quad u_width_px wide in screen space, extended by half the width at both ends
// so that consecutive segments join without gaps.
const char* kLineGeometry = R"(#version 330 core
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport_px;
uniform float u_width_px;
in vec4 g_colour[];
out vec4 f_colour;
void main() {
  vec4 p0 = gl_in[0].gl_Position;
  vec4 p1 = gl_in[1].gl_Position;
  if (p0.w <= 0.0 || p1.w <= 0.0) return;
  vec2 s0 = p0.xy / p0.w * 0.5 * u_viewport_px;
  vec2 s1 = p1.xy / p1.w * 0.5 * u_viewport_px;
  vec2 d = s1 - s0;
  float len = length(d);
  vec2 dir = len > 1e-4 ? d / len : vec2(1.0, 0.0);
  vec2 normal = vec2(-dir.y, dir.x) * (0.5 * u_width_px);
  vec2 along = dir * (0.5 * u_width_px);
  vec2 to_clip = 2.0 / u_viewport_px;
  vec2 offsets[4] = vec2[4](-along + normal, -along - normal, along + normal, along - normal);
  for (int k = 0; k < 4; ++k) {
    vec4 p = k < 2 ? p0 : p1;
    f_colour = g_colour[k < 2 ? 0 : 1];
    gl_Position = vec4(p.xy + offsets[k] * to_clip * p.w, p.z, p.w);
    EmitVertex();
  }
  EndPrimitive();
}
)";

const char* kColourFragment = R"(#version 330 core
in vec4 f_colour;
out vec4 o_colour;
void main() { o_colour = f_colour; }
)";

// Unlit triangles with per-vertex colours (the floor: flat and lit uniformly, so its colour is
// computed once on the CPU; the lit mesh shader would cost llvmpipe several ms on half the screen).
const char* kFlatVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
out vec4 f_colour;
void main() {
  f_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

const char* kPointVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
uniform float u_size_px;
out vec4 f_colour;
void main() {
  f_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
  gl_PointSize = u_size_px;
}
)";

const char* kPointFragment = R"(#version 330 core
in vec4 f_colour;
out vec4 o_colour;
void main() {
  if (length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
  o_colour = f_colour;
}
)";

// The sources are concatenated (the first holds the #version line).
GLuint compile_shader(GLenum kind, std::initializer_list<const char*> sources, const char* name) {
  const GLuint shader = glCreateShader(kind);
  const std::vector<const char*> parts(sources);
  glShaderSource(shader, GLsizei(parts.size()), parts.data(), nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw Error(std::string("render: shader ") + name + " does not compile: " + log);
  }
  return shader;
}

GLuint link_program(const char* vertex, const char* geometry, std::initializer_list<const char*> fragment,
                    const char* name) {
  const GLuint program = glCreateProgram();
  std::vector<GLuint> shaders = {compile_shader(GL_VERTEX_SHADER, {vertex}, name),
                                 compile_shader(GL_FRAGMENT_SHADER, fragment, name)};
  if (geometry) shaders.push_back(compile_shader(GL_GEOMETRY_SHADER, {geometry}, name));
  for (GLuint s : shaders) glAttachShader(program, s);
  glLinkProgram(program);
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    glDeleteProgram(program);
    throw Error(std::string("render: program ") + name + " does not link: " + log);
  }
  return program;
}

Mat4f look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d f = (target - eye).normalized();
  Eigen::Vector3d s = f.cross(up);
  if (s.norm() < 1e-9) s = f.cross(Eigen::Vector3d::UnitY());  // looking straight along up
  s.normalize();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m.cast<float>();
}

Mat4f perspective(double fov_y_deg, double aspect, double near_m, double far_m) {
  const double f = 1.0 / std::tan(fov_y_deg * M_PI / 360.0);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = f / aspect;
  m(1, 1) = f;
  m(2, 2) = (far_m + near_m) / (near_m - far_m);
  m(2, 3) = 2 * far_m * near_m / (near_m - far_m);
  m(3, 2) = -1;
  return m.cast<float>();
}

Mat4f orthographic(double height_m, double aspect, double near_m, double far_m) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = 2 / (height_m * aspect);
  m(1, 1) = 2 / height_m;
  m(2, 2) = -2 / (far_m - near_m);
  m(2, 3) = -(far_m + near_m) / (far_m - near_m);
  m(3, 3) = 1;
  return m.cast<float>();
}

Mat4f view_projection_of(const Camera& c, double aspect) {
  const Mat4f projection = c.ortho_height_m > 0 ? orthographic(c.ortho_height_m, aspect, c.near_m, c.far_m)
                                                : perspective(c.fov_y_deg, aspect, c.near_m, c.far_m);
  return projection * look_at(c.eye_m, c.target_m, c.up);
}

// A mesh in GL buffers: its triangles in clusters of one colour and one normal direction (mesh.hpp),
// consecutive in the index buffer; parts are the runs of clusters of one colour.
struct GpuMesh {
  struct Part {
    size_t first_cluster = 0, cluster_count = 0;
    Eigen::Vector3f rgb{0, 0, 0};
    bool file_colour = false;  // rgb comes from the file; else the visual's rgba is used
  };
  GLuint vao = 0, vbo = 0, ebo = 0;
  bool faceted = false;  // positions only; lit with face normals
  std::vector<TriangleCluster> clusters;
  std::vector<Part> parts;
  size_t triangles = 0;
};

// Normal directions per mesh: 6 x 4 x 4 cells of about 25 degrees; culling drops about a third of the
// official meshes' triangles before llvmpipe sees them.
constexpr int kNormalBins = 4;

struct DrawItem {
  const GpuMesh* mesh;
  int link;
  Mat4f local;  // visual origin times scale, in the link frame
  Eigen::Vector4f rgba;
};

// A lit-mesh program and its uniform locations.
struct MeshProgram {
  GLuint id = 0;
  GLint model = -1, normal_matrix = -1, view_projection = -1, colour = -1, eye = -1, key_light = -1, fill_light = -1;
  void locate() {
    model = glGetUniformLocation(id, "u_model");
    normal_matrix = glGetUniformLocation(id, "u_normal_matrix");
    view_projection = glGetUniformLocation(id, "u_view_projection");
    colour = glGetUniformLocation(id, "u_colour");
    eye = glGetUniformLocation(id, "u_eye");
    key_light = glGetUniformLocation(id, "u_key_light");
    fill_light = glGetUniformLocation(id, "u_fill_light");
  }
};

struct LineVertex {
  float p[3];
  float c[4];
};

void push_vertex(std::vector<LineVertex>& v, const Eigen::Vector3d& p, const std::array<float, 4>& c) {
  v.push_back({{float(p.x()), float(p.y()), float(p.z())}, {c[0], c[1], c[2], c[3]}});
}

void push_line(std::vector<LineVertex>& v, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
               const std::array<float, 4>& c) {
  v.push_back({{float(a.x()), float(a.y()), float(a.z())}, {c[0], c[1], c[2], c[3]}});
  v.push_back({{float(b.x()), float(b.y()), float(b.z())}, {c[0], c[1], c[2], c[3]}});
}

}  // namespace

struct Renderer::Impl {
  RenderOptions options;
  int width = 0, height = 0;
  OSMesaContext context = nullptr;
  std::vector<uint8_t> buffer;  // RGBA, bottom-up: the OSMesa colour buffer
  MeshProgram smooth_program, faceted_program;
  GLuint line_program = 0, point_program = 0, flat_program = 0;
  GLuint msaa_fbo = 0, msaa_colour = 0, msaa_depth = 0;
  GLuint dynamic_vao = 0, dynamic_vbo = 0;
  std::map<std::string, GpuMesh> file_meshes;
  GpuMesh unit_box, unit_cylinder, unit_sphere;
  std::vector<DrawItem> robot_items;
  size_t robot_links = 0;
  size_t robot_triangle_count = 0;
  std::vector<GLsizei> range_counts;       // draw_mesh's index ranges (kept to reuse their memory)
  std::vector<const void*> range_offsets;
  std::string renderer_name;

  void make_current() {
    if (OSMesaGetCurrentContext() == context) return;
    if (!OSMesaMakeCurrent(context, buffer.data(), GL_UNSIGNED_BYTE, width, height))
      throw Error("render: OSMesaMakeCurrent failed");
  }

  GpuMesh upload(TriangleMesh mesh) {
    GpuMesh g;
    g.faceted = mesh.normals.empty();
    const int floats = g.faceted ? 3 : 6;
    std::vector<float> interleaved;
    interleaved.reserve(mesh.num_vertices() * size_t(floats));
    for (size_t v = 0; v < mesh.num_vertices(); ++v) {
      for (int k = 0; k < 3; ++k) interleaved.push_back(mesh.positions[3 * v + k]);
      for (int k = 0; k < 3 && !g.faceted; ++k) interleaved.push_back(mesh.normals[3 * v + k]);
    }
    g.clusters = cluster_by_normal(mesh, kNormalBins);
    for (size_t c = 0; c < g.clusters.size(); ++c) {
      const uint32_t corner = mesh.indices[3 * size_t(g.clusters[c].first_triangle)];
      std::array<float, 4> rgba{0, 0, 0, -1};
      if (!mesh.colors.empty()) std::copy_n(mesh.colors.begin() + 4 * corner, 4, rgba.begin());
      const Eigen::Vector3f rgb(rgba[0], rgba[1], rgba[2]);
      if (g.parts.empty() || g.parts.back().rgb != rgb || g.parts.back().file_colour != (rgba[3] >= 0))
        g.parts.push_back({c, 0, rgb, rgba[3] >= 0});
      ++g.parts.back().cluster_count;
    }
    g.triangles = mesh.num_triangles();
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(interleaved.size() * sizeof(float)), interleaved.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &g.ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)), mesh.indices.data(), GL_STATIC_DRAW);
    const GLsizei stride = GLsizei(floats * sizeof(float));
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(0));
    if (!g.faceted) {
      glEnableVertexAttribArray(1);
      glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(3 * sizeof(float)));
    }
    glBindVertexArray(0);
    return g;
  }

  void release(GpuMesh& g) {
    if (g.vao) glDeleteVertexArrays(1, &g.vao);
    if (g.vbo) glDeleteBuffers(1, &g.vbo);
    if (g.ebo) glDeleteBuffers(1, &g.ebo);
    g = GpuMesh{};
  }

  // With the mesh's program in use. eye: the camera in the mesh's frame; cull: skip the clusters that
  // face away from it (back-face culling is on).
  void draw_mesh(const GpuMesh& mesh, const Mat4f& model, const Eigen::Vector4f& rgba, const Eigen::Vector3f& eye, bool cull) {
    const MeshProgram& program = mesh.faceted ? faceted_program : smooth_program;
    glUniformMatrix4fv(program.model, 1, GL_FALSE, model.data());
    if (!mesh.faceted) {
      const Eigen::Matrix3f normal_matrix = model.topLeftCorner<3, 3>().inverse().transpose();
      glUniformMatrix3fv(program.normal_matrix, 1, GL_FALSE, normal_matrix.data());
    }
    glBindVertexArray(mesh.vao);
    for (const GpuMesh::Part& part : mesh.parts) {
      range_counts.clear();
      range_offsets.clear();
      size_t next = SIZE_MAX;  // the triangle after the last range
      for (size_t c = part.first_cluster; c < part.first_cluster + part.cluster_count; ++c) {
        const TriangleCluster& cluster = mesh.clusters[c];
        if (cull && cluster.faces_away_from(eye)) continue;
        if (cluster.first_triangle == next) {
          range_counts.back() += GLsizei(3 * cluster.triangle_count);
        } else {
          range_counts.push_back(GLsizei(3 * cluster.triangle_count));
          range_offsets.push_back(reinterpret_cast<const void*>(size_t(cluster.first_triangle) * 3 * sizeof(uint32_t)));
        }
        next = cluster.first_triangle + cluster.triangle_count;
      }
      if (range_counts.empty()) continue;
      const Eigen::Vector3f c = options.use_mesh_colours && part.file_colour ? part.rgb : rgba.head<3>();
      glUniform3f(program.colour, c.x(), c.y(), c.z());
      glMultiDrawElements(GL_TRIANGLES, range_counts.data(), GL_UNSIGNED_INT, range_offsets.data(), GLsizei(range_counts.size()));
    }
  }

  void upload_dynamic(const std::vector<LineVertex>& vertices) {
    glBindVertexArray(dynamic_vao);
    glBindBuffer(GL_ARRAY_BUFFER, dynamic_vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(LineVertex)), vertices.data(), GL_STREAM_DRAW);
  }

  void draw_lines(const std::vector<LineVertex>& vertices, const Mat4f& view_projection, float width_px) {
    if (vertices.empty()) return;
    glUseProgram(line_program);
    glUniformMatrix4fv(glGetUniformLocation(line_program, "u_view_projection"), 1, GL_FALSE, view_projection.data());
    glUniform2f(glGetUniformLocation(line_program, "u_viewport_px"), float(width), float(height));
    glUniform1f(glGetUniformLocation(line_program, "u_width_px"), width_px);
    upload_dynamic(vertices);
    glDrawArrays(GL_LINES, 0, GLsizei(vertices.size()));
  }

  void draw_points(const std::vector<LineVertex>& vertices, const Mat4f& view_projection, float size_px) {
    if (vertices.empty()) return;
    glUseProgram(point_program);
    glUniformMatrix4fv(glGetUniformLocation(point_program, "u_view_projection"), 1, GL_FALSE, view_projection.data());
    glUniform1f(glGetUniformLocation(point_program, "u_size_px"), size_px);
    upload_dynamic(vertices);
    glDrawArrays(GL_POINTS, 0, GLsizei(vertices.size()));
  }

  void draw_triangles(const std::vector<LineVertex>& vertices, const Mat4f& view_projection) {
    if (vertices.empty()) return;
    glUseProgram(flat_program);
    glUniformMatrix4fv(glGetUniformLocation(flat_program, "u_view_projection"), 1, GL_FALSE, view_projection.data());
    upload_dynamic(vertices);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(vertices.size()));
  }

  void draw_trail(const Trail& trail, const std::array<float, 4>& rgba, const Mat4f& view_projection) {
    if (trail.points_m.size() < 2) return;
    if (!trail.predicted.empty() && trail.predicted.size() != trail.points_m.size())
      throw Error("render: trail has " + std::to_string(trail.points_m.size()) + " points but " +
                  std::to_string(trail.predicted.size()) + " predicted flags");
    std::vector<LineVertex> normal, predicted;
    for (size_t i = 1; i < trail.points_m.size(); ++i) {
      const bool is_predicted = !trail.predicted.empty() && trail.predicted[i];
      if (is_predicted) push_line(predicted, trail.points_m[i - 1], trail.points_m[i], options.predicted_rgba);
      else push_line(normal, trail.points_m[i - 1], trail.points_m[i], rgba);
    }
    draw_lines(normal, view_projection, options.trail_width_px);
    draw_lines(predicted, view_projection, options.predicted_width_px);
  }
};

Renderer::Renderer(int width, int height, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()), width_(width), height_(height) {
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw Error("render: size " + std::to_string(width) + "x" + std::to_string(height) + " outside 1..8192");
  if (options.msaa_samples < 0 || options.msaa_samples > 16) throw Error("render: msaa_samples must be in 0..16");
  Impl& m = *impl_;
  m.options = options;
  m.width = width;
  m.height = height;
  // llvmpipe reads its thread count once, when the first context is created in the process.
  if (options.llvmpipe_threads > 0) setenv("LP_NUM_THREADS", std::to_string(options.llvmpipe_threads).c_str(), 0);
  const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                            OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  m.context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (!m.context) throw Error("render: OSMesaCreateContextAttribs failed (need Mesa's OSMesa with OpenGL 3.3 core)");
  std::call_once(g_exit_handler_once, [] { std::atexit(mark_process_exiting); });
  m.buffer.assign(size_t(width) * height * 4, 0);
  m.make_current();
  const char* name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  m.renderer_name = name ? name : "?";

  m.smooth_program.id = link_program(kMeshVertex, nullptr, {kLighting, kMeshFragment}, "mesh");
  m.smooth_program.locate();
  m.faceted_program.id = link_program(kFacetedVertex, nullptr, {kLighting, kFacetedFragment}, "faceted mesh");
  m.faceted_program.locate();
  m.line_program = link_program(kLineVertex, kLineGeometry, {kColourFragment}, "line");
  m.point_program = link_program(kPointVertex, nullptr, {kPointFragment}, "point");
  m.flat_program = link_program(kFlatVertex, nullptr, {kColourFragment}, "flat");

  glGenVertexArrays(1, &m.dynamic_vao);
  glBindVertexArray(m.dynamic_vao);
  glGenBuffers(1, &m.dynamic_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.dynamic_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(LineVertex), reinterpret_cast<void*>(0));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(LineVertex), reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);

  m.unit_box = m.upload(make_unit_box());
  m.unit_cylinder = m.upload(make_unit_cylinder());
  m.unit_sphere = m.upload(make_unit_sphere());

  if (options.msaa_samples > 1) {
    glGenFramebuffers(1, &m.msaa_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, m.msaa_fbo);
    glGenRenderbuffers(1, &m.msaa_colour);
    glBindRenderbuffer(GL_RENDERBUFFER, m.msaa_colour);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, options.msaa_samples, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m.msaa_colour);
    glGenRenderbuffers(1, &m.msaa_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, m.msaa_depth);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, options.msaa_samples, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.msaa_depth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("render: multisampled framebuffer with " + std::to_string(options.msaa_samples) +
                  " samples is not supported; use msaa_samples = 0");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04x", e);
    throw Error(std::string("render: GL error ") + hex + " while setting up the context");
  }
}

Renderer::~Renderer() {
  if (!impl_ || !impl_->context || g_process_exiting) return;
  Impl& m = *impl_;
  OSMesaMakeCurrent(m.context, m.buffer.data(), GL_UNSIGNED_BYTE, m.width, m.height);
  for (auto& [path, mesh] : m.file_meshes) m.release(mesh);
  m.release(m.unit_box);
  m.release(m.unit_cylinder);
  m.release(m.unit_sphere);
  glDeleteBuffers(1, &m.dynamic_vbo);
  glDeleteVertexArrays(1, &m.dynamic_vao);
  if (m.msaa_fbo) {
    glDeleteFramebuffers(1, &m.msaa_fbo);
    glDeleteRenderbuffers(1, &m.msaa_colour);
    glDeleteRenderbuffers(1, &m.msaa_depth);
  }
  glDeleteProgram(m.smooth_program.id);
  glDeleteProgram(m.faceted_program.id);
  glDeleteProgram(m.line_program);
  glDeleteProgram(m.point_program);
  glDeleteProgram(m.flat_program);
  OSMesaDestroyContext(m.context);
}

void Renderer::set_robot(const RobotModel& robot) {
  Impl& m = *impl_;
  m.make_current();
  std::vector<DrawItem> items;
  size_t triangles = 0;
  double cell_m = m.options.mesh_cell_m;
  if (cell_m < 0) {  // 1.4 pixels of the default view at its target distance
    const Camera view = Camera::default_view();
    const double pixel_m = 2 * (view.eye_m - view.target_m).norm() * std::tan(view.fov_y_deg * M_PI / 360) / m.height;
    cell_m = std::min(0.005, 1.4 * pixel_m);
  }
  for (size_t l = 0; l < robot.links.size(); ++l) {
    for (const Geometry& g : robot.links[l].visuals) {
      const GpuMesh* mesh = nullptr;
      Eigen::Vector3d scale(1, 1, 1);
      switch (g.type) {
        case Geometry::Type::Mesh: {
          auto it = m.file_meshes.find(g.mesh_path);
          if (it == m.file_meshes.end()) {
            TriangleMesh loaded;
            try {
              loaded = load_mesh_file(g.mesh_path);
              const bool faceted = has_face_normals(loaded);
              if (cell_m > 0)  // the cell in the file's units (meshes may be scaled)
                loaded = simplify_by_clustering(loaded, float(cell_m / g.mesh_scale.cwiseAbs().maxCoeff()));
              if (faceted) loaded = share_faceted_vertices(loaded);  // simplified too: faceted as the file
            } catch (const Error& e) {
              throw Error("render: link '" + robot.links[l].name + "': " + e.what());
            }
            it = m.file_meshes.emplace(g.mesh_path, m.upload(loaded)).first;
          }
          mesh = &it->second;
          scale = g.mesh_scale;
          break;
        }
        case Geometry::Type::Box: mesh = &m.unit_box; scale = g.box_size; break;
        case Geometry::Type::Cylinder: mesh = &m.unit_cylinder; scale = Eigen::Vector3d(g.radius, g.radius, g.length); break;
        case Geometry::Type::Sphere: mesh = &m.unit_sphere; scale = Eigen::Vector3d::Constant(g.radius); break;
      }
      if ((scale.array() <= 0).any())
        throw Error("render: link '" + robot.links[l].name + "' has a visual with a zero or negative size");
      const Eigen::Affine3d local = g.origin * Eigen::Scaling(scale);
      items.push_back({mesh, int(l), local.matrix().cast<float>(), g.rgba.cast<float>()});
      triangles += mesh->triangles;
    }
  }
  m.robot_items = std::move(items);
  m.robot_links = robot.links.size();
  m.robot_triangle_count = triangles;
}

bool Renderer::project(const Camera& camera, const Eigen::Vector3d& point_m, Eigen::Vector3d& pixel) const {
  const Eigen::Vector4f p(float(point_m.x()), float(point_m.y()), float(point_m.z()), 1.0f);
  if ((look_at(camera.eye_m, camera.target_m, camera.up) * p).z() >= 0) return false;  // behind the eye
  const Eigen::Vector4f clip = view_projection_of(camera, double(width_) / height_) * p;
  const Eigen::Vector3f ndc = clip.head<3>() / clip.w();
  pixel = Eigen::Vector3d((ndc.x() + 1) * 0.5 * width_, (1 - ndc.y()) * 0.5 * height_, ndc.z());
  return true;
}

void Renderer::draw(const FrameState& state) {
  Impl& m = *impl_;
  const RenderOptions& o = m.options;
  if (!state.link_poses.empty() && state.link_poses.size() != m.robot_links)
    throw Error("render: frame has " + std::to_string(state.link_poses.size()) + " link poses, the robot has " +
                std::to_string(m.robot_links) + " links");
  m.make_current();
  const Camera& cam = state.camera;
  if ((cam.eye_m - cam.target_m).norm() < 1e-9) throw Error("render: camera eye and target coincide");
  const Mat4f view_projection = view_projection_of(cam, double(m.width) / m.height);

  glBindFramebuffer(GL_FRAMEBUFFER, m.msaa_fbo);  // 0 without MSAA: the OSMesa buffer
  glViewport(0, 0, m.width, m.height);
  glClearColor(o.background[0], o.background[1], o.background[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);

  if (o.draw_floor) {  // the z = 0 plane, coloured as the mesh shader would light it (normal +z)
    const Eigen::Vector3f base(0.80f, 0.81f, 0.83f);
    const Eigen::Vector3f key = Eigen::Vector3f(0.35f, -0.45f, 1.0f).normalized();
    const float fill = std::max(0.0f, float((cam.eye_m - cam.target_m).normalized().z()));
    const Eigen::Vector3f c = (base * (0.30f + 0.55f * key.z() + 0.30f * fill)).cwiseMin(1.0f);
    const std::array<float, 4> rgba{c.x(), c.y(), c.z(), 1.0f};
    const double e = o.grid_half_extent_m;
    const Eigen::Vector3d corners[4] = {{-e, -e, 0}, {e, -e, 0}, {e, e, 0}, {-e, e, 0}};
    std::vector<LineVertex> floor;
    for (int k : {0, 1, 2, 0, 2, 3}) push_vertex(floor, corners[k], rgba);
    m.draw_triangles(floor, view_projection);
  }

  // Lit geometry: the robot, faceted meshes first, then smooth ones (one program switch).
  if (!state.link_poses.empty()) {
    const Eigen::Vector3f eye = cam.eye_m.cast<float>();
    const Eigen::Vector3f key = Eigen::Vector3f(0.35f, -0.45f, 1.0f).normalized();
    const Eigen::Vector3f fill = (cam.eye_m - cam.target_m).normalized().cast<float>();
    // Clusters are culled against the eye; an orthographic view looks along parallel rays, as from afar.
    const Eigen::Vector3f cull_eye = cam.ortho_height_m > 0 ? Eigen::Vector3f(cam.target_m.cast<float>() + 1e4f * fill) : eye;
    if (o.cull_back_faces) glEnable(GL_CULL_FACE);  // halves triangle setup, which llvmpipe does on this thread
    for (const bool faceted : {true, false}) {
      const MeshProgram& program = faceted ? m.faceted_program : m.smooth_program;
      glUseProgram(program.id);
      glUniformMatrix4fv(program.view_projection, 1, GL_FALSE, view_projection.data());
      glUniform3f(program.eye, eye.x(), eye.y(), eye.z());
      glUniform3f(program.key_light, key.x(), key.y(), key.z());
      glUniform3f(program.fill_light, fill.x(), fill.y(), fill.z());
      for (const DrawItem& item : m.robot_items) {
        if (item.mesh->faceted != faceted) continue;
        const Mat4f model = state.link_poses[size_t(item.link)].matrix().cast<float>() * item.local;
        // A mirroring transform (negative scale) turns the winding inside out.
        glFrontFace(model.topLeftCorner<3, 3>().determinant() < 0 ? GL_CW : GL_CCW);
        const Eigen::Vector3f eye_local = (model.inverse() * cull_eye.homogeneous()).head<3>();
        m.draw_mesh(*item.mesh, model, item.rgba, eye_local, o.cull_back_faces);
      }
    }
    glFrontFace(GL_CCW);
    glDisable(GL_CULL_FACE);
  }

  // Lines: grid, workspace box, trails.
  std::vector<LineVertex> lines;
  if (o.draw_grid) {
    const std::array<float, 4> grid_rgba{0.62f, 0.64f, 0.68f, 1.0f};
    const int steps = int(std::lround(o.grid_half_extent_m / o.grid_step_m));
    const double ext = steps * o.grid_step_m, z = 0.0005;
    for (int i = -steps; i <= steps; ++i) {
      const double c = i * o.grid_step_m;
      push_line(lines, {c, -ext, z}, {c, ext, z}, grid_rgba);
      push_line(lines, {-ext, c, z}, {ext, c, z}, grid_rgba);
    }
    m.draw_lines(lines, view_projection, 1.0f);
    lines.clear();
  }
  if (o.draw_workspace) {
    const std::array<float, 4> box_rgba{0.20f, 0.30f, 0.50f, 1.0f};
    const Eigen::Vector3d lo = o.workspace_origin_m + o.workspace_lo_mm * 1e-3;
    const Eigen::Vector3d hi = o.workspace_origin_m + o.workspace_hi_mm * 1e-3;
    auto corner = [&](int k) { return Eigen::Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z()); };
    for (int a = 0; a < 8; ++a)
      for (int bit = 1; bit < 8; bit <<= 1)
        if (!(a & bit)) push_line(lines, corner(a), corner(a | bit), box_rgba);
    m.draw_lines(lines, view_projection, 1.5f);
    lines.clear();
  }
  if (!state.guide_segments_m.empty()) {
    for (size_t k = 0; k + 1 < state.guide_segments_m.size(); k += 2)
      push_line(lines, state.guide_segments_m[k], state.guide_segments_m[k + 1], o.guide_rgba);
    m.draw_lines(lines, view_projection, 1.5f);
    lines.clear();
  }
  // Trails and transmitted markers: visible parts first, then the parts hidden behind the arm (the hand
  // sits right above the path it follows) blended at 45 % so the path never disappears.
  glEnable(GL_PROGRAM_POINT_SIZE);
  std::vector<LineVertex> points;
  for (const auto& p : state.sent_markers_m) push_vertex(points, p, o.sent_rgba);
  for (int pass = 0; pass < (o.blend_hidden_trails ? 2 : 1); ++pass) {
    if (pass == 1) {
      glDepthFunc(GL_GREATER);
      glDepthMask(GL_FALSE);
      glEnable(GL_BLEND);
      glBlendColor(0, 0, 0, 0.45f);
      glBlendFunc(GL_CONSTANT_ALPHA, GL_ONE_MINUS_CONSTANT_ALPHA);
    }
    // The hand's (wider when predicted) under the pen's, so both stay visible where they coincide.
    m.draw_trail(state.hand_trail, o.hand_rgba, view_projection);
    m.draw_trail(state.pen_trail, o.pen_rgba, view_projection);
    m.draw_points(points, view_projection, o.marker_px);
  }
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LEQUAL);
  points.clear();

  // The current pen and hand positions on top of everything.
  for (const auto* trail : {&state.pen_trail, &state.hand_trail}) {
    if (trail->points_m.empty()) continue;
    push_vertex(points, trail->points_m.back(), trail == &state.pen_trail ? o.pen_rgba : o.hand_rgba);
  }
  glDisable(GL_DEPTH_TEST);
  m.draw_points(points, view_projection, 2.0f * o.marker_px);

  // Overlay text in pixel coordinates (y down).
  if (!state.overlay_lines.empty()) {
    const StrokeFont& font = StrokeFont::default_font();
    std::vector<Eigen::Vector2f> segments;
    const float cap = o.text_cap_px > 0 ? o.text_cap_px : std::max(8.0f, 14.0f * float(m.height) / 480.0f);
    const float left = 0.8f * cap;
    for (size_t i = 0; i < state.overlay_lines.size(); ++i)
      font.layout(state.overlay_lines[i], Eigen::Vector2f(left, 1.8f * cap * float(i + 1)), cap, segments);
    for (size_t k = 0; k + 1 < segments.size(); k += 2)
      push_line(lines, Eigen::Vector3d(segments[k].x(), segments[k].y(), 0), Eigen::Vector3d(segments[k + 1].x(), segments[k + 1].y(), 0), o.text_rgba);
    Mat4f pixels_to_clip = Mat4f::Identity();
    pixels_to_clip(0, 0) = 2.0f / float(m.width);
    pixels_to_clip(0, 3) = -1.0f;
    pixels_to_clip(1, 1) = -2.0f / float(m.height);
    pixels_to_clip(1, 3) = 1.0f;
    m.draw_lines(lines, pixels_to_clip, std::max(1.2f, cap / 9.0f));
  }

  if (m.msaa_fbo) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, m.msaa_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, m.width, m.height, 0, 0, m.width, m.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glFinish();
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04x", e);
    throw Error(std::string("render: GL error ") + hex + " while drawing");
  }
}

void Renderer::read_rgb(uint8_t* rgb) const {
  const uint8_t* src = impl_->buffer.data();
  for (int y = 0; y < height_; ++y) {
    const uint8_t* row = src + size_t(height_ - 1 - y) * width_ * 4;
    uint8_t* out = rgb + size_t(y) * width_ * 3;
    for (int x = 0; x < width_; ++x) {
      out[3 * x] = row[4 * x];
      out[3 * x + 1] = row[4 * x + 1];
      out[3 * x + 2] = row[4 * x + 2];
    }
  }
}

const uint8_t* Renderer::rgba_bottom_up() const { return impl_->buffer.data(); }

void Renderer::save_png(const std::string& path) const {
  std::vector<uint8_t> rgb(size_t(width_) * height_ * 3);
  read_rgb(rgb.data());
  write_png_rgb(path, width_, height_, rgb.data());
}

size_t Renderer::robot_triangles() const { return impl_->robot_triangle_count; }
std::string Renderer::gl_renderer() const { return impl_->renderer_name; }

}  // namespace isc3
