#include "features/image_objects.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "common/error.h"
#include "features/agent_targets.h"

namespace sgdrive {
namespace {

constexpr double kMinDepthM = 0.1;

struct Rect {
  double u0, v0, u1, v1;  // pixels, u0 < u1, v0 < v1
};

// The box's image rectangle (bounding its 8 projected corners, clipped to the image); nullopt when
// a corner is behind the near depth or the rectangle misses the image.
std::optional<Rect> project_box(const CameraCalibration& cam, const Box3& b) {
  const auto& K = cam.intrinsics;
  const auto& E = cam.sensor2ego_rotation;  // columns: the camera's x, y, z axes in the ego frame
  const auto& t = cam.sensor2ego_translation;
  const double c = std::cos(b.heading), s = std::sin(b.heading);
  Rect r{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (int corner = 0; corner < 8; ++corner) {
    const double dx = (corner & 1 ? 0.5 : -0.5) * b.length, dy = (corner & 2 ? 0.5 : -0.5) * b.width;
    const std::array<double, 3> p{b.x + c * dx - s * dy - t[0], b.y + s * dx + c * dy - t[1],
                                  b.z + (corner & 4 ? 0.5 : -0.5) * b.height - t[2]};
    std::array<double, 3> q{};
    for (int axis = 0; axis < 3; ++axis) q[axis] = E[axis] * p[0] + E[3 + axis] * p[1] + E[6 + axis] * p[2];
    if (q[2] < kMinDepthM) return std::nullopt;
    const double u = K[0] * q[0] / q[2] + K[1] * q[1] / q[2] + K[2], v = K[4] * q[1] / q[2] + K[5];
    r = {std::min(r.u0, u), std::min(r.v0, v), std::max(r.u1, u), std::max(r.v1, v)};
  }
  r = {std::max(r.u0, 0.0), std::max(r.v0, 0.0), std::min(r.u1, double(cam.width)), std::min(r.v1, double(cam.height))};
  if (r.u0 >= r.u1 || r.v0 >= r.v1) return std::nullopt;
  return r;
}

}  // namespace

ImageObjects image_objects(const CameraCalibration& camera, const std::vector<Annotation>& annotations, int columns,
                           int rows, double max_range_m) {
  require(columns > 0 && rows > 0, "image objects: a {}×{} cell grid", columns, rows);
  require(camera.width > 0 && camera.height > 0, "image objects: the camera's image is {}×{}", camera.width,
          camera.height);
  struct Candidate {
    double range;
    int label;
    Rect rect;
    Vec2 centre;
  };
  std::vector<Candidate> candidates;
  for (const Annotation& a : annotations) {
    const int label = agent_label(a.cls);
    const double range = std::hypot(a.box.x, a.box.y);
    if (label < 0 || !(range <= max_range_m)) continue;  // also drops a non-finite centre
    if (std::optional<Rect> rect = project_box(camera, a.box)) candidates.push_back({range, label, *rect, {a.box.x, a.box.y}});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& l, const Candidate& r) { return l.range < r.range; });
  ImageObjects out{columns, rows, std::vector<int>(size_t(columns) * rows, kAgentNoObject),
                   std::vector<float>(size_t(columns) * rows * 2, 0.0f)};
  const double cell_w = double(camera.width) / columns, cell_h = double(camera.height) / rows;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      for (const Candidate& k : candidates) {
        const Rect& b = k.rect;
        if (b.u0 >= (c + 1) * cell_w || b.u1 <= c * cell_w || b.v0 >= (r + 1) * cell_h || b.v1 <= r * cell_h) continue;
        const size_t cell = size_t(r) * columns + c;
        out.labels[cell] = k.label;
        out.centres[2 * cell] = float(k.centre.x), out.centres[2 * cell + 1] = float(k.centre.y);
        break;  // the nearest overlapping box
      }
  return out;
}

ImageObjectExample image_object_example(const Scene& scene, const std::string& camera, int grid, double max_range_m) {
  const Frame& now = scene.current();
  const CameraImage* cam = now.sensors.camera(camera);
  require(cam != nullptr, "scene {}: the current frame has no camera '{}'", scene.metadata.token, camera);
  return {cam->image, image_objects(cam->calibration, now.annotations, grid, grid, max_range_m)};
}

std::map<std::string, double> image_object_scores(const std::vector<ImageObjects>& truth,
                                                  const std::vector<ImageObjects>& predicted) {
  require(truth.size() == predicted.size(), "image object scores: {} true and {} predicted images", truth.size(),
          predicted.size());
  double cells = 0, objects = 0, predicted_objects = 0, both = 0, same_class = 0, distance = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const ImageObjects &t = truth[i], &p = predicted[i];
    require(t.labels.size() == p.labels.size() && t.centres.size() == p.centres.size(),
            "image object scores: image {} has {} true and {} predicted cells", i, t.labels.size(), p.labels.size());
    for (size_t k = 0; k < t.labels.size(); ++k) {
      const bool is = t.labels[k] != kAgentNoObject, called = p.labels[k] != kAgentNoObject;
      cells += 1, objects += is, predicted_objects += called;
      if (!is || !called) continue;
      both += 1, same_class += t.labels[k] == p.labels[k];
      distance += std::hypot(t.centres[2 * k] - p.centres[2 * k], t.centres[2 * k + 1] - p.centres[2 * k + 1]);
    }
  }
  const auto ratio = [](double a, double b) { return b > 0 ? a / b : NAN; };
  return {{"cells", cells},
          {"object_cells", objects},
          {"predicted_object_cells", predicted_objects},
          {"precision", ratio(both, predicted_objects)},
          {"recall", ratio(both, objects)},
          {"class_accuracy", ratio(same_class, both)},
          {"centre_error_m", ratio(distance, both)}};
}

}  // namespace sgdrive
