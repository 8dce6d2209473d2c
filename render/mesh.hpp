#pragma once
// Triangle meshes on the CPU: read through assimp (STL, OBJ, COLLADA, ...) or generated (unit box,
// cylinder, sphere). No GL here; render/renderer.cpp uploads these.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace isc3 {

struct TriangleMesh {
  std::vector<float> positions;   // (n x 3) in the file's root frame, node transforms applied (m)
  std::vector<float> normals;     // (n x 3) unit; empty: faceted, each triangle lit with its face normal
  std::vector<float> colors;      // (n x 4) rgba from the file's materials; empty: use the visual's rgba
  std::vector<uint32_t> indices;  // (t x 3)
  size_t num_vertices() const { return positions.size() / 3; }
  size_t num_triangles() const { return indices.size() / 3; }
  Eigen::Vector3f bounds_lo() const;  // axis-aligned bounds of the positions
  Eigen::Vector3f bounds_hi() const;
};

// Reads every mesh of a file into one mesh in the file's root frame: each node's transform chain is
// applied (COLLADA visuals of the Panda carry them), the COLLADA up-axis rotation is not (URDF meshes
// are Z-up already). Per-vertex colours come from the materials' diffuse colours unless the file has
// no real material (STL). Throws isc3::Error naming the file and assimp's message.
TriangleMesh load_mesh_file(const std::string& path);

// Vertex clustering (Rossignac-Borrel): vertices in the same cell_m cube share one position (the cell's
// mean), vertices there with similar normals (same dominant axis direction) and the same colour share
// one vertex, and triangles that collapse are dropped. At 640x480 a pixel covers about 3 mm of the
// robot, so 2 mm cells change no visible edge while the official meshes lose most of their triangles.
TriangleMesh simplify_by_clustering(const TriangleMesh& mesh, float cell_m);

// True when the corners' normals are their triangles' face normals (within 1 degree, for all but 1 % of
// the triangles): the official Franka meshes, whose files repeat every vertex once per face.
bool has_face_normals(const TriangleMesh& mesh);

// The same triangles with the normals dropped (a faceted mesh) and the vertices of equal position and
// colour shared, in order of first use; the official meshes keep a sixth of their vertices.
TriangleMesh share_faceted_vertices(const TriangleMesh& mesh);

// A run of triangles whose faces (geometric normals, counter-clockwise winding) all point within
// cone_angle of axis, their corners inside the sphere (centre, radius).
struct TriangleCluster {
  uint32_t first_triangle = 0, triangle_count = 0;
  Eigen::Vector3f axis{0, 0, 1};
  float cone_angle = 3.2f;  // radians; above pi/2 the cluster never faces away as a whole
  Eigen::Vector3f centre{0, 0, 0};
  float radius = 0;
  // True when every triangle of the cluster shows its back to an eye at `eye` (mesh frame): then
  // back-face culling would drop them all. Conservative: the cone and the sphere bound the triangles.
  bool faces_away_from(const Eigen::Vector3f& eye) const;
};

// Reorders the triangles so that those of one colour (of their first corner) and one normal direction
// (one of 6 x bins x bins cells of a cube around the unit sphere) are consecutive, in file order within
// a cell, and returns those runs, colour by colour; the vertices are unchanged.
std::vector<TriangleCluster> cluster_by_normal(TriangleMesh& mesh, int bins);

// Unit primitives, scaled by the renderer: a cube of side 1 centred at the origin, a cylinder of radius 1
// and length 1 along z centred at the origin (URDF convention), a sphere of radius 1.
TriangleMesh make_unit_box();
TriangleMesh make_unit_cylinder(int segments = 32);
TriangleMesh make_unit_sphere(int segments = 24, int rings = 16);

}  // namespace isc3
