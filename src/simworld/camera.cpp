// The camera (docs/reference/simworld.md §5): a pinhole model whose projection is exactly camera_calibration()'s K
// and extrinsic, rendered by a z-buffer triangle rasterizer with near-plane clipping. Pixel (i, j)
// samples the image point u = i, v = j (OpenCV's integer pixel centres).
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/error.h"
#include "simworld/sensors.h"

namespace sgdrive {
namespace {

using Vec3 = SensorWorld::Vec3;

constexpr double kDeg = M_PI / 180;
constexpr double kNear = 0.2;  // metres; nothing of the scene comes closer to a camera on the roof line

struct Rgb {
  float r = 0, g = 0, b = 0;
};
Rgb mix(Rgb a, Rgb b, float t) { return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}; }
Rgb scale(Rgb a, float s) { return {a.r * s, a.g * s, a.b * s}; }

Vec3 sub(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 cross3(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot3(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Display colours of the static materials (index = Material).
constexpr Rgb kMaterialColor[] = {
    {0.34f, 0.46f, 0.22f},  // grass
    {0.31f, 0.31f, 0.33f},  // road
    {0.38f, 0.38f, 0.39f},  // carpark
    {0.63f, 0.61f, 0.58f},  // walkway
    {0.74f, 0.73f, 0.70f},  // kerb
    {0.90f, 0.90f, 0.88f},  // marking_white
    {0.88f, 0.72f, 0.22f},  // marking_yellow
    {0.70f, 0.62f, 0.52f},  // building
    {0.30f, 0.28f, 0.27f},  // roof
    {0.35f, 0.25f, 0.16f},  // trunk
    {0.18f, 0.34f, 0.14f},  // foliage
    {0.46f, 0.47f, 0.49f},  // pole
    {0.13f, 0.13f, 0.11f},  // signal_housing
};
// How much a material's brightness varies from cell to cell (texture for motion cues).
constexpr float kMaterialVariation[] = {0.16f, 0.04f, 0.05f, 0.05f, 0.03f, 0.0f, 0.0f,
                                        0.45f, 0.2f,  0.1f,  0.3f,  0.0f,  0.0f};

constexpr size_t kMaterials = static_cast<size_t>(Material::signal_housing) + 1;
static_assert(std::size(kMaterialColor) == kMaterials && std::size(kMaterialVariation) == kMaterials);

double hash01(uint64_t a, uint64_t b) { return (derive_seed(a, b) >> 11) * 0x1.0p-53; }

// Row-major 3x3 times vector.
Vec3 apply(const std::array<double, 9>& m, Vec3 v) {
  return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
          m[6] * v.x + m[7] * v.y + m[8] * v.z};
}

// World -> camera for one frame: p_cam = R (p_world - position), computed in double so UTM-sized
// coordinates lose nothing; the projection uses K as camera_calibration() states it.
struct View {
  std::array<double, 9> R;  // rows: the camera's x (right), y (down), z (forward) axes in the world
  Vec3 position;
  double fx, fy, cx, cy;
  int width, height;

  Vec3 to_camera(Vec3 p) const { return apply(R, sub(p, position)); }
};

View make_view(const CameraConfig& config, const EgoStatus& ego, int supersample) {
  CameraCalibration cal = camera_calibration(config);
  const auto& E = cal.sensor2ego_rotation;  // columns: camera axes in the ego frame
  double c = std::cos(ego.pose.heading), s = std::sin(ego.pose.heading);
  View view;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 e{E[axis], E[3 + axis], E[6 + axis]};
    view.R[3 * axis] = c * e.x - s * e.y;
    view.R[3 * axis + 1] = s * e.x + c * e.y;
    view.R[3 * axis + 2] = e.z;
  }
  const auto& t = cal.sensor2ego_translation;
  Vec2 p = ego.pose.apply({t[0], t[1]});
  view.position = {p.x, p.y, t[2]};
  // Pixel i of the k-times finer grid covers k·i .. k·i + k - 1 of the fine one: u_fine = k·u + (k-1)/2.
  double k = supersample;
  view.fx = k * cal.intrinsics[0], view.fy = k * cal.intrinsics[4];
  view.cx = k * cal.intrinsics[2] + (k - 1) / 2, view.cy = k * cal.intrinsics[5] + (k - 1) / 2;
  view.width = config.width * supersample, view.height = config.height * supersample;
  return view;
}

// Colour and inverse-depth buffers with a clipping, z-buffered triangle fill.
class Raster {
 public:
  explicit Raster(const View& view)
      : view_(view), inv_depth_(size_t(view.width) * view.height, 0.0f), color_(inv_depth_.size()) {}

  const std::vector<float>& inv_depth() const { return inv_depth_; }
  std::vector<Rgb>& color() { return color_; }

  // A triangle in camera coordinates, clipped against the near plane.
  void triangle(Vec3 a, Vec3 b, Vec3 c, Rgb color) {
    if (a.z < kNear && b.z < kNear && c.z < kNear) return;
    Vec3 in[3] = {a, b, c}, poly[4];
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      Vec3 p = in[i], q = in[(i + 1) % 3];
      if (p.z >= kNear) poly[n++] = p;
      if ((p.z >= kNear) != (q.z >= kNear)) {
        double t = (kNear - p.z) / (q.z - p.z);
        poly[n++] = {p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t, kNear};
      }
    }
    for (int i = 1; i + 1 < n; ++i) fill(poly[0], poly[i], poly[i + 1], color);
  }

 private:
  struct Projected {
    double u, v, inv_z;
  };
  Projected project(Vec3 p) const {
    return {view_.fx * p.x / p.z + view_.cx, view_.fy * p.y / p.z + view_.cy, 1.0 / p.z};
  }

  // Covers the pixel centres inside the triangle; each row's span comes straight from the three
  // edge inequalities, and 1/z is affine in screen space.
  void fill(Vec3 a3, Vec3 b3, Vec3 c3, Rgb color) {
    Projected p[3] = {project(a3), project(b3), project(c3)};
    double area = (p[1].u - p[0].u) * (p[2].v - p[0].v) - (p[2].u - p[0].u) * (p[1].v - p[0].v);
    if (std::abs(area) < 1e-12) return;
    double sign = area > 0 ? 1 : -1;
    // Edge i is opposite vertex i: E_i(u, v) = A_i u + B_i v + C_i, >= 0 inside.
    double A[3], B[3], C[3];
    for (int i = 0; i < 3; ++i) {
      const Projected &s = p[(i + 1) % 3], &e = p[(i + 2) % 3];
      A[i] = sign * (s.v - e.v), B[i] = sign * (e.u - s.u), C[i] = sign * (s.u * e.v - e.u * s.v);
    }
    double inv_area = 1.0 / std::abs(area);
    double zu = 0, zv = 0, zc = 0;
    for (int i = 0; i < 3; ++i) zu += A[i] * p[i].inv_z, zv += B[i] * p[i].inv_z, zc += C[i] * p[i].inv_z;
    zu *= inv_area, zv *= inv_area, zc *= inv_area;

    double min_v = std::min({p[0].v, p[1].v, p[2].v}), max_v = std::max({p[0].v, p[1].v, p[2].v});
    int y0 = std::max(0, static_cast<int>(std::ceil(min_v)));
    int y1 = std::min(view_.height - 1, static_cast<int>(std::floor(max_v)));
    for (int y = y0; y <= y1; ++y) {
      double lo = 0, hi = view_.width - 1;
      for (int i = 0; i < 3; ++i) {
        double rest = B[i] * y + C[i];
        if (A[i] > 0) lo = std::max(lo, -rest / A[i]);
        else if (A[i] < 0) hi = std::min(hi, -rest / A[i]);
        else if (rest < 0) hi = -1;
      }
      if (lo > hi) continue;
      int x0 = static_cast<int>(std::ceil(lo)), x1 = static_cast<int>(std::floor(hi));
      float* depth = &inv_depth_[size_t(y) * view_.width];
      Rgb* out = &color_[size_t(y) * view_.width];
      double z = zu * x0 + zv * y + zc;
      for (int x = x0; x <= x1; ++x, z += zu)
        if (float(z) > depth[x]) depth[x] = float(z), out[x] = color;
    }
  }

  const View& view_;
  std::vector<float> inv_depth_;
  std::vector<Rgb> color_;
};

Vec3 sun_direction(const Photometry& ph) {
  double e = ph.sun_elevation_deg * kDeg, a = ph.sun_azimuth_deg * kDeg;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

// Sky light from above plus sun on the faces turned to it; `normal` faces the viewer.
float shade(Vec3 normal, Vec3 sun) {
  return float(0.55 + 0.5 * std::max(0.0, dot3(normal, sun)) + 0.12 * std::max(0.0, normal.z));
}

// A colour per vehicle / person from its track token, so the same actor looks the same every frame.
Rgb pick(const std::string& token, std::initializer_list<Rgb> palette) {
  return palette.begin()[hash_string(token) % palette.size()];
}

struct Band {
  double z0, z1;  // fractions of the height
  Rgb color;
};

class Renderer {
 public:
  Renderer(const SensorWorld& world, const WorldSnapshot& snapshot, const CameraConfig& config,
           const Photometry& photometry)
      : world_(world), snapshot_(snapshot), config_(config), ph_(photometry),
        view_(make_view(config, snapshot.ego, config.supersample)), raster_(view_), sun_(sun_direction(photometry)) {
    haze_ = {0.76f, 0.82f, 0.90f};
    Vec3 f{view_.R[6], view_.R[7], view_.R[8]};
    forward_ = Vec2(f.x, f.y).normalized();
    if (forward_.norm() == 0) forward_ = unit(snapshot.ego.pose.heading);
    // Half the horizontal field of view, widened for the image corners of a pitched camera.
    half_angle_ = std::min(M_PI, config.hfov_deg * kDeg / 2 + 10 * kDeg + std::abs(config.pitch_deg) * kDeg);
  }

  Image render(uint64_t noise_seed) {
    draw_background();
    draw_static();
    for (const Actor& a : snapshot_.actors) draw_actor(a);
    draw_signal_lamps();
    return finish(noise_seed);
  }

 private:
  float fog(double depth) const { return float(depth / (depth + ph_.visibility_m)); }

  // Sky gradient above the horizon, far hazy ground below it (beyond max_distance_m).
  void draw_background() {
    Rgb zenith{0.32f, 0.52f, 0.84f};
    Rgb far_ground = mix(kMaterialColor[0], haze_, fog(1.5 * config_.max_distance_m));
    auto& color = raster_.color();
    for (int y = 0; y < view_.height; ++y) {
      // The ray through the image centre column of this row, in the world.
      Vec3 ray{0, (y - view_.cy) / view_.fy, 1};
      double up = view_.R[2] * ray.x + view_.R[5] * ray.y + view_.R[8] * ray.z;
      double elevation = std::asin(std::clamp(up / std::sqrt(dot3(ray, ray)), -1.0, 1.0));
      Rgb c = elevation >= 0 ? mix(haze_, zenith, float(std::pow(std::min(1.0, elevation / (45 * kDeg)), 0.6)))
                             : far_ground;
      std::fill(color.begin() + size_t(y) * view_.width, color.begin() + size_t(y + 1) * view_.width, c);
    }
  }

  // Calls fn(cell) for the cells within range that can reach into the horizontal field of view.
  template <typename Fn>
  void for_visible_cells(double margin, Fn fn) const {
    const double range = config_.max_distance_m, half_cell = world_.cell_size * M_SQRT1_2 + margin;
    Vec2 c{view_.position.x, view_.position.y};
    const double reach = range + margin;
    int x0 = std::max(0, world_.cell_x(c.x - reach)), x1 = std::min(world_.nx - 1, world_.cell_x(c.x + reach));
    int y0 = std::max(0, world_.cell_y(c.y - reach)), y1 = std::min(world_.ny - 1, world_.cell_y(c.y + reach));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        Vec2 q{world_.origin.x + (ix + 0.5) * world_.cell_size, world_.origin.y + (iy + 0.5) * world_.cell_size};
        Vec2 d = q - c;
        double dist = d.norm();
        if (dist > range + half_cell) continue;
        if (dist > half_cell) {
          double angle = std::acos(std::clamp(dot(d, forward_) / dist, -1.0, 1.0));
          if (angle > half_angle_ + std::asin(half_cell / dist)) continue;
        }
        fn(size_t(iy) * world_.nx + ix, ix, iy);
      }
  }

  // A world-frame triangle with a flat colour, shaded by its normal (turned to face the camera).
  void draw_world_triangle(Vec3 a, Vec3 b, Vec3 c, Rgb base, bool lit = true) {
    Rgb color = base;
    if (lit) {
      Vec3 n = cross3(sub(b, a), sub(c, a));
      double len = std::sqrt(dot3(n, n));
      if (len == 0) return;
      n = {n.x / len, n.y / len, n.z / len};
      if (dot3(n, sub(view_.position, a)) < 0) n = {-n.x, -n.y, -n.z};
      color = scale(base, shade(n, sun_));
    }
    raster_.triangle(view_.to_camera(a), view_.to_camera(b), view_.to_camera(c), color);
  }

  void draw_quad(Vec3 a, Vec3 b, Vec3 c, Vec3 d, Rgb color, bool lit = true) {
    draw_world_triangle(a, b, c, color, lit);
    draw_world_triangle(a, c, d, color, lit);
  }

  // An upright box: side faces painted in horizontal bands, the top in one colour.
  void draw_box(const OrientedBox& box, double z0, double z1, const std::vector<Band>& bands, Rgb top) {
    auto corners = box.corners();  // FL, RL, RR, FR
    double h = z1 - z0;
    for (int i = 0; i < 4; ++i) {
      Vec2 p = corners[i], q = corners[(i + 1) % 4];
      for (const Band& band : bands) {
        double lo = z0 + band.z0 * h, hi = z0 + band.z1 * h;
        draw_quad({p.x, p.y, lo}, {q.x, q.y, lo}, {q.x, q.y, hi}, {p.x, p.y, hi}, band.color);
      }
    }
    Vec3 top_corners[4];
    for (int i = 0; i < 4; ++i) top_corners[i] = {corners[i].x, corners[i].y, z1};
    draw_quad(top_corners[0], top_corners[1], top_corners[2], top_corners[3], top);
  }

  // A small rectangle on the front (+1) or rear (-1) face of a box, 2 cm proud of it, centred at
  // lateral offset `lat`, spanning heights z0..z1.
  void draw_face_decal(const OrientedBox& box, int end, double lat, double half_width, double z0, double z1,
                       Rgb color) {
    const SE2& pose = box.center;
    double x = end * (box.length / 2 + 0.02);
    Vec2 a = pose.apply({x, lat - half_width}), b = pose.apply({x, lat + half_width});
    draw_quad({a.x, a.y, z0}, {b.x, b.y, z0}, {b.x, b.y, z1}, {a.x, a.y, z1}, color, false);
  }

  void draw_static() {
    const uint64_t map_salt = 0x5e45;
    const Rgb grass = kMaterialColor[0];
    for_visible_cells(2.5, [&](size_t cell, int ix, int iy) {
      // Grass under everything: procedural, one quad per cell.
      float g = 1 + kMaterialVariation[0] * float(hash01(map_salt, cell) - 0.5);
      double x0 = world_.origin.x + ix * world_.cell_size, y0 = world_.origin.y + iy * world_.cell_size;
      double x1 = x0 + world_.cell_size, y1 = y0 + world_.cell_size;
      draw_quad({x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}, scale(grass, g));
      for (uint32_t k = world_.triangle_start[cell]; k < world_.triangle_start[cell + 1]; ++k) {
        const SensorWorld::Triangle& t = world_.triangles[world_.triangle_items[k]];
        int m = static_cast<int>(t.material);
        float v = 1 + kMaterialVariation[m] * float(hash01(map_salt + m, cell) - 0.5);
        draw_world_triangle(t.v[0], t.v[1], t.v[2], scale(kMaterialColor[m], v));
      }
    });
    for_visible_cells(2.5 + world_.max_solid_radius, [&](size_t cell, int, int) {
      for (uint32_t k = world_.solid_start[cell]; k < world_.solid_start[cell + 1]; ++k) {
        uint32_t id = world_.solid_items[k];
        const SensorWorld::Solid& s = world_.solids[id];
        int m = static_cast<int>(s.material);
        float v = 1 + kMaterialVariation[m] * float(hash01(map_salt + m, id) - 0.5);
        Rgb color = scale(kMaterialColor[m], v);
        if (s.material == Material::building) {
          // Window rows on every storey, so walls are not blank.
          std::vector<Band> bands;
          double h = s.z1 - s.z0;
          for (double floor = 0; floor + 3 <= h; floor += 3) {
            bands.push_back({floor / h, (floor + 1.2) / h, color});
            bands.push_back({(floor + 1.2) / h, (floor + 2.4) / h, {0.2f, 0.25f, 0.3f}});
            bands.push_back({(floor + 2.4) / h, (floor + 3) / h, color});
          }
          double done = bands.empty() ? 0 : std::floor(h / 3) * 3 / h;
          if (done < 1) bands.push_back({done, 1, color});
          draw_box(s.footprint, s.z0, s.z1, bands, color);
        } else {
          draw_box(s.footprint, s.z0, s.z1, {{0, 1, color}}, color);
        }
      }
    });
  }

  void draw_actor(const Actor& a) {
    Vec2 d = a.footprint.center.position() - Vec2{view_.position.x, view_.position.y};
    double radius = 0.5 * std::hypot(a.footprint.length, a.footprint.width);
    if (d.norm() > config_.max_distance_m + radius) return;
    const double h = a.height;
    const OrientedBox& box = a.footprint;
    const std::string& id = a.track_token;
    switch (a.cls) {
      case AgentClass::vehicle: {
        Rgb body = pick(id, {{0.85f, 0.85f, 0.84f}, {0.10f, 0.10f, 0.11f}, {0.60f, 0.62f, 0.64f},
                             {0.38f, 0.39f, 0.40f}, {0.62f, 0.09f, 0.07f}, {0.13f, 0.23f, 0.52f},
                             {0.16f, 0.31f, 0.21f}, {0.72f, 0.63f, 0.48f}, {0.85f, 0.68f, 0.10f}});
        Rgb glass{0.14f, 0.18f, 0.22f}, under{0.08f, 0.08f, 0.08f};
        draw_box(box, 0, h, {{0, 0.15, under}, {0.15, 0.55, body}, {0.55, 0.88, glass}, {0.88, 1, body}}, body);
        double lat = box.width / 2 - 0.3;
        for (double side : {-1.0, 1.0}) {
          draw_face_decal(box, +1, side * lat, 0.18, 0.38 * h, 0.48 * h, {1.0f, 0.97f, 0.85f});
          draw_face_decal(box, -1, side * lat, 0.15, 0.40 * h, 0.50 * h, {0.85f, 0.05f, 0.04f});
        }
        break;
      }
      case AgentClass::pedestrian: {
        Rgb shirt = pick(id, {{0.7f, 0.2f, 0.2f}, {0.2f, 0.3f, 0.6f}, {0.85f, 0.85f, 0.8f}, {0.2f, 0.5f, 0.3f},
                              {0.9f, 0.7f, 0.2f}, {0.3f, 0.3f, 0.3f}});
        Rgb legs = pick(id + "/legs", {{0.15f, 0.17f, 0.25f}, {0.25f, 0.22f, 0.18f}, {0.1f, 0.1f, 0.1f}});
        Rgb skin = pick(id + "/skin", {{0.85f, 0.68f, 0.55f}, {0.55f, 0.38f, 0.26f}, {0.35f, 0.24f, 0.17f}});
        draw_box(box, 0, h, {{0, 0.47, legs}, {0.47, 0.83, shirt}, {0.83, 1, skin}}, {0.12f, 0.1f, 0.08f});
        break;
      }
      case AgentClass::bicycle: {
        Rgb rider = pick(id, {{0.9f, 0.3f, 0.1f}, {0.2f, 0.4f, 0.8f}, {0.9f, 0.9f, 0.2f}, {0.25f, 0.25f, 0.25f}});
        Rgb frame{0.12f, 0.12f, 0.13f};
        draw_box(box, 0, h, {{0, 0.45, frame}, {0.45, 0.86, rider}, {0.86, 1, {0.9f, 0.9f, 0.9f}}}, rider);
        break;
      }
      case AgentClass::traffic_cone: {
        Rgb orange{0.95f, 0.42f, 0.08f}, white{0.95f, 0.95f, 0.95f};
        draw_box(box, 0, h, {{0, 0.5, orange}, {0.5, 0.7, white}, {0.7, 1, orange}}, orange);
        break;
      }
      case AgentClass::barrier: {
        Rgb white{0.92f, 0.92f, 0.9f}, red{0.85f, 0.2f, 0.1f};
        draw_box(box, 0, h, {{0, 0.35, white}, {0.35, 0.65, red}, {0.65, 1, white}}, white);
        break;
      }
      case AgentClass::czone_sign: {
        Rgb post{0.3f, 0.3f, 0.3f}, sign{0.95f, 0.55f, 0.1f};
        draw_box(box, 0, h, {{0, 0.5, post}, {0.5, 1, sign}}, sign);
        break;
      }
      case AgentClass::generic_object: {
        Rgb brown{0.55f, 0.42f, 0.30f};
        draw_box(box, 0, h, {{0, 1, brown}}, brown);
        break;
      }
    }
  }

  // Red / yellow / green lamps on each signal head's face, lit by its connector's state.
  void draw_signal_lamps() {
    std::unordered_map<MapId, TrafficLightState> state;
    for (const TrafficLightStatus& s : snapshot_.traffic_lights) state[s.lane_connector_id] = s.state;
    const Rgb on[3] = {{1.0f, 0.12f, 0.08f}, {1.0f, 0.78f, 0.1f}, {0.25f, 1.0f, 0.45f}};
    const Rgb off[3] = {{0.22f, 0.05f, 0.04f}, {0.22f, 0.18f, 0.04f}, {0.04f, 0.18f, 0.08f}};
    for (const SensorWorld::SignalHead& head : world_.signal_heads) {
      Vec2 c{head.center.x, head.center.y};
      if (distance(c, {view_.position.x, view_.position.y}) > config_.max_distance_m) continue;
      auto it = state.find(head.lane_connector_id);
      TrafficLightState s = it == state.end() ? TrafficLightState::unknown : it->second;
      int lit = s == TrafficLightState::red      ? 0
                : s == TrafficLightState::yellow ? 1
                : s == TrafficLightState::green  ? 2
                                                 : -1;
      const double half = SensorWorld::kLampSize / 2;
      Vec2 face = c + unit(head.facing) * (SensorWorld::kHousingDepth / 2 + 0.02);
      Vec2 side = unit(head.facing).perp() * half;
      for (int lamp = 0; lamp < 3; ++lamp) {
        double z = head.center.z + SensorWorld::kLampSpacing * (1 - lamp);
        Vec2 a = face - side, b = face + side;
        draw_quad({a.x, a.y, z - half}, {b.x, b.y, z - half}, {b.x, b.y, z + half}, {a.x, a.y, z + half},
                  lamp == lit ? on[lamp] : off[lamp], false);
      }
    }
  }

  // Haze by depth, box filter to the output size, exposure and tint, then noise.
  Image finish(uint64_t noise_seed) {
    auto& color = raster_.color();
    const auto& inv_depth = raster_.inv_depth();
    for (size_t i = 0; i < color.size(); ++i)
      if (inv_depth[i] > 0) color[i] = mix(color[i], haze_, fog(1.0 / inv_depth[i]));
    const int k = config_.supersample, w = config_.width, h = config_.height;
    const float gain[3] = {float(ph_.exposure * ph_.tint[0]), float(ph_.exposure * ph_.tint[1]),
                           float(ph_.exposure * ph_.tint[2])};
    const float noise = float(ph_.noise_std * 255 * std::sqrt(3.0));
    Rng rng(noise_seed);
    Image image(w, h, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        Rgb sum;
        for (int dy = 0; dy < k; ++dy)
          for (int dx = 0; dx < k; ++dx) {
            const Rgb& c = color[size_t(y * k + dy) * view_.width + x * k + dx];
            sum.r += c.r, sum.g += c.g, sum.b += c.b;
          }
        float value[3] = {sum.r, sum.g, sum.b};
        uint8_t* out = image.at(x, y);
        for (int ch = 0; ch < 3; ++ch) {
          float v = value[ch] * gain[ch] * 255 / float(k * k);
          if (noise > 0) {
            // Sum of four uniforms (Irwin–Hall), centred and scaled to unit variance: Gaussian
            // enough for sensor noise at a fraction of Box–Muller's cost.
            uint64_t r = rng.next_u64();
            float u = float(r & 0xffff) + float((r >> 16) & 0xffff) + float((r >> 32) & 0xffff) + float(r >> 48);
            v += noise * (u / 65536.0f - 2.0f);
          }
          out[ch] = static_cast<uint8_t>(std::clamp(v + 0.5f, 0.0f, 255.0f));
        }
      }
    return image;
  }

  const SensorWorld& world_;
  const WorldSnapshot& snapshot_;
  const CameraConfig& config_;
  const Photometry& ph_;
  View view_;
  Raster raster_;
  Vec3 sun_;
  Rgb haze_;
  Vec2 forward_;
  double half_angle_;
};

}  // namespace

CameraCalibration camera_calibration(const CameraConfig& config) {
  CameraCalibration cal;
  cal.width = config.width, cal.height = config.height;
  double f = (config.width / 2.0) / std::tan(config.hfov_deg * kDeg / 2);
  cal.intrinsics = {f, 0, config.width / 2.0, 0, f, config.height / 2.0, 0, 0, 1};
  double yaw = config.yaw_deg * kDeg, pitch = config.pitch_deg * kDeg;
  // Camera axes in the ego frame: z forward along the optical axis (pitched down by `pitch`),
  // x to the right, y = z × x (down).
  Vec3 z{std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), -std::sin(pitch)};
  Vec3 x{std::sin(yaw), -std::cos(yaw), 0};
  Vec3 y = cross3(z, x);
  cal.sensor2ego_rotation = {x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z};
  cal.sensor2ego_translation = {config.x, config.y, config.z};
  return cal;
}

Image render_camera(const SensorWorld& world, const WorldSnapshot& snapshot, const CameraConfig& config,
                    const Photometry& photometry, uint64_t noise_seed) {
  check_snapshot(snapshot);
  return Renderer(world, snapshot, config, photometry).render(noise_seed);
}

Photometry random_photometry(Rng& rng) {
  Photometry ph;
  ph.sun_elevation_deg = rng.uniform(8, 70);
  ph.sun_azimuth_deg = rng.uniform(-180, 180);
  // Low sun: warmer light and a little darker.
  double low = std::clamp((30 - ph.sun_elevation_deg) / 22, 0.0, 1.0);
  ph.tint = {1 + 0.08 * low + rng.uniform(-0.03, 0.03), 1 + rng.uniform(-0.03, 0.03),
             1 - 0.12 * low + rng.uniform(-0.03, 0.03)};
  ph.exposure = rng.uniform(0.85, 1.15) * (1 - 0.08 * low);
  ph.visibility_m = rng.uniform(300, 1500);
  ph.noise_std = rng.uniform(0.004, 0.02);
  return ph;
}

}  // namespace sgdrive
