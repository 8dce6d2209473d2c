// Mesh loading through assimp and the unit primitives. See mesh.hpp.
#include "render/mesh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <tuple>
#include <unordered_map>

#include <Eigen/Geometry>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "core/error.hpp"

namespace isc3 {

namespace {

// Alpha < 0 marks "no colour in the file" so that the renderer uses the visual's rgba for those vertices.
constexpr float kNoColourAlpha = -1.0f;

void append_node(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, TriangleMesh& out,
                 bool& any_colour) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  aiMatrix3x3 normal_matrix(transform);
  normal_matrix.Inverse().Transpose();
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[k]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    // The material's diffuse colour, unless it is assimp's placeholder (STL, OBJ without .mtl).
    aiColor4D diffuse(0, 0, 0, kNoColourAlpha);
    if (mesh.mMaterialIndex < scene.mNumMaterials) {
      const aiMaterial& mat = *scene.mMaterials[mesh.mMaterialIndex];
      aiString name;
      mat.Get(AI_MATKEY_NAME, name);
      aiColor4D c;
      if (std::string(name.C_Str()) != AI_DEFAULT_MATERIAL_NAME && mat.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
        float opacity = 1.0f;
        mat.Get(AI_MATKEY_OPACITY, opacity);
        diffuse = aiColor4D(c.r, c.g, c.b, std::clamp(opacity, 0.0f, 1.0f));
      }
    }
    const bool vertex_colours = mesh.HasVertexColors(0);
    const uint32_t base = static_cast<uint32_t>(out.num_vertices());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      aiVector3D n = mesh.HasNormals() ? normal_matrix * mesh.mNormals[v] : aiVector3D(0, 0, 1);
      n.NormalizeSafe();
      out.positions.insert(out.positions.end(), {p.x, p.y, p.z});
      out.normals.insert(out.normals.end(), {n.x, n.y, n.z});
      const aiColor4D c = vertex_colours ? mesh.mColors[0][v] : diffuse;
      out.colors.insert(out.colors.end(), {c.r, c.g, c.b, c.a});
      if (c.a >= 0) any_colour = true;
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.indices.insert(out.indices.end(), {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) append_node(scene, *node.mChildren[c], transform, out, any_colour);
}

void push_vertex(TriangleMesh& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  m.positions.insert(m.positions.end(), {p.x(), p.y(), p.z()});
  m.normals.insert(m.normals.end(), {n.x(), n.y(), n.z()});
}

}  // namespace

Eigen::Vector3f TriangleMesh::bounds_lo() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY);
  for (size_t i = 0; i + 2 < positions.size(); i += 3) lo = lo.cwiseMin(Eigen::Vector3f(positions[i], positions[i + 1], positions[i + 2]));
  return lo;
}

Eigen::Vector3f TriangleMesh::bounds_hi() const {
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(-INFINITY);
  for (size_t i = 0; i + 2 < positions.size(); i += 3) hi = hi.cwiseMax(Eigen::Vector3f(positions[i], positions[i + 1], positions[i + 2]));
  return hi;
}

TriangleMesh load_mesh_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error("mesh file not found: " + path);
  Assimp::Importer importer;
  // URDF meshes are authored in the robot's frame (Z up); assimp would otherwise rotate COLLADA to Y up.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                     aiProcess_GenSmoothNormals | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw Error("cannot read mesh " + path + ": " + importer.GetErrorString());
  TriangleMesh out;
  bool any_colour = false;
  append_node(*scene, *scene->mRootNode, aiMatrix4x4(), out, any_colour);
  if (out.indices.empty()) throw Error("mesh " + path + " has no triangles");
  if (!any_colour) out.colors.clear();
  return out;
}

TriangleMesh simplify_by_clustering(const TriangleMesh& mesh, float cell_m) {
  if (!(cell_m > 0)) return mesh;
  const size_t n = mesh.num_vertices();
  auto cell_key = [&](size_t v) {
    const auto q = [&](int k) { return static_cast<int64_t>(std::floor(mesh.positions[3 * v + k] / cell_m)) & 0x1FFFFF; };
    return (q(0) << 42) | (q(1) << 21) | q(2);
  };
  // 0..5: the normal's dominant axis and sign, so that creases of about 90 degrees stay sharp.
  auto normal_bucket = [&](size_t v) {
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(mesh.normals[3 * v + k]) > std::abs(mesh.normals[3 * v + axis])) axis = k;
    return axis * 2 + (mesh.normals[3 * v + axis] < 0 ? 1 : 0);
  };
  std::unordered_map<int64_t, uint32_t> cells;  // cell -> cell index
  std::vector<Eigen::Vector3d> cell_sum;
  std::vector<int> cell_count;
  std::vector<uint32_t> cell_of(n);
  for (size_t v = 0; v < n; ++v) {
    auto [it, fresh] = cells.emplace(cell_key(v), static_cast<uint32_t>(cell_sum.size()));
    if (fresh) {
      cell_sum.emplace_back(0, 0, 0);
      cell_count.push_back(0);
    }
    cell_of[v] = it->second;
    cell_sum[it->second] += Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
    ++cell_count[it->second];
  }
  // Output vertices keyed by (cell, normal bucket, colour).
  struct KeyHash {
    size_t operator()(const std::tuple<uint32_t, int, uint32_t>& k) const {
      return std::hash<uint64_t>()((uint64_t(std::get<0>(k)) << 32) ^ (uint64_t(std::get<1>(k)) << 28) ^ std::get<2>(k));
    }
  };
  std::unordered_map<std::tuple<uint32_t, int, uint32_t>, uint32_t, KeyHash> out_index;
  std::unordered_map<uint64_t, uint32_t> colour_ids;
  auto colour_id = [&](size_t v) -> uint32_t {
    if (mesh.colors.empty()) return 0;
    uint64_t key = 0;
    for (int k = 0; k < 4; ++k) key = key * 1021 + static_cast<uint64_t>(std::lround((mesh.colors[4 * v + k] + 1.0f) * 500.0f));
    return colour_ids.emplace(key, static_cast<uint32_t>(colour_ids.size())).first->second;
  };
  TriangleMesh out;
  std::vector<uint32_t> remap(n);
  std::vector<Eigen::Vector3f> normal_sum;
  for (size_t v = 0; v < n; ++v) {
    const auto key = std::make_tuple(cell_of[v], normal_bucket(v), colour_id(v));
    auto [it, fresh] = out_index.emplace(key, static_cast<uint32_t>(out.num_vertices()));
    if (fresh) {
      const Eigen::Vector3d p = cell_sum[cell_of[v]] / cell_count[cell_of[v]];
      out.positions.insert(out.positions.end(), {float(p.x()), float(p.y()), float(p.z())});
      out.normals.insert(out.normals.end(), {0, 0, 0});
      normal_sum.emplace_back(0, 0, 0);
      if (!mesh.colors.empty()) out.colors.insert(out.colors.end(), mesh.colors.begin() + 4 * v, mesh.colors.begin() + 4 * v + 4);
    }
    remap[v] = it->second;
    normal_sum[it->second] += Eigen::Vector3f(mesh.normals[3 * v], mesh.normals[3 * v + 1], mesh.normals[3 * v + 2]);
  }
  for (size_t v = 0; v < normal_sum.size(); ++v) {
    const Eigen::Vector3f nrm = normal_sum[v].norm() > 1e-12f ? normal_sum[v].normalized() : Eigen::Vector3f(0, 0, 1);
    for (int k = 0; k < 3; ++k) out.normals[3 * v + k] = nrm[k];
  }
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t a = remap[mesh.indices[t]], b = remap[mesh.indices[t + 1]], c = remap[mesh.indices[t + 2]];
    // Collapsed: two corners in one cell (whatever their normal buckets).
    const uint32_t ca = cell_of[mesh.indices[t]], cb = cell_of[mesh.indices[t + 1]], cc = cell_of[mesh.indices[t + 2]];
    if (ca == cb || cb == cc || ca == cc) continue;
    out.indices.insert(out.indices.end(), {a, b, c});
  }
  return out;
}

bool has_face_normals(const TriangleMesh& mesh) {
  if (mesh.normals.empty()) return false;
  const float cos_1deg = 0.99985f;
  size_t checked = 0, off = 0;
  auto vec = [](const std::vector<float>& a, uint32_t v) { return Eigen::Vector3f(a[3 * v], a[3 * v + 1], a[3 * v + 2]); };
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t* c = &mesh.indices[t];
    const Eigen::Vector3f p0 = vec(mesh.positions, c[0]);
    const Eigen::Vector3f face = (vec(mesh.positions, c[1]) - p0).cross(vec(mesh.positions, c[2]) - p0);
    if (!(face.norm() > 0)) continue;  // degenerate: no face normal to compare with
    const Eigen::Vector3f unit = face.normalized();
    ++checked;
    for (int k = 0; k < 3; ++k)
      if (std::abs(unit.dot(vec(mesh.normals, c[k]))) < cos_1deg) {
        ++off;
        break;
      }
  }
  return checked > 0 && off * 100 <= checked;
}

TriangleMesh share_faceted_vertices(const TriangleMesh& mesh) {
  struct Key {
    float p[3], c[4];
    bool operator==(const Key& o) const { return std::memcmp(this, &o, sizeof(Key)) == 0; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint32_t w[7];
      std::memcpy(w, &k, sizeof w);
      uint64_t h = 1469598103934665603ull;
      for (uint32_t x : w) h = (h ^ x) * 1099511628211ull;
      return size_t(h);
    }
  };
  const bool coloured = !mesh.colors.empty();
  std::unordered_map<Key, uint32_t, KeyHash> index_of;
  TriangleMesh out;
  out.indices.reserve(mesh.indices.size());
  for (const uint32_t v : mesh.indices) {
    Key key{};
    for (int k = 0; k < 3; ++k) key.p[k] = mesh.positions[3 * v + k] + 0.0f;  // + 0: -0 and 0 are one position
    for (int k = 0; k < 4 && coloured; ++k) key.c[k] = mesh.colors[4 * v + k];
    auto [it, fresh] = index_of.emplace(key, uint32_t(out.num_vertices()));
    if (fresh) {
      out.positions.insert(out.positions.end(), key.p, key.p + 3);
      if (coloured) out.colors.insert(out.colors.end(), key.c, key.c + 4);
    }
    out.indices.push_back(it->second);
  }
  return out;
}

bool TriangleCluster::faces_away_from(const Eigen::Vector3f& eye) const {
  const Eigen::Vector3f v = centre - eye;
  const float d = v.norm();
  if (!(d > radius)) return false;
  const float to_axis = std::acos(std::clamp(axis.dot(v) / d, -1.0f, 1.0f));
  // The smallest cos(angle(n, p - eye)) over the cone and the sphere is cos(to_axis + cone_angle) - radius / d.
  return to_axis + cone_angle + 1e-4f < std::acos(radius / d);
}

std::vector<TriangleCluster> cluster_by_normal(TriangleMesh& mesh, int bins) {
  if (bins < 1) throw Error("cluster_by_normal: bins must be at least 1");
  const size_t n = mesh.num_triangles();
  auto corner = [&](size_t t, int k) {
    const uint32_t v = mesh.indices[3 * t + size_t(k)];
    return Eigen::Vector3f(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
  };
  std::vector<std::array<float, 4>> colours;
  std::vector<uint64_t> key(n);  // colour, then cell
  std::vector<Eigen::Vector3f> normal(n);
  for (size_t t = 0; t < n; ++t) {
    std::array<float, 4> c{0, 0, 0, 0};
    if (!mesh.colors.empty()) std::copy_n(mesh.colors.begin() + 4 * mesh.indices[3 * t], 4, c.begin());
    const size_t colour = size_t(std::find(colours.begin(), colours.end(), c) - colours.begin());
    if (colour == colours.size()) colours.push_back(c);
    const Eigen::Vector3f face = (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0));
    normal[t] = face.norm() > 0 ? face.normalized() : Eigen::Vector3f::Zero();
    int cell = 0;
    if (normal[t] != Eigen::Vector3f::Zero()) {
      int axis = 0;
      for (int k = 1; k < 3; ++k)
        if (std::abs(normal[t][k]) > std::abs(normal[t][axis])) axis = k;
      const float major = std::abs(normal[t][axis]);
      auto bin = [&](int k) { return std::min(bins - 1, int((normal[t][k] / major + 1) * 0.5f * float(bins))); };
      cell = ((axis * 2 + (normal[t][axis] < 0)) * bins + bin((axis + 1) % 3)) * bins + bin((axis + 2) % 3);
    }
    key[t] = (uint64_t(colour) << 32) | uint64_t(cell);
  }
  std::vector<uint32_t> order(n);
  for (size_t t = 0; t < n; ++t) order[t] = uint32_t(t);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  std::vector<TriangleCluster> clusters;
  std::vector<uint32_t> indices;
  indices.reserve(mesh.indices.size());
  for (size_t i = 0; i < n;) {
    size_t j = i;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero(), lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
    for (; j < n && key[order[j]] == key[order[i]]; ++j) {
      sum += normal[order[j]];
      for (int k = 0; k < 3; ++k) {
        lo = lo.cwiseMin(corner(order[j], k));
        hi = hi.cwiseMax(corner(order[j], k));
        indices.push_back(mesh.indices[3 * size_t(order[j]) + size_t(k)]);
      }
    }
    TriangleCluster c;
    c.first_triangle = uint32_t(i);
    c.triangle_count = uint32_t(j - i);
    c.centre = 0.5f * (lo + hi);
    float angle = 0;
    if (sum.norm() > 0) {
      c.axis = sum.normalized();
      for (size_t k = i; k < j; ++k)
        if (normal[order[k]] != Eigen::Vector3f::Zero()) angle = std::max(angle, std::acos(std::clamp(c.axis.dot(normal[order[k]]), -1.0f, 1.0f)));
    }
    // Degenerate triangles draw nothing, but a cluster of only those (or of opposite faces) is never culled.
    c.cone_angle = sum.norm() > 0 ? angle : 3.2f;
    for (size_t k = i; k < j; ++k)
      for (int q = 0; q < 3; ++q) c.radius = std::max(c.radius, (corner(order[k], q) - c.centre).norm());
    clusters.push_back(c);
    i = j;
  }
  mesh.indices = std::move(indices);
  return clusters;
}

TriangleMesh make_unit_box() {
  TriangleMesh m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      const Eigen::Vector3f u = Eigen::Vector3f::Unit((axis + 1) % 3), w = Eigen::Vector3f::Unit((axis + 2) % 3);
      const uint32_t base = static_cast<uint32_t>(m.num_vertices());
      const Eigen::Vector3f c = 0.5f * n;
      push_vertex(m, c - 0.5f * u - 0.5f * w, n);
      push_vertex(m, c + 0.5f * u - 0.5f * w, n);
      push_vertex(m, c + 0.5f * u + 0.5f * w, n);
      push_vertex(m, c - 0.5f * u + 0.5f * w, n);
      // Counter-clockwise seen from outside: u x w = n for sign +1; flip winding for sign -1.
      if (sign > 0) m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      else m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
  }
  return m;
}

TriangleMesh make_unit_cylinder(int segments) {
  TriangleMesh m;
  const float two_pi = 6.28318530718f;
  // Side: a ring of vertices at each end with radial normals.
  for (int i = 0; i <= segments; ++i) {
    const float a = two_pi * static_cast<float>(i) / static_cast<float>(segments);
    const Eigen::Vector3f radial(std::cos(a), std::sin(a), 0);
    push_vertex(m, radial + Eigen::Vector3f(0, 0, -0.5f), radial);
    push_vertex(m, radial + Eigen::Vector3f(0, 0, 0.5f), radial);
  }
  for (int i = 0; i < segments; ++i) {
    const uint32_t b = static_cast<uint32_t>(2 * i);
    m.indices.insert(m.indices.end(), {b, b + 2, b + 3, b, b + 3, b + 1});
  }
  // Caps: a centre vertex and a ring with axial normals.
  for (int cap = 0; cap < 2; ++cap) {
    const float z = cap == 0 ? -0.5f : 0.5f;
    const Eigen::Vector3f n(0, 0, cap == 0 ? -1.0f : 1.0f);
    const uint32_t centre = static_cast<uint32_t>(m.num_vertices());
    push_vertex(m, Eigen::Vector3f(0, 0, z), n);
    for (int i = 0; i <= segments; ++i) {
      const float a = two_pi * static_cast<float>(i) / static_cast<float>(segments);
      push_vertex(m, Eigen::Vector3f(std::cos(a), std::sin(a), z), n);
    }
    for (int i = 0; i < segments; ++i) {
      const uint32_t r = centre + 1 + static_cast<uint32_t>(i);
      if (cap == 1) m.indices.insert(m.indices.end(), {centre, r, r + 1});
      else m.indices.insert(m.indices.end(), {centre, r + 1, r});
    }
  }
  return m;
}

TriangleMesh make_unit_sphere(int segments, int rings) {
  TriangleMesh m;
  const float pi = 3.14159265359f;
  for (int r = 0; r <= rings; ++r) {
    const float theta = pi * static_cast<float>(r) / static_cast<float>(rings);
    for (int s = 0; s <= segments; ++s) {
      const float phi = 2 * pi * static_cast<float>(s) / static_cast<float>(segments);
      const Eigen::Vector3f p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      push_vertex(m, p, p);
    }
  }
  const uint32_t row = static_cast<uint32_t>(segments + 1);
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = static_cast<uint32_t>(r) * row + static_cast<uint32_t>(s), b = a + row;
      m.indices.insert(m.indices.end(), {a, b, a + 1, a + 1, b, b + 1});
    }
  }
  return m;
}

}  // namespace isc3
