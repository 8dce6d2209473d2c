#pragma once
// Off-screen OpenGL rendering (OSMesa, llvmpipe; no display) of the Panda, the workspace and the
// trajectories of one moment. The renderer sees a scene state (FrameState), never the physics.
// Frames: everything is in the robot base frame, metres, z up. No GL types leak from this header.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/robot/robot_model.hpp"

namespace isc3 {

struct Camera {
  Eigen::Vector3d eye_m{1.78, -1.02, 1.08};     // camera position (base frame)
  Eigen::Vector3d target_m{0.32, 0.0, 0.38};   // the point at the image centre
  Eigen::Vector3d up{0, 0, 1};
  double fov_y_deg = 38.0;                     // vertical field of view
  double near_m = 0.05, far_m = 20.0;
  // > 0: an orthographic view whose image is this many metres high (fov_y_deg is then unused): a map
  // of the scene at one scale, e.g. the writing seen from straight above. 0: a perspective view.
  double ortho_height_m = 0;
  // A view of the whole Panda and the workspace box from the front-right, slightly above.
  static Camera default_view() { return Camera{}; }
};

// One polyline with per-point flags: the segment that ends at point i is drawn in the "predicted" style
// when predicted[i] != 0 (predicted may be empty: nothing predicted).
struct Trail {
  std::vector<Eigen::Vector3d> points_m;
  std::vector<uint8_t> predicted;
};

struct FrameState {
  // World poses of robot.links (size links.size()); empty: the robot is not drawn.
  std::vector<Eigen::Isometry3d> link_poses;
  Trail pen_trail;                               // the operator's pen mapped to Panda space (target)
  Trail hand_trail;                              // the hand's path (actual)
  std::vector<Eigen::Vector3d> sent_markers_m;   // pen samples that were transmitted
  std::vector<Eigen::Vector3d> guide_segments_m; // pairs of points: thin lines (e.g. a noise circle)
  std::vector<std::string> overlay_lines;        // text at the top left (e.g. PSNR, DC, error)
  Camera camera = Camera::default_view();
};

struct RenderOptions {
  int msaa_samples = 0;                                   // 4: smoother edges at about 2.5x the CPU per frame
  int llvmpipe_threads = 2;                               // sets LP_NUM_THREADS unless already set; 0 leaves it
  Eigen::Vector3d workspace_origin_m{0.45, 0.0, 0.10};    // Panda-space origin in the base frame
  Eigen::Vector3d workspace_lo_mm{-200, -200, 0};         // the box, relative to the origin
  Eigen::Vector3d workspace_hi_mm{200, 200, 400};
  bool draw_floor = true, draw_grid = true, draw_workspace = true;
  double grid_half_extent_m = 1.0, grid_step_m = 0.1;
  bool blend_hidden_trails = true;                        // trails behind the arm blended in at 45 %
  bool use_mesh_colours = true;                           // file materials over the URDF rgba
  // Mesh simplification by vertex clustering (cell size, m): 0 (the default) draws meshes as loaded;
  // < 0 uses 1.4 pixels at the default view's distance (3.9 mm at 480 rows, 2.6 mm at 720), at most 5 mm.
  double mesh_cell_m = 0;
  bool cull_back_faces = true;                            // robot meshes are closed and wound outward
  std::array<float, 3> background{0.93f, 0.94f, 0.96f};
  std::array<float, 4> pen_rgba{0.10f, 0.35f, 0.90f, 1.0f};
  std::array<float, 4> hand_rgba{0.95f, 0.50f, 0.05f, 1.0f};
  std::array<float, 4> predicted_rgba{0.75f, 0.10f, 0.75f, 1.0f};  // segments the receiver predicted
  std::array<float, 4> sent_rgba{0.05f, 0.65f, 0.25f, 1.0f};
  std::array<float, 4> text_rgba{0.08f, 0.08f, 0.10f, 1.0f};
  std::array<float, 4> guide_rgba{0.35f, 0.35f, 0.40f, 1.0f};
  float trail_width_px = 2.5f, predicted_width_px = 4.0f, marker_px = 4.5f;
  float text_cap_px = 0;                                  // letter height; 0: 14 px per 480 rows (at least 8)
};

class Renderer {
 public:
  // Creates an OSMesa OpenGL 4.5 core context with a width x height RGBA buffer.
  // Throws isc3::Error if OSMesa or the GL version is not available.
  Renderer(int width, int height, const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Loads the robot's visuals (meshes through assimp, one upload per distinct file; boxes, cylinders,
  // spheres). Throws isc3::Error naming a mesh that cannot be read.
  void set_robot(const RobotModel& robot);
  // Renders one frame into the internal buffer. Throws if link_poses has the wrong size.
  void draw(const FrameState& state);

  // The last frame as RGB, rows top-down, into a caller buffer of width*height*3 bytes.
  void read_rgb(uint8_t* rgb) const;
  // The last frame as RGBA, rows bottom-up (OpenGL order); valid until the next draw().
  const uint8_t* rgba_bottom_up() const;
  void save_png(const std::string& path) const;

  // Pixel coordinates (x right, y down, pixel centres at +0.5) of a base-frame point seen by a camera;
  // z is the NDC depth (-1 near .. 1 far); returns false behind the camera.
  bool project(const Camera& camera, const Eigen::Vector3d& point_m, Eigen::Vector3d& pixel) const;

  int width() const { return width_; }
  int height() const { return height_; }
  size_t robot_triangles() const;  // triangles drawn per frame for the robot
  std::string gl_renderer() const; // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_, height_;
};

}  // namespace isc3
