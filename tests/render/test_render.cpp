// Headless rendering checks on known scenes: pixels are where the geometry says, poses change images,
// the same state gives the same bytes, trails and markers land on their projections, files are valid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "render/image_io.hpp"
#include "render/mesh.hpp"
#include "render/renderer.hpp"
#include "render/stroke_font.hpp"
#include "render/video_writer.hpp"
#include "tests/support/franka_meshes.hpp"
#include "tests/support/render_scene.hpp"

namespace fs = std::filesystem;
using namespace isc3;

namespace {

constexpr int kWidth = 320, kHeight = 240;
const std::string kOfficialMeshes = test_support::franka_meshes_dir(ISC3_SOURCE_DIR);  // empty: absent

// A two-link test robot: a grey base box and a red bar that turns about z at 0.1 m height.
RobotModel make_bar_robot() {
  RobotModel robot;
  LinkModel base;
  base.name = "base";
  Geometry base_box;
  base_box.type = Geometry::Type::Box;
  base_box.box_size = {0.2, 0.2, 0.1};
  base_box.origin = Eigen::Translation3d(0, 0, 0.05);
  base_box.rgba = {0.5, 0.5, 0.5, 1};
  base.visuals.push_back(base_box);
  LinkModel bar;
  bar.name = "bar";
  bar.parent_joint = 0;
  Geometry bar_box;
  bar_box.type = Geometry::Type::Box;
  bar_box.box_size = {0.4, 0.06, 0.06};
  bar_box.origin = Eigen::Translation3d(0.2, 0, 0);
  bar_box.rgba = {0.9, 0.1, 0.1, 1};
  bar.visuals.push_back(bar_box);
  Geometry knob;  // a cylinder and a sphere exercise the other primitives
  knob.type = Geometry::Type::Cylinder;
  knob.radius = 0.04;
  knob.length = 0.08;
  knob.rgba = {0.1, 0.1, 0.9, 1};
  bar.visuals.push_back(knob);
  Geometry tip;
  tip.type = Geometry::Type::Sphere;
  tip.radius = 0.05;
  tip.origin = Eigen::Translation3d(0.4, 0, 0);
  tip.rgba = {0.1, 0.8, 0.1, 1};
  bar.visuals.push_back(tip);
  robot.links = {base, bar};
  JointModel j;
  j.name = "turn";
  j.type = JointModel::Type::Revolute;
  j.parent_link = 0;
  j.child_link = 1;
  j.origin = Eigen::Translation3d(0, 0, 0.1);
  j.q_index = 0;
  robot.joints = {j};
  robot.num_q_ = 1;
  return robot;
}

std::vector<Eigen::Isometry3d> bar_poses(double angle_rad) {
  Eigen::Isometry3d bar = Eigen::Translation3d(0, 0, 0.1) * Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ());
  return {Eigen::Isometry3d::Identity(), bar};
}

Camera top_view() {
  // Looking down from above at the origin: x to the right of the image, y up in the image.
  Camera c;
  c.eye_m = {0, -0.01, 2.0};
  c.target_m = {0, 0, 0};
  c.up = {0, 1, 0};
  c.fov_y_deg = 40;
  return c;
}

std::vector<uint8_t> rgb_of(const Renderer& r) {
  std::vector<uint8_t> rgb(size_t(r.width()) * r.height() * 3);
  r.read_rgb(rgb.data());
  return rgb;
}

struct Rgb {
  int r, g, b;
};
Rgb at(const std::vector<uint8_t>& rgb, int width, int x, int y) {
  const uint8_t* p = rgb.data() + (size_t(y) * width + x) * 3;
  return {p[0], p[1], p[2]};
}

// Counts pixels within radius_px of (x, y) that satisfy pred.
template <class Pred>
int count_near(const std::vector<uint8_t>& rgb, int width, int height, const Eigen::Vector3d& px, int radius_px, Pred pred) {
  int n = 0;
  for (int dy = -radius_px; dy <= radius_px; ++dy)
    for (int dx = -radius_px; dx <= radius_px; ++dx) {
      const int x = int(std::floor(px.x())) + dx, y = int(std::floor(px.y())) + dy;
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      if (pred(at(rgb, width, x, y))) ++n;
    }
  return n;
}

bool is_red(Rgb c) { return c.r > 120 && c.g < 70 && c.b < 70; }
bool near_colour(Rgb c, const std::array<float, 4>& want, int tol) {
  return std::abs(c.r - int(want[0] * 255)) <= tol && std::abs(c.g - int(want[1] * 255)) <= tol &&
         std::abs(c.b - int(want[2] * 255)) <= tol;
}


}  // namespace

TEST(Render, ContextIsLlvmpipeWithRequestedSize) {
  Renderer r(kWidth, kHeight);
  EXPECT_EQ(r.width(), kWidth);
  EXPECT_EQ(r.height(), kHeight);
  EXPECT_NE(r.gl_renderer().find("llvmpipe"), std::string::npos) << r.gl_renderer();
}

TEST(Render, ProjectionMatchesCameraGeometry) {
  Renderer r(kWidth, kHeight);
  const Camera cam = top_view();
  Eigen::Vector3d px;
  ASSERT_TRUE(r.project(cam, cam.target_m, px));
  EXPECT_NEAR(px.x(), kWidth / 2.0, 0.5);
  EXPECT_NEAR(px.y(), kHeight / 2.0, 0.5);
  // +x goes right, +y goes up (image y decreases) in the top view; a point behind the camera is rejected.
  Eigen::Vector3d px_x, px_y;
  ASSERT_TRUE(r.project(cam, {0.2, 0, 0}, px_x));
  ASSERT_TRUE(r.project(cam, {0, 0.2, 0}, px_y));
  EXPECT_GT(px_x.x(), px.x() + 20);
  EXPECT_LT(px_y.y(), px.y() - 20);
  EXPECT_FALSE(r.project(cam, {0, 0, 3.0}, px));
  // Vertical extent: at distance 2 m a 40-degree view spans 2 * 2 tan(20 deg) = 1.456 m over 240 px.
  ASSERT_TRUE(r.project(cam, {0, 0.5, 0}, px_y));
  EXPECT_NEAR(kHeight / 2.0 - px_y.y(), 0.5 / 1.4559 * kHeight, 1.5);
}

TEST(Render, OrthographicViewHasOneScale) {
  Renderer r(kWidth, kHeight);
  Camera cam = top_view();
  cam.eye_m = {0, 0, 2.0};  // straight down
  cam.ortho_height_m = 0.6;  // 240 px: 400 px per metre at any depth
  Eigen::Vector3d c, px;
  ASSERT_TRUE(r.project(cam, cam.target_m, c));
  EXPECT_NEAR(c.x(), kWidth / 2.0, 0.5);
  EXPECT_NEAR(c.y(), kHeight / 2.0, 0.5);
  for (const double z : {0.0, 0.5, 1.5}) {
    ASSERT_TRUE(r.project(cam, {0.15, 0.1, z}, px));
    EXPECT_NEAR(px.x() - c.x(), 0.15 * 400, 0.5) << z;
    EXPECT_NEAR(c.y() - px.y(), 0.1 * 400, 0.5) << z;
  }
  EXPECT_FALSE(r.project(cam, cam.eye_m + Eigen::Vector3d(0, 0, 0.5), px));
  // A red box seen from above covers its footprint: 0.1 m = 40 px wide wherever it stands.
  const RobotModel robot = make_bar_robot();
  r.set_robot(robot);
  FrameState s;
  s.camera = cam;
  s.link_poses = robot.link_poses(Eigen::VectorXd::Zero(1));
  r.draw(s);
  std::vector<uint8_t> rgb(kWidth * kHeight * 3);
  r.read_rgb(rgb.data());
  ASSERT_TRUE(r.project(cam, {0.2, 0, 0.1}, px));  // the bar's middle
  const uint8_t* p = &rgb[(size_t(px.y()) * kWidth + size_t(px.x())) * 3];
  EXPECT_GT(p[0], 2 * p[1]);
  ASSERT_TRUE(r.project(cam, {0.2, 0.06, 0.1}, px));  // 0.03 m beyond the bar's side: not red
  p = &rgb[(size_t(px.y()) * kWidth + size_t(px.x())) * 3];
  EXPECT_FALSE(p[0] > 2 * p[1] && p[0] > 100);
}

TEST(Render, ArmIsWhereTheModelSays) {
  Renderer r(kWidth, kHeight);
  r.set_robot(make_bar_robot());
  FrameState s;
  s.camera = top_view();
  for (double angle_deg : {0.0, 90.0, -135.0}) {
    const double a = angle_deg * M_PI / 180;
    s.link_poses = bar_poses(a);
    r.draw(s);
    const auto rgb = rgb_of(r);
    // A point on the bar at 0.25 m from the axis (top face z = 0.13 m) and the opposite point.
    const Eigen::Vector3d on_bar(0.25 * std::cos(a), 0.25 * std::sin(a), 0.13);
    const Eigen::Vector3d off_bar(-0.25 * std::cos(a), -0.25 * std::sin(a), 0.13);
    Eigen::Vector3d px_on, px_off;
    ASSERT_TRUE(r.project(s.camera, on_bar, px_on));
    ASSERT_TRUE(r.project(s.camera, off_bar, px_off));
    EXPECT_EQ(count_near(rgb, kWidth, kHeight, px_on, 1, is_red), 9) << "angle " << angle_deg;
    EXPECT_EQ(count_near(rgb, kWidth, kHeight, px_off, 1, is_red), 0) << "angle " << angle_deg;
    // The sphere at the bar's tip is green, the cylinder on the axis is blue.
    Eigen::Vector3d px_tip, px_axis;
    ASSERT_TRUE(r.project(s.camera, {0.4 * std::cos(a), 0.4 * std::sin(a), 0.15}, px_tip));
    ASSERT_TRUE(r.project(s.camera, {0, 0, 0.14}, px_axis));
    EXPECT_EQ(count_near(rgb, kWidth, kHeight, px_tip, 1, [](Rgb c) { return c.g > 120 && c.r < 80 && c.b < 80; }), 9);
    EXPECT_EQ(count_near(rgb, kWidth, kHeight, px_axis, 1, [](Rgb c) { return c.b > 120 && c.r < 80 && c.g < 80; }), 9);
  }
}

TEST(Render, ChangedPoseChangesTheImageAndSameStateGivesSameBytes) {
  Renderer r(kWidth, kHeight);
  r.set_robot(make_bar_robot());
  FrameState s;
  s.link_poses = bar_poses(0.3);
  r.draw(s);
  const auto first = rgb_of(r);
  r.draw(s);
  EXPECT_EQ(rgb_of(r), first) << "drawing the same state twice must give the same bytes";
  Renderer other(kWidth, kHeight);  // a second context, same options: same bytes too
  other.set_robot(make_bar_robot());
  other.draw(s);
  EXPECT_EQ(rgb_of(other), first);
  RenderOptions smooth;
  smooth.msaa_samples = 4;  // the multisampled path is deterministic too, and differs only at edges
  Renderer aa(kWidth, kHeight, smooth);
  aa.set_robot(make_bar_robot());
  aa.draw(s);
  const auto aa_first = rgb_of(aa);
  aa.draw(s);
  EXPECT_EQ(rgb_of(aa), aa_first);
  EXPECT_NE(aa_first, first);

  s.link_poses = bar_poses(0.6);
  r.draw(s);
  const auto moved = rgb_of(r);
  size_t differing = 0;
  for (size_t i = 0; i < first.size(); i += 3)
    if (std::memcmp(&first[i], &moved[i], 3) != 0) ++differing;
  EXPECT_GT(differing, 200u) << "turning the bar by 0.3 rad must change many pixels";
  EXPECT_LT(differing, first.size() / 3 / 4) << "the background must not change";
}

TEST(Render, TrailsAndMarkersAppearWhereTheTrajectoryIs) {
  RenderOptions o;
  o.draw_grid = false;
  o.draw_workspace = false;
  o.draw_floor = false;
  o.msaa_samples = 0;  // exact colours on the line centres
  Renderer r(kWidth, kHeight, o);
  FrameState s;
  s.camera = top_view();
  const int n = 120;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / (n - 1);
    s.pen_trail.points_m.emplace_back(0.3 * std::cos(t), 0.3 * std::sin(t), 0.1);
    s.hand_trail.points_m.emplace_back(0.15 * std::cos(t), 0.15 * std::sin(t), 0.1);
    s.hand_trail.predicted.push_back(i >= n / 2 ? 1 : 0);  // the second half was predicted
  }
  s.sent_markers_m = {{0.3, 0.3, 0.1}, {-0.3, 0.3, 0.1}};
  r.draw(s);
  const auto rgb = rgb_of(r);
  r.save_png(test_support::render_test_out_dir() + "/trails.png");
  int pen_hits = 0, actual_hits = 0, predicted_hits = 0, checked = 0;
  for (int i = 5; i < n - 5; i += 7) {  // skip the ends, where the head markers sit
    Eigen::Vector3d px;
    ASSERT_TRUE(r.project(s.camera, s.pen_trail.points_m[i], px));
    pen_hits += count_near(rgb, kWidth, kHeight, px, 1, [&](Rgb c) { return near_colour(c, o.pen_rgba, 4); }) > 0;
    ASSERT_TRUE(r.project(s.camera, s.hand_trail.points_m[i], px));
    const bool predicted = i >= n / 2 + 1;
    const auto& want = predicted ? o.predicted_rgba : o.hand_rgba;
    const int hits = count_near(rgb, kWidth, kHeight, px, 1, [&](Rgb c) { return near_colour(c, want, 4); });
    (predicted ? predicted_hits : actual_hits) += hits > 0;
    ++checked;
  }
  EXPECT_EQ(pen_hits, checked);
  EXPECT_EQ(actual_hits + predicted_hits, checked);
  EXPECT_GT(predicted_hits, 3);
  for (const auto& m : s.sent_markers_m) {
    Eigen::Vector3d px;
    ASSERT_TRUE(r.project(s.camera, m, px));
    EXPECT_EQ(count_near(rgb, kWidth, kHeight, px, 1, [&](Rgb c) { return near_colour(c, o.sent_rgba, 4); }), 9);
  }
  // Away from every trail: background.
  Eigen::Vector3d px;
  ASSERT_TRUE(r.project(s.camera, {0.0, 0.0, 0.1}, px));
  EXPECT_EQ(count_near(rgb, kWidth, kHeight, px, 3, [&](Rgb c) { return near_colour(c, {o.background[0], o.background[1], o.background[2], 1}, 2); }), 49);
}

TEST(Render, OverlayTextDrawsOnlyInTheTopLeftCorner) {
  if (!fs::exists(StrokeFont::default_path())) GTEST_SKIP() << "no stroke font at " << StrokeFont::default_path();
  Renderer r(kWidth, kHeight);
  FrameState s;
  r.draw(s);
  const auto plain = rgb_of(r);
  s.overlay_lines = {"PSNR 30.0 dB", "DC 0.25  err 3.1 mm"};
  r.draw(s);
  const auto text = rgb_of(r);
  r.save_png(test_support::render_test_out_dir() + "/overlay.png");
  int changed = 0, changed_outside = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const size_t i = (size_t(y) * kWidth + x) * 3;
      if (std::memcmp(&plain[i], &text[i], 3) == 0) continue;
      ++changed;
      if (y > 60 || x > 240) {
        if (changed_outside < 5) ADD_FAILURE() << "pixel (" << x << ", " << y << ") changed";
        ++changed_outside;
      }
    }
  EXPECT_GT(changed, 150);
  EXPECT_EQ(changed_outside, 0);
}

TEST(Render, StrokeFontLayout) {
  if (!fs::exists(StrokeFont::default_path())) GTEST_SKIP() << "no stroke font";
  const StrokeFont& font = StrokeFont::default_font();
  std::vector<Eigen::Vector2f> segments;
  font.layout("I", {10, 50}, 21, segments);  // Roman simplex 'I': one vertical stroke, cap height 21
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_NEAR(std::abs(segments[0].y() - segments[1].y()), 21.0f, 1e-4);
  EXPECT_NEAR(std::max(segments[0].y(), segments[1].y()), 50.0f, 1e-4);  // standing on the baseline
  EXPECT_GT(font.advance_px("WW", 21), font.advance_px("ii", 21));
  EXPECT_THROW(StrokeFont::load("/nonexistent/font.jhf"), Error);
}

TEST(Render, PngRoundTripAndAtomicWrite) {
  Renderer r(kWidth, kHeight);
  r.set_robot(make_bar_robot());
  FrameState s;
  s.link_poses = bar_poses(1.0);
  r.draw(s);
  const std::string path = test_support::render_test_out_dir() + "/bar.png";
  r.save_png(path);
  const RgbImage image = read_png_rgb(path);
  EXPECT_EQ(image.width, kWidth);
  EXPECT_EQ(image.height, kHeight);
  EXPECT_EQ(image.rgb, rgb_of(r));
  for (const auto& entry : fs::directory_iterator(test_support::render_test_out_dir()))  // no temporary of this file left behind
    EXPECT_NE(entry.path().filename().string().rfind("bar.png.", 0), 0u) << entry.path();
  EXPECT_THROW(read_png_rgb(test_support::render_test_out_dir() + "/missing.png"), Error);
  EXPECT_THROW(r.save_png("/proc/not/writable.png"), Error);
}

TEST(Render, BadInputGivesClearErrors) {
  EXPECT_THROW(Renderer(0, 10), Error);
  Renderer r(64, 48);
  r.set_robot(make_bar_robot());
  FrameState s;
  s.link_poses = {Eigen::Isometry3d::Identity()};  // one pose for two links
  try {
    r.draw(s);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("1 link poses, the robot has 2"), std::string::npos) << e.what();
  }
  s.link_poses.clear();
  s.hand_trail.points_m = {{0, 0, 0}, {1, 0, 0}};
  s.hand_trail.predicted = {0};
  EXPECT_THROW(r.draw(s), Error);
  RobotModel missing = make_bar_robot();
  missing.links[1].visuals[0].type = Geometry::Type::Mesh;
  missing.links[1].visuals[0].mesh_path = "/nonexistent/link.dae";
  try {
    r.set_robot(missing);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/link.dae"), std::string::npos) << e.what();
  }
}

TEST(Render, UnitPrimitivesAreClosedAndCentred) {
  for (const TriangleMesh& m : {make_unit_box(), make_unit_cylinder(), make_unit_sphere()}) {
    EXPECT_NEAR(m.bounds_lo().minCoeff(), -1.0f, 0.51f);
    EXPECT_NEAR((m.bounds_lo() + m.bounds_hi()).norm(), 0.0f, 1e-5f);
    EXPECT_EQ(m.indices.size() % 3, 0u);
    for (uint32_t i : m.indices) ASSERT_LT(i, m.num_vertices());
  }
  EXPECT_EQ(make_unit_box().num_triangles(), 12u);
  EXPECT_NEAR(make_unit_cylinder().bounds_hi().z(), 0.5f, 1e-6f);
}

// A box of size (0.2, 0.12, 0.3) as an OBJ with one normal per face (as the official meshes store them).
std::string write_faceted_box_obj() {
  const std::string path = test_support::render_test_out_dir() + "/faceted_box.obj";
  std::ofstream f(path);
  for (int k = 0; k < 8; ++k) f << "v " << (k & 1 ? 0.1 : -0.1) << " " << (k & 2 ? 0.06 : -0.06) << " " << (k & 4 ? 0.15 : -0.15) << "\n";
  f << "vn -1 0 0\nvn 1 0 0\nvn 0 -1 0\nvn 0 1 0\nvn 0 0 -1\nvn 0 0 1\n";
  // Faces counter-clockwise seen from outside (corners 1-based: index k + 1 for corner bits k).
  const int quads[6][4] = {{1, 5, 7, 3}, {2, 4, 8, 6}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 3, 4, 2}, {5, 6, 8, 7}};
  for (int q = 0; q < 6; ++q)
    f << "f " << quads[q][0] << "//" << q + 1 << " " << quads[q][1] << "//" << q + 1 << " " << quads[q][2] << "//" << q + 1 << "\n"
      << "f " << quads[q][0] << "//" << q + 1 << " " << quads[q][2] << "//" << q + 1 << " " << quads[q][3] << "//" << q + 1 << "\n";
  return path;
}

TEST(Render, FacetedMeshesShareVerticesAndKeepTheirTriangles) {
  const TriangleMesh box = load_mesh_file(write_faceted_box_obj());
  EXPECT_EQ(box.num_triangles(), 12u);
  EXPECT_EQ(box.num_vertices(), 24u);  // one per face corner: the normals differ
  EXPECT_TRUE(has_face_normals(box));
  EXPECT_FALSE(has_face_normals(make_unit_sphere()));  // smooth normals
  const TriangleMesh shared = share_faceted_vertices(box);
  EXPECT_EQ(shared.num_vertices(), 8u);
  EXPECT_TRUE(shared.normals.empty());
  ASSERT_EQ(shared.indices.size(), box.indices.size());
  for (size_t i = 0; i < box.indices.size(); ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(shared.positions[3 * shared.indices[i] + k], box.positions[3 * box.indices[i] + k]) << "corner " << i;
  if (kOfficialMeshes.empty()) return;
  const TriangleMesh link = load_mesh_file(kOfficialMeshes + "/visual/link1.dae");
  EXPECT_TRUE(has_face_normals(link));
  const TriangleMesh link_shared = share_faceted_vertices(link);
  EXPECT_EQ(link_shared.num_triangles(), link.num_triangles());
  EXPECT_LT(link_shared.num_vertices(), link.num_vertices() / 4);  // 37 309 -> about 6 300
}

// Every triangle of a cluster that faces away from an eye shows the eye its back (what back-face culling
// would drop), for eyes all around the mesh; and the test drops a real share of the triangles.
void expect_exact_cluster_culling(TriangleMesh mesh, double distance_m, double min_culled_share) {
  const std::vector<uint32_t> before = mesh.indices;
  const std::vector<TriangleCluster> clusters = cluster_by_normal(mesh, 4);
  // The same triangles, reordered: clusters tile the index buffer.
  uint32_t next = 0;
  for (const TriangleCluster& c : clusters) {
    ASSERT_EQ(c.first_triangle, next);
    next += c.triangle_count;
  }
  ASSERT_EQ(size_t(next), mesh.num_triangles());
  auto sorted_triangles = [](const std::vector<uint32_t>& idx) {
    std::vector<std::array<uint32_t, 3>> t;
    for (size_t i = 0; i + 2 < idx.size(); i += 3) t.push_back({idx[i], idx[i + 1], idx[i + 2]});
    std::sort(t.begin(), t.end());
    return t;
  };
  ASSERT_EQ(sorted_triangles(mesh.indices), sorted_triangles(before));
  auto corner = [&](size_t t, int k) {
    const uint32_t v = mesh.indices[3 * t + size_t(k)];
    return Eigen::Vector3f(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
  };
  const Eigen::Vector3f centre = 0.5f * (mesh.bounds_lo() + mesh.bounds_hi());
  size_t culled = 0, back_facing = 0, seen = 0;
  for (int e = 0; e < 64; ++e) {  // a spiral of directions over the sphere
    const double z = -1 + (2 * e + 1) / 64.0, phi = 2.39996 * e;
    const Eigen::Vector3f eye = centre + float(distance_m) * Eigen::Vector3f(float(std::sqrt(1 - z * z) * std::cos(phi)),
                                                                         float(std::sqrt(1 - z * z) * std::sin(phi)), float(z));
    for (const TriangleCluster& c : clusters) {
      const bool away = c.faces_away_from(eye);
      for (size_t t = c.first_triangle; t < c.first_triangle + c.triangle_count; ++t) {
        const Eigen::Vector3f face = (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0));
        const bool back = face.dot(corner(t, 0) - eye) > 0;
        back_facing += back;
        ++seen;
        if (away) {
          ++culled;
          ASSERT_TRUE(back || face.norm() == 0) << "triangle " << t << " faces eye " << eye.transpose();
        }
      }
    }
  }
  EXPECT_GT(double(culled), min_culled_share * double(seen)) << culled << " culled, " << back_facing << " back-facing of " << seen;
}

TEST(Render, NormalClustersCullOnlyBackFaces) {
  expect_exact_cluster_culling(make_unit_sphere(48, 32), 4.0, 0.3);
  expect_exact_cluster_culling(make_unit_box(), 2.0, 0.3);
  if (kOfficialMeshes.empty()) return;
  for (const char* name : {"link0", "link5", "hand"})  // at the default view's distance and close up
    for (double d : {1.8, 0.4}) expect_exact_cluster_culling(load_mesh_file(kOfficialMeshes + "/visual/" + name + ".dae"), d, 0.2);
}

// A faceted mesh (lit with per-pixel face normals from the position's derivatives) looks like the same
// box drawn with its normals (the unit-box primitive): within 2 levels per channel.
TEST(Render, FacetedMeshLooksLikeTheSameBoxWithNormals) {
  auto robot_with = [](Geometry g) {
    RobotModel robot;
    LinkModel link;
    link.name = "box";
    g.origin = Eigen::Translation3d(0.02, -0.03, 0.2) * Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized());
    g.rgba = {0.8, 0.3, 0.2, 1};
    link.visuals.push_back(g);
    robot.links = {link};
    return robot;
  };
  Geometry mesh;
  mesh.type = Geometry::Type::Mesh;
  mesh.mesh_path = write_faceted_box_obj();
  Geometry box;
  box.type = Geometry::Type::Box;
  box.box_size = {0.2, 0.12, 0.3};
  RenderOptions o;
  o.mesh_cell_m = 0;
  o.draw_grid = o.draw_workspace = false;
  FrameState s;
  s.link_poses = {Eigen::Isometry3d::Identity()};
  s.camera.eye_m = {0.9, -0.6, 0.7};
  s.camera.target_m = {0, 0, 0.2};
  std::vector<uint8_t> images[2];
  for (int k = 0; k < 2; ++k) {
    Renderer r(kWidth, kHeight, o);
    r.set_robot(robot_with(k == 0 ? mesh : box));
    r.draw(s);
    images[k] = rgb_of(r);
  }
  int far_apart = 0, box_pixels = 0;
  for (size_t i = 0; i < images[0].size(); i += 3) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(images[0][i + c]) - int(images[1][i + c])));
    far_apart += d > 2;
    box_pixels += images[1][i] > 2 * images[1][i + 2];  // reddish
  }
  EXPECT_GT(box_pixels, 2000);
  EXPECT_LE(far_apart, 5) << "of " << box_pixels << " box pixels";  // 0 measured
}

TEST(Render, ProjectMeshesLoadWithoutFileColours) {
  const fs::path dir = fs::path(ISC3_SOURCE_DIR) / "assets/panda/meshes/visual";
  if (!fs::exists(dir / "link1.obj")) GTEST_SKIP() << "project meshes not present";
  const TriangleMesh m = load_mesh_file((dir / "link1.obj").string());
  EXPECT_GT(m.num_triangles(), 20u);
  EXPECT_TRUE(m.colors.empty());  // OBJ without materials: the URDF's rgba is used
}

TEST(Render, OfficialColladaMeshesApplyNodeTransformsAndMaterials) {
  if (kOfficialMeshes.empty()) GTEST_SKIP() << "official meshes not found: " << test_support::franka_meshes_search_path();
  const fs::path dir = fs::path(kOfficialMeshes) / "visual";
  // link0 (the base) stands on z = 0 and is about 0.14 m tall in the robot's Z-up frame.
  const TriangleMesh base = load_mesh_file((dir / "link0.dae").string());
  EXPECT_GT(base.num_triangles(), 1000u);
  EXPECT_FALSE(base.colors.empty());
  EXPECT_NEAR(base.bounds_lo().z(), 0.0f, 0.01f);
  EXPECT_GT(base.bounds_hi().z(), 0.12f);
  EXPECT_LT(base.bounds_hi().z(), 0.2f);
  // link1 hangs below its joint frame: from about -0.19 m to +0.06 m in z (joint 1 sits 0.333 m above the base).
  const TriangleMesh l1 = load_mesh_file((dir / "link1.dae").string());
  EXPECT_LT(l1.bounds_lo().z(), -0.15f);
  EXPECT_GT(l1.bounds_hi().z(), 0.0f);
  EXPECT_LT(l1.bounds_hi().z(), 0.08f);
}

TEST(Render, VideoWriterProducesAnMp4) {
  const std::string path = test_support::render_test_out_dir() + "/bar.mp4";
  fs::remove(path);
  Renderer r(kWidth, kHeight);
  r.set_robot(make_bar_robot());
  VideoWriter video(path, kWidth, kHeight, 30);
  FrameState s;
  for (int i = 0; i < 15; ++i) {
    s.link_poses = bar_poses(0.1 * i);
    r.draw(s);
    video.add_frame_rgba(r.rgba_bottom_up());
    EXPECT_FALSE(fs::exists(path)) << "the file appears only when finished";
  }
  video.finish();
  EXPECT_EQ(video.frames(), 15);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  std::ifstream in(path, std::ios::binary);
  char head[12] = {0};
  in.read(head, sizeof head);
  EXPECT_EQ(std::string(head + 4, 4), "ftyp");
  EXPECT_GT(fs::file_size(path), 1000u);
}

TEST(Render, VideoWriterReportsFfmpegFailures) {
  const std::string dir = test_support::render_test_out_dir();
  EXPECT_THROW(VideoWriter(dir + "/odd.mp4", 321, 240, 30), Error);
  EXPECT_THROW(VideoWriter(dir + "/zero.mp4", 320, 240, 0), Error);
  VideoOptions missing;
  missing.ffmpeg = "/nonexistent/ffmpeg";
  try {
    VideoWriter v(dir + "/x.mp4", 320, 240, 30, missing);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot start"), std::string::npos) << e.what();
  }
  VideoOptions bad_preset;
  bad_preset.preset = "no-such-preset";
  const std::string path = dir + "/bad.mp4";
  fs::remove(path);
  try {
    VideoWriter v(path, 320, 240, 30, bad_preset);
    std::vector<uint8_t> frame(320 * 240 * 4, 128);
    for (int i = 0; i < 5; ++i) v.add_frame_rgba(frame.data());
    v.finish();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST(Render, VideoFramesDecodeBackToTheRenderedImageUprightAndInOrder) {
  // Decoding the MP4 with ffmpeg must give back the rendered frames (not upside down, not shuffled),
  // up to H.264's loss.
  const std::string path = test_support::render_test_out_dir() + "/decode.mp4";
  Renderer r(kWidth, kHeight);
  r.set_robot(make_bar_robot());
  std::vector<std::vector<uint8_t>> rendered;
  {
    VideoWriter video(path, kWidth, kHeight, 10);  // (with bottom_up = false this test fails: checked)
    FrameState s;
    s.camera = top_view();
    for (int i = 0; i < 6; ++i) {
      s.link_poses = bar_poses(0.5 * i);
      r.draw(s);
      rendered.push_back(rgb_of(r));
      video.add_frame_rgba(r.rgba_bottom_up());
    }
    video.finish();
  }
  const std::string command = "ffmpeg -hide_banner -loglevel error -i '" + path + "' -f rawvideo -pix_fmt rgb24 -";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::vector<uint8_t> decoded(size_t(kWidth) * kHeight * 3);
  for (size_t f = 0; f < rendered.size(); ++f) {
    ASSERT_EQ(std::fread(decoded.data(), 1, decoded.size(), pipe), decoded.size()) << "frame " << f;
    double same = 0, other = 0;  // mean absolute difference to this frame and to the next one
    const auto& next = rendered[(f + 1) % rendered.size()];
    for (size_t i = 0; i < decoded.size(); ++i) {
      same += std::abs(int(decoded[i]) - int(rendered[f][i]));
      other += std::abs(int(decoded[i]) - int(next[i]));
    }
    same /= double(decoded.size());
    other /= double(decoded.size());
    EXPECT_LT(same, 2.5) << "frame " << f;
    EXPECT_LT(same, 0.5 * other) << "frame " << f;
  }
  pclose(pipe);
}
