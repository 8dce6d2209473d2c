// The Panda (project URDF, and the official meshes when present) drawn where its kinematics put it,
// and trajectory frames/videos built from per-slot series.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "render/image_io.hpp"
#include "render/mesh.hpp"
#include "render/renderer.hpp"
#include "render/trajectory_video.hpp"
#include "tests/support/franka_meshes.hpp"
#include "tests/support/render_scene.hpp"

namespace fs = std::filesystem;
using namespace isc3;

namespace {

const std::string kUrdf = std::string(ISC3_SOURCE_DIR) + "/assets/panda/panda.urdf";
const std::string kOfficialMeshes = test_support::franka_meshes_dir(ISC3_SOURCE_DIR);  // empty: absent

Eigen::VectorXd ready_pose() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785;  // hand above the workspace, pointing down
  return q;
}


// Every visual of every link painted one flat colour, so that "arm pixels" are easy to recognise.
RobotModel painted(RobotModel robot, const Eigen::Vector4d& rgba) {
  for (auto& link : robot.links)
    for (auto& v : link.visuals) v.rgba = rgba;
  return robot;
}

// Red however it is shaded (the floor and background are grey, the box lines blue).
bool reddish(const uint8_t* p) { return p[0] > 40 && p[0] > 2 * p[1] + 20 && p[0] > 2 * p[2] + 20; }

// Every link's mesh vertices, placed by the kinematics, must project within a pixel of red (arm)
// pixels; the same vertices placed by a different pose (joint 1 turned by 0.8 rad) must mostly not.
void expect_links_where_kinematics_say(const std::string& mesh_dir, const std::string& png_name) {
  const RobotModel robot = painted(RobotModel::load_urdf(kUrdf, mesh_dir), {0.85, 0.05, 0.05, 1});
  RenderOptions o;
  o.use_mesh_colours = false;
  Renderer r(640, 480, o);
  r.set_robot(robot);
  FrameState s;
  s.link_poses = robot.link_poses(ready_pose());
  r.draw(s);
  r.save_png(test_support::render_test_out_dir() + "/" + png_name);
  std::vector<uint8_t> rgb(640 * 480 * 3);
  r.read_rgb(rgb.data());
  auto near_arm = [&](const Eigen::Vector3d& px) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = int(px.x()) + dx, y = int(px.y()) + dy;
        if (x >= 0 && y >= 0 && x < 640 && y < 480 && reddish(&rgb[(size_t(y) * 640 + size_t(x)) * 3])) return true;
      }
    return false;
  };
  Eigen::VectorXd turned = ready_pose();
  turned[0] += 0.8;
  const auto wrong_poses = robot.link_poses(turned);
  int meshes = 0;
  for (size_t l = 0; l < robot.links.size(); ++l) {
    for (const auto& v : robot.links[l].visuals) {
      if (v.type != Geometry::Type::Mesh) continue;
      const TriangleMesh mesh = load_mesh_file(v.mesh_path);
      const size_t n = mesh.num_vertices(), step = std::max<size_t>(1, n / 200);
      int checked = 0, hits = 0, wrong_hits = 0;
      for (size_t i = 0; i < n; i += step) {
        const Eigen::Vector3d p_link = v.origin * Eigen::Vector3d(mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]);
        Eigen::Vector3d px;
        ASSERT_TRUE(r.project(s.camera, s.link_poses[l] * p_link, px));
        ++checked;
        hits += near_arm(px);
        ASSERT_TRUE(r.project(s.camera, wrong_poses[l] * p_link, px));
        wrong_hits += near_arm(px);
      }
      ++meshes;
      EXPECT_GE(hits, 0.97 * checked) << robot.links[l].name << ": " << hits << " of " << checked;
      // Far from joint 1's axis, the turned pose puts a link elsewhere.
      if (robot.links[l].name == "panda_hand" || robot.links[l].name == "panda_link7") {
        EXPECT_LT(wrong_hits, 0.3 * checked) << robot.links[l].name << " (turned pose): " << wrong_hits << " of " << checked;
      }
    }
  }
  EXPECT_GE(meshes, 9);
  // The base stands at the origin: arm pixels there; none 0.5 m to the side.
  Eigen::Vector3d px;
  ASSERT_TRUE(r.project(s.camera, {0, 0, 0.07}, px));
  EXPECT_TRUE(near_arm(px));
  ASSERT_TRUE(r.project(s.camera, {0, 0.5, 0.07}, px));
  EXPECT_FALSE(near_arm(px));
}

SlotSeries circle_series(const RobotModel& robot, int slots) {
  SlotSeries s;
  const int tcp = robot.link_index("panda_hand_tcp");
  for (int i = 0; i < slots; ++i) {
    const double t = i / 120.0;
    Eigen::VectorXd q = ready_pose();
    q[0] = 0.3 * std::sin(2 * t);
    s.q.push_back(q);
    const Eigen::Vector3d tcp_m = robot.link_poses(q)[size_t(tcp)].translation();
    const Eigen::Vector3d hand_mm = (tcp_m - Eigen::Vector3d(0.45, 0, 0.10)) * 1e3;
    s.hand_mm.push_back(hand_mm);
    s.pen_mm.push_back(hand_mm + Eigen::Vector3d(0, 20, 0));
    s.sent.push_back(i % 6 == 0);
    s.predicted.push_back(i % 6 != 0);
    s.error_mm.push_back(20.0);
  }
  s.psnr_db = {30.0};
  return s;
}

}  // namespace

TEST(PandaRender, ProjectMeshesAreWhereTheKinematicsSay) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  expect_links_where_kinematics_say("", "panda_red_project.png");
}

TEST(PandaRender, OfficialMeshesAreWhereTheKinematicsSay) {
  if (!fs::exists(kUrdf) || kOfficialMeshes.empty())
    GTEST_SKIP() << "official meshes not found: " << test_support::franka_meshes_search_path();
  expect_links_where_kinematics_say(kOfficialMeshes, "panda_red_official.png");
}

TEST(PandaRender, DefaultViewShowsTheWorkspaceAndTheArm) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  Renderer r(640, 480);
  const Camera cam = Camera::default_view();
  Eigen::Vector3d px;
  for (int k = 0; k < 8; ++k) {  // workspace box corners, with a margin
    const Eigen::Vector3d c(0.45 + (k & 1 ? 0.2 : -0.2), k & 2 ? 0.2 : -0.2, 0.10 + (k & 4 ? 0.4 : 0.0));
    ASSERT_TRUE(r.project(cam, c, px));
    EXPECT_GT(px.x(), 20);
    EXPECT_LT(px.x(), 620);
    EXPECT_GT(px.y(), 20);
    EXPECT_LT(px.y(), 460);
  }
  for (const auto& pose : robot.link_poses(ready_pose())) {
    ASSERT_TRUE(r.project(cam, pose.translation(), px));
    EXPECT_GT(px.x(), 0);
    EXPECT_LT(px.x(), 640);
    EXPECT_GT(px.y(), 0);
    EXPECT_LT(px.y(), 480);
  }
}

TEST(PandaRender, TrajectoryFrameMapsPandaSpaceToTheBaseFrame) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  const SlotSeries series = circle_series(robot, 240);
  TrajectoryVideoOptions o;
  o.trail_s = 1.0;
  o.scheme = "test";
  const FrameState s = trajectory_frame(robot, series, 200, o);
  ASSERT_EQ(s.pen_trail.points_m.size(), 120u);  // 1 s at 120 Hz, ending at slot 200
  EXPECT_LT((s.pen_trail.points_m.back() - (Eigen::Vector3d(0.45, 0, 0.10) + series.pen_mm[200] * 1e-3)).norm(), 1e-12);
  EXPECT_EQ(s.hand_trail.predicted.size(), 120u);
  EXPECT_EQ(s.sent_markers_m.size(), 20u);  // every 6th slot of 81..200
  ASSERT_EQ(s.overlay_lines.size(), 2u);
  EXPECT_NE(s.overlay_lines[0].find("PSNR 30.0 dB"), std::string::npos) << s.overlay_lines[0];
  EXPECT_NE(s.overlay_lines[1].find("DC 0.169"), std::string::npos) << s.overlay_lines[1];  // 34 of 201
  EXPECT_NE(s.overlay_lines[1].find("error 20.00 mm"), std::string::npos) << s.overlay_lines[1];

  // In the picture: the pen trail's colour near the projection of its newest points.
  const std::string png = test_support::render_test_out_dir() + "/trajectory_frame.png";
  render_trajectory_png(robot, series, 200, png, o);
  const RgbImage image = read_png_rgb(png);
  Renderer probe(o.width, o.height);
  int hits = 0, checked = 0;
  for (size_t i = 20; i + 5 < s.pen_trail.points_m.size(); i += 10) {
    Eigen::Vector3d px;
    ASSERT_TRUE(probe.project(s.camera, s.pen_trail.points_m[i], px));
    ++checked;
    bool hit = false;
    for (int dy = -2; dy <= 2 && !hit; ++dy)
      for (int dx = -2; dx <= 2 && !hit; ++dx) {
        const uint8_t* p = image.pixel(int(px.x()) + dx, int(px.y()) + dy);
        hit = p[2] > 150 && p[0] < 90 && p[1] < 140;  // pen blue (or a green marker next to it)
        hit = hit || (p[1] > 120 && p[0] < 60 && p[2] < 110);
      }
    hits += hit;
  }
  EXPECT_GE(hits, checked - 1) << hits << " of " << checked;
}

TEST(PandaRender, TrajectoryVideoHasOneFramePerFrameInterval) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  const SlotSeries series = circle_series(robot, 120);  // 1 s
  TrajectoryVideoOptions o;
  o.width = 320;
  o.height = 240;
  o.fps = 24;
  int64_t last_progress = 0;
  o.progress = [&](int64_t frame, int64_t) { last_progress = frame; };
  const std::string path = test_support::render_test_out_dir() + "/trajectory.mp4";
  EXPECT_EQ(render_trajectory_video(robot, series, path, o), 24);
  EXPECT_EQ(last_progress, 24);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(fs::file_size(path), 1000u);
}

TEST(PandaRender, TopViewFramesTheWritingAtOneScale) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  SlotSeries series = circle_series(robot, 240);
  series.noise_sigma_mm = {12.0};
  series.warmup_slots = 100;
  for (size_t i = 0; i < series.size(); ++i) series.error_mm[i] = i < 100 ? 50.0 : 10.0;
  const TopViewWindow w = frame_writing({&series});
  double lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
  for (const auto& p : series.pen_mm)
    lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x()), lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
  EXPECT_NEAR(w.centre_mm.x(), 0.5 * (lo_x + hi_x), 1e-9);
  EXPECT_NEAR(w.centre_mm.y(), 0.5 * (lo_y + hi_y), 1e-9);
  EXPECT_NEAR(w.side_mm, std::max(40.0, 1.25 * std::max(hi_x - lo_x, hi_y - lo_y)), 1e-9);

  TrajectoryVideoOptions o;
  o.top_view = true;
  o.scheme = "test";
  const int size = 360;
  const FrameState s = top_view_frame(series, 200, w, size, o);
  ASSERT_EQ(s.pen_trail.points_m.size(), 201u);  // 4 s of trail: all 201 slots so far
  EXPECT_GT(s.camera.ortho_height_m, w.side_mm * 1e-3);
  ASSERT_EQ(s.guide_segments_m.size(), 144u);  // the noise circle: 72 segments of radius 12 mm
  const Eigen::Vector3d pen = s.pen_trail.points_m.back();
  for (const auto& g : s.guide_segments_m) EXPECT_NEAR((g - pen).head<2>().norm(), 0.012, 1e-12);
  ASSERT_EQ(s.overlay_lines.size(), 3u);
  EXPECT_EQ(s.overlay_lines[0], "test   30 dB   t 1.7 s");
  EXPECT_EQ(s.overlay_lines[1], "DC 0.17   S_e 10.0 mm");  // warm-up slots not counted
  EXPECT_EQ(s.overlay_lines[2], "sigma 12 mm: circle, grid 10 mm");
  EXPECT_NE(top_view_frame(series, 50, w, size, o).overlay_lines[1].find("S_e (warm-up)"), std::string::npos);

  // Every pen point lands in the window's square (below the label band) at one scale, the same
  // in x and y; the window's corners land on the picture's bottom corners.
  Renderer probe(size, size);
  const double px_per_mm = size / (s.camera.ortho_height_m * 1e3);
  Eigen::Vector3d a, b;
  ASSERT_TRUE(probe.project(s.camera, s.pen_trail.points_m[0], a));
  for (const auto& p : s.pen_trail.points_m) {
    ASSERT_TRUE(probe.project(s.camera, p, b));
    EXPECT_GT(b.y(), size - w.side_mm * px_per_mm - 0.5);
    EXPECT_NEAR(b.x() - a.x(), (p.x() - s.pen_trail.points_m[0].x()) * 1e3 * px_per_mm, 1e-2);
    EXPECT_NEAR(a.y() - b.y(), (p.y() - s.pen_trail.points_m[0].y()) * 1e3 * px_per_mm, 1e-2);
  }
  const Eigen::Vector3d corner = o.workspace_origin_m + 1e-3 * Eigen::Vector3d(w.centre_mm.x() - w.side_mm / 2, w.centre_mm.y() - w.side_mm / 2, 0);
  ASSERT_TRUE(probe.project(s.camera, corner, b));
  EXPECT_NEAR(b.x(), 0.5 * size - 0.5 * w.side_mm * px_per_mm, 1e-2);
  EXPECT_NEAR(b.y(), size, 1e-2);
}

TEST(PandaRender, GridOfPanelsIsDeterministicAndShowsEachRun) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  std::vector<SlotSeries> runs(4, circle_series(robot, 180));
  for (int k = 0; k < 4; ++k) {
    runs[size_t(k)].noise_sigma_mm = {k < 2 ? 69.3 : 6.9};
    for (auto& p : runs[size_t(k)].hand_mm) p.y() += 5.0 * k;  // each hand somewhere else
  }
  std::vector<PanelRun> panels;
  for (int k = 0; k < 4; ++k) panels.push_back({&runs[size_t(k)], k % 2 ? "hr-madrl" : "case1"});
  TrajectoryVideoOptions o;
  o.width = o.height = 160;
  o.top_view = true;
  const Eigen::Vector2i size = grid_frame_size(panels.size(), 2, o);
  EXPECT_EQ(size, Eigen::Vector2i(640, 320));
  const std::string a = test_support::render_test_out_dir() + "/grid_a.png", b = test_support::render_test_out_dir() + "/grid_b.png";
  render_grid_png(robot, panels, 2, 179, a, o);
  render_grid_png(robot, panels, 2, 179, b, o);  // other renderers, same state: the same bytes
  const RgbImage ia = read_png_rgb(a), ib = read_png_rgb(b);
  ASSERT_EQ(ia.width, 640);
  ASSERT_EQ(ia.height, 320);
  EXPECT_EQ(ia.rgb, ib.rgb);
  // Each panel's top view shows its own pen trail where the top view projects it.
  const TopViewWindow w = frame_writing({&runs[0], &runs[1], &runs[2], &runs[3]});
  Renderer probe(o.height, o.height);
  for (int k = 0; k < 4; ++k) {
    const FrameState s = top_view_frame(runs[size_t(k)], 179, w, o.height, o);
    const int x0 = (k % 2) * 320 + 160, y0 = (k / 2) * 160;
    int hits = 0, checked = 0;
    for (size_t i = 0; i < s.pen_trail.points_m.size(); i += 15) {
      Eigen::Vector3d px;
      ASSERT_TRUE(probe.project(s.camera, s.pen_trail.points_m[i], px));
      ++checked;
      bool hit = false;
      for (int dy = -2; dy <= 2 && !hit; ++dy)
        for (int dx = -2; dx <= 2 && !hit; ++dx) {
          const uint8_t* p = ia.pixel(x0 + int(px.x()) + dx, y0 + int(px.y()) + dy);
          hit = (p[2] > 150 && p[0] < 90 && p[1] < 140) || (p[1] > 120 && p[0] < 60 && p[2] < 110);  // pen or sent
        }
      hits += hit;
    }
    EXPECT_GE(hits, checked - 1) << "panel " << k << ": " << hits << " of " << checked;
  }
  // A changed run changes its panel only (the hand: the window frames the pens).
  runs[3].hand_mm.back().y() += 30;
  render_grid_png(robot, panels, 2, 179, b, o);
  const RgbImage ic = read_png_rgb(b);
  size_t changed_outside = 0, changed_inside = 0;
  for (int y = 0; y < 320; ++y)
    for (int x = 0; x < 640; ++x) {
      const bool differs = std::memcmp(ia.pixel(x, y), ic.pixel(x, y), 3) != 0;
      (x >= 321 && y >= 161 ? changed_inside : changed_outside) += differs;
    }
  EXPECT_GT(changed_inside, 20u);
  EXPECT_EQ(changed_outside, 0u);
  EXPECT_THROW(grid_frame_size(0, 2, o), Error);
  EXPECT_THROW(render_grid_png(robot, panels, 0, 10, b, o), Error);
}

TEST(PandaRender, InconsistentSeriesIsRejectedWithTheField) {
  if (!fs::exists(kUrdf)) GTEST_SKIP() << "no Panda URDF";
  const RobotModel robot = RobotModel::load_urdf(kUrdf);
  SlotSeries series = circle_series(robot, 10);
  series.sent.pop_back();
  try {
    series.validate(robot.num_q());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'sent' has 9 entries, pen_mm has 10"), std::string::npos) << e.what();
  }
  series = circle_series(robot, 10);
  series.q[3] = Eigen::VectorXd::Zero(6);
  EXPECT_THROW(series.validate(robot.num_q()), Error);
  EXPECT_THROW(trajectory_frame(robot, circle_series(robot, 10), 10, TrajectoryVideoOptions{}), Error);
}
