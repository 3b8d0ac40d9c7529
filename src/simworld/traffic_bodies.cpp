#include "simworld/traffic_bodies.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {

BodyGrid::BodyGrid(const Bounds& area, double cell_size) : area_(area), cell_(cell_size) {
  if (area.valid()) {
    columns_ = std::max(1, int(std::ceil((area.max_x - area.min_x) / cell_)));
    rows_ = std::max(1, int(std::ceil((area.max_y - area.min_y) / cell_)));
  } else {
    area_ = {0, 0, 0, 0};
  }
  cells_.resize(size_t(columns_) * size_t(rows_));
}

int BodyGrid::column(double x) const { return std::clamp(int(std::floor((x - area_.min_x) / cell_)), 0, columns_ - 1); }
int BodyGrid::row(double y) const { return std::clamp(int(std::floor((y - area_.min_y) / cell_)), 0, rows_ - 1); }

void BodyGrid::build(const std::vector<Body>& bodies) {
  for (auto& c : cells_) c.clear();
  axes_.resize(bodies.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    axes_[i] = bodies[i].box.center.forward();
    Bounds b;
    for (Vec2 c : bodies[i].box.corners()) b.extend(c);
    for (int cx = column(b.min_x); cx <= column(b.max_x); ++cx)
      for (int cy = row(b.min_y); cy <= row(b.max_y); ++cy) cells_[size_t(cy) * size_t(columns_) + size_t(cx)].push_back(int(i));
  }
}

void BodyGrid::query(const Bounds& area, std::vector<int>& out) const {
  for (int cx = column(area.min_x); cx <= column(area.max_x); ++cx)
    for (int cy = row(area.min_y); cy <= row(area.max_y); ++cy) {
      const auto& cell = cells_[size_t(cy) * size_t(columns_) + size_t(cx)];
      out.insert(out.end(), cell.begin(), cell.end());
    }
}

namespace {

constexpr double kSampleStep = 2.0;       // corridor centre line resolution, m
constexpr double kLargestHalfDiagonal = 6.0;  // of any body (long trucks), for the grid query
constexpr double kPredictionMargin = 1.0;      // s, added to a driver's time of arrival
constexpr double kMaxPrediction = 6.0;         // s; pedestrians walk about 1.3 m/s

// The corridor's centre line resampled, with per-segment unit directions precomputed.
struct Segment {
  Vec2 a, u;  // start and unit direction
  double s0, len;
};

// Projection onto the sampled centre line, extrapolated beyond both ends.
struct Projection {
  double s, lateral;
  Vec2 u;  // direction of the centre line there
};

Projection project(const std::vector<Segment>& line, Vec2 c) {
  Projection best{0, 0, {1, 0}};
  double best_d2 = 1e300;
  for (size_t k = 0; k < line.size(); ++k) {
    const Segment& g = line[k];
    Vec2 r = c - g.a;
    double along = dot(r, g.u);
    double t = std::clamp(along, k == 0 ? -1e300 : 0.0, k + 1 == line.size() ? 1e300 : g.len);
    double lateral = cross(g.u, r);
    double d2 = lateral * lateral + (along - t) * (along - t);
    if (d2 < best_d2) best_d2 = d2, best = {g.s0 + t, lateral, g.u};
  }
  return best;
}

// Samples per grid query: the corridor is looked up in pieces, not as one large box.
constexpr size_t kSamplesPerQuery = 5;

}  // namespace

std::vector<CorridorHit> corridor_hits(const Corridor& corridor, const std::vector<Body>& bodies, const BodyGrid& grid) {
  std::vector<CorridorHit> hits;
  if (corridor.s_hi <= corridor.s_lo) return hits;
  std::vector<double> s_at;
  std::vector<Vec2> p_at;
  corridor.path->sample(corridor.s_lo, corridor.s_hi, kSampleStep, s_at, p_at);
  std::vector<Segment> line;
  double max_offset = 0;
  for (size_t k = 0; k < p_at.size(); ++k) {
    max_offset = std::max(max_offset, std::abs(corridor.lateral->offset_at(s_at[k])));
    if (k + 1 == p_at.size()) break;
    Vec2 d = p_at[k + 1] - p_at[k];
    double len = std::sqrt(dot(d, d));
    if (len > 1e-9) line.push_back({p_at[k], d / len, s_at[k], len});
  }
  if (line.empty()) return hits;
  double reach = corridor.half_width + max_offset + kLargestHalfDiagonal + 3.0;
  std::vector<int> candidates;
  for (size_t k = 0; k < p_at.size(); k += kSamplesPerQuery) {
    Bounds piece;
    for (size_t j = k; j < std::min(p_at.size(), k + kSamplesPerQuery + 1); ++j) piece.extend(p_at[j]);
    grid.query({piece.min_x - reach, piece.min_y - reach, piece.max_x + reach, piece.max_y + reach}, candidates);
  }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (int i : candidates) {
    const Body& b = bodies[size_t(i)];
    if (b.owner >= 0 && b.owner == corridor.self) continue;
    Projection pr = project(line, b.box.center.position());
    if (std::abs(pr.lateral) > 25) continue;
    Vec2 axis = grid.axes()[size_t(i)];
    double c = std::abs(dot(axis, pr.u)), sn = std::abs(cross(pr.u, axis));
    double long_ext = c * b.box.length / 2 + sn * b.box.width / 2;
    double lat_ext = sn * b.box.length / 2 + c * b.box.width / 2;
    double s_rear = pr.s - long_ext, s_front = pr.s + long_ext;
    if (s_front < corridor.s_lo || s_rear > corridor.s_hi) continue;
    double lo = pr.lateral - lat_ext, hi = pr.lateral + lat_ext;
    if (b.extrapolate && (b.cls == AgentClass::pedestrian || b.cls == AgentClass::bicycle)) {
      double arrival = std::max(0.0, s_rear - corridor.s_lo) / std::max(corridor.speed, 1.0);
      double drift = cross(pr.u, b.velocity) * std::min(arrival + kPredictionMargin, kMaxPrediction);
      lo = std::min(lo, lo + drift), hi = std::max(hi, hi + drift);
    }
    double d0 = corridor.lateral->offset_at(s_rear), d1 = corridor.lateral->offset_at(pr.s),
           d2 = corridor.lateral->offset_at(s_front);
    double band_lo = std::min({d0, d1, d2}) - corridor.half_width, band_hi = std::max({d0, d1, d2}) + corridor.half_width;
    if (hi < band_lo || lo > band_hi) continue;
    bool grazing = hi < band_lo + corridor.margin || lo > band_hi - corridor.margin;
    hits.push_back({i, s_rear, s_front, lo, hi, dot(b.velocity, pr.u), grazing});
  }
  return hits;
}

Leader nearest_ahead(const std::vector<CorridorHit>& hits, double s_front) {
  Leader best;
  for (const auto& h : hits) {
    if (h.s_front <= s_front || h.s_rear >= best.s_rear) continue;
    best = {std::max(0.0, h.s_rear - s_front), h.speed, h.body, h.s_rear, h.grazing};
  }
  return best;
}

}  // namespace sgdrive
