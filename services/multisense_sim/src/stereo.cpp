#include "foothold/multisense_sim/stereo.hpp"

#include "foothold/common/validate.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace foothold::multisense_sim {
namespace {

constexpr int32_t kNoFace = -2;
constexpr int32_t kGroundFace = -1;
constexpr int kGaussTableSize = 1 << 16;

struct Vertex {
  double u, v;  // pixels
};

// Keeps the part of a polygon (camera frame) in front of the near plane z = near.
int clip_near(const Eigen::Vector3d* in, int n, double near, Eigen::Vector3d* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = in[i];
    const Eigen::Vector3d& q = in[(i + 1) % n];
    const bool p_in = p.z() >= near, q_in = q.z() >= near;
    if (p_in) out[m++] = p;
    if (p_in != q_in) out[m++] = p + (q - p) * ((near - p.z()) / (q.z() - p.z()));
  }
  return m;
}

}  // namespace

StereoSimulator::StereoSimulator(const terrain::World& world, const StereoOptions& options,
                                 uint64_t seed)
    : world_(world), options_(options), rng_state_(seed * 0x9E3779B97F4A7C15ull + 0x1234567ull) {
  require(options.width > 0 && options.height > 0, "camera size must be positive");
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  gauss_table_.resize(kGaussTableSize);
  for (float& g : gauss_table_) g = gauss(rng);
  const std::size_t pixels = static_cast<std::size_t>(options.width) * options.height;
  blob_stamp_.assign(pixels, 0);
}

uint64_t StereoSimulator::next_random() {
  // splitmix64: fast enough for one draw per pixel, and reproducible from the seed.
  uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

int StereoSimulator::poisson(double mean) {
  // Knuth's method; the means here are a handful.
  const double limit = std::exp(-mean);
  int k = 0;
  double p = uniform01();
  while (p > limit) {
    ++k;
    p *= uniform01();
  }
  return k;
}

void StereoSimulator::rasterise(const Eigen::Isometry3d& X_WC, std::vector<float>* inv_depth,
                                std::vector<int32_t>* face_id) const {
  const StereoOptions& o = options_;
  const int W = o.width, H = o.height;
  inv_depth->assign(static_cast<std::size_t>(W) * H, 0.0f);
  face_id->assign(static_cast<std::size_t>(W) * H, kNoFace);
  const Eigen::Matrix3d R_WC = X_WC.linear();
  const Eigen::Vector3d t_WC = X_WC.translation();
  const Eigen::Isometry3d X_CW = X_WC.inverse();

  // A plane n.p + d = 0 (world) seen from the camera: 1/z = a u + b v + c over the image.
  auto inverse_depth_coefficients = [&](const Eigen::Vector3d& n_W, double d_W, double* a,
                                        double* b, double* c) {
    const Eigen::Vector3d n = R_WC.transpose() * n_W;
    const double d = n_W.dot(t_WC) + d_W;  // > 0: the camera is on the front side
    *a = -n.x() / (o.fx_px * d);
    *b = -n.y() / (o.fy_px * d);
    *c = -(n.z() - n.x() * o.cx_px / o.fx_px - n.y() * o.cy_px / o.fy_px) / d;
    return d > 0;
  };

  double a, b, c;
  if (inverse_depth_coefficients(Eigen::Vector3d::UnitZ(), -world_.course().ground_z, &a, &b, &c)) {
    for (int v = 0; v < H; ++v) {
      float* row = inv_depth->data() + static_cast<std::size_t>(v) * W;
      int32_t* ids = face_id->data() + static_cast<std::size_t>(v) * W;
      const double base = b * v + c;
      for (int u = 0; u < W; ++u) {
        const float inv = static_cast<float>(a * u + base);
        if (inv > 0.0f) {
          row[u] = inv;
          ids[u] = kGroundFace;
        }
      }
    }
  }

  const std::vector<terrain::Box>& boxes = world_.course().boxes;
  Eigen::Vector3d corners_C[8];
  for (std::size_t bi = 0; bi < boxes.size(); ++bi) {
    const terrain::Box& box = boxes[bi];
    const Eigen::Vector3d half = 0.5 * box.size;
    // Skip boxes wholly behind the camera or wholly beside one edge of the image.
    bool behind = true, left = true, right = true, above = true, below = true;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p_B((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                                (k & 4) ? half.z() : -half.z());
      const Eigen::Vector3d p = X_CW * (box.X_WB * p_B);
      corners_C[k] = p;
      behind = behind && p.z() < o.near_clip_m;
      left = left && o.fx_px * p.x() < -o.cx_px * p.z();
      right = right && o.fx_px * p.x() > (W - 1 - o.cx_px) * p.z();
      above = above && o.fy_px * p.y() < -o.cy_px * p.z();
      below = below && o.fy_px * p.y() > (H - 1 - o.cy_px) * p.z();
    }
    if (behind || left || right || above || below) continue;

    const Eigen::Matrix3d R_WB = box.X_WB.linear();
    for (int f = 0; f < 6; ++f) {
      const int axis = f / 2;
      const double sign = f % 2 == 0 ? 1.0 : -1.0;
      const Eigen::Vector3d n_W = sign * R_WB.col(axis);
      const double d_W = -n_W.dot(box.center_W) - half[axis];
      if (!inverse_depth_coefficients(n_W, d_W, &a, &b, &c)) continue;  // back face
      // The face's 4 corners: those with the face's axis bit equal to its sign.
      const int bit = 1 << axis;
      const int other1 = 1 << ((axis + 1) % 3), other2 = 1 << ((axis + 2) % 3);
      const int base_bits = sign > 0 ? bit : 0;
      const int order[4] = {base_bits, base_bits | other1, base_bits | other1 | other2,
                            base_bits | other2};
      Eigen::Vector3d poly[4], clipped[8];
      for (int k = 0; k < 4; ++k) poly[k] = corners_C[order[k]];
      const int m = clip_near(poly, 4, o.near_clip_m, clipped);
      if (m < 3) continue;
      Vertex vert[8];
      double vmin = 1e30, vmax = -1e30;
      for (int k = 0; k < m; ++k) {
        vert[k].u = o.fx_px * clipped[k].x() / clipped[k].z() + o.cx_px;
        vert[k].v = o.fy_px * clipped[k].y() / clipped[k].z() + o.cy_px;
        vmin = std::min(vmin, vert[k].v);
        vmax = std::max(vmax, vert[k].v);
      }
      const int v0 = std::max(0, static_cast<int>(std::ceil(vmin)));
      const int v1 = std::min(H - 1, static_cast<int>(std::floor(vmax)));
      const int32_t id = static_cast<int32_t>(bi) * 6 + f;
      for (int v = v0; v <= v1; ++v) {
        double ul = 1e30, ur = -1e30;
        for (int k = 0; k < m; ++k) {
          const Vertex& p = vert[k];
          const Vertex& q = vert[(k + 1) % m];
          if ((p.v <= v && q.v >= v) || (q.v <= v && p.v >= v)) {
            const double u = q.v == p.v ? std::min(p.u, q.u) : p.u + (q.u - p.u) * (v - p.v) / (q.v - p.v);
            const double u2 = q.v == p.v ? std::max(p.u, q.u) : u;
            ul = std::min(ul, u);
            ur = std::max(ur, u2);
          }
        }
        const int u0 = std::max(0, static_cast<int>(std::ceil(ul)));
        const int u1 = std::min(W - 1, static_cast<int>(std::floor(ur)));
        float* row = inv_depth->data() + static_cast<std::size_t>(v) * W;
        int32_t* ids = face_id->data() + static_cast<std::size_t>(v) * W;
        const double base = b * v + c;
        for (int u = u0; u <= u1; ++u) {
          const float inv = static_cast<float>(a * u + base);
          if (inv > row[u]) {
            row[u] = inv;
            ids[u] = id;
          }
        }
      }
    }
  }
}

template <class Allowed>
void StereoSimulator::grow_blob(int seed, int area, Allowed&& allowed, std::vector<int>* pixels) {
  const int W = options_.width, H = options_.height;
  pixels->clear();
  frontier_.clear();
  ++stamp_;
  if (blob_stamp_[seed] != 0 || !allowed(seed)) return;
  // Each blob stamps its pixels with its own number; a pixel stamped by an earlier blob of
  // this frame is never taken again.
  frontier_.push_back(seed);
  blob_stamp_[seed] = stamp_;
  while (!frontier_.empty() && static_cast<int>(pixels->size()) < area) {
    const std::size_t pick = next_random() % frontier_.size();
    const int p = frontier_[pick];
    frontier_[pick] = frontier_.back();
    frontier_.pop_back();
    pixels->push_back(p);
    const int u = p % W, v = p / W;
    const int neighbours[4] = {u > 0 ? p - 1 : -1, u + 1 < W ? p + 1 : -1, v > 0 ? p - W : -1,
                               v + 1 < H ? p + W : -1};
    for (int q : neighbours) {
      if (q < 0 || blob_stamp_[q] != 0 || !allowed(q)) continue;
      blob_stamp_[q] = stamp_;
      frontier_.push_back(q);
    }
  }
  // Frontier pixels were only reserved; give them back.
  for (int q : frontier_) blob_stamp_[q] = 0;
}

void StereoSimulator::add_wavy_edges(std::vector<float>* disparity, std::vector<uint8_t>* label) {
  const StereoOptions& o = options_;
  const int W = o.width, H = o.height;
  truth_ = *disparity;
  const float* truth = truth_.data();
  float* out = disparity->data();
  uint8_t* lab = label->data();
  const double phase[4] = {2 * M_PI * uniform01(), 2 * M_PI * uniform01(), 2 * M_PI * uniform01(),
                           2 * M_PI * uniform01()};
  // Bleed width along an edge: smooth in [0, amplitude], two incommensurate waves; rows use
  // it as a function of v (vertical edges), columns as a function of u.
  auto width_at = [&](int s, int which) {
    const double w = 0.5 + 0.25 * std::sin(2 * M_PI * s / o.edge_period_px + phase[2 * which]) +
                     0.25 * std::sin(2 * M_PI * s / (0.37 * o.edge_period_px) + phase[2 * which + 1]);
    return static_cast<int>(std::lround(o.edge_amplitude_px * w));
  };
  column_width_.resize(W);
  for (int u = 0; u < W; ++u) column_width_[u] = width_at(u, 1);
  const float jump = static_cast<float>(o.edge_jump_px);
  auto paint = [&](std::size_t p, float fg) {
    if (out[p] < fg) {
      out[p] = fg;
      lab[p] = kPixelEdge;
    }
  };
  // Along rows: the nearer side of a jump between u and u + 1 runs over into the farther.
  for (int v = 0; v < H; ++v) {
    const int width = width_at(v, 0);
    if (width <= 0) continue;
    const std::size_t row = static_cast<std::size_t>(v) * W;
    for (int u = 0; u + 1 < W; ++u) {
      const float a = truth[row + u], b = truth[row + u + 1];
      if (a > b + jump) {
        for (int j = 1; j <= width && u + j < W && truth[row + u + j] < a - jump; ++j) paint(row + u + j, a);
      } else if (b > a + jump) {
        for (int j = 0; j < width && u - j >= 0 && truth[row + u - j] < b - jump; ++j) paint(row + u - j, b);
      }
    }
  }
  // Along columns, a row pair at a time so that memory is read in order.
  for (int v = 0; v + 1 < H; ++v) {
    const float* up = truth + static_cast<std::size_t>(v) * W;
    const float* down = up + W;
    for (int u = 0; u < W; ++u) {
      const float a = up[u], b = down[u];
      const int width = column_width_[u];
      if (a > b + jump) {
        for (int j = 1; j <= width && v + j < H && truth[static_cast<std::size_t>(v + j) * W + u] < a - jump; ++j) {
          paint(static_cast<std::size_t>(v + j) * W + u, a);
        }
      } else if (b > a + jump) {
        for (int j = 0; j < width && v - j >= 0 && truth[static_cast<std::size_t>(v - j) * W + u] < b - jump; ++j) {
          paint(static_cast<std::size_t>(v - j) * W + u, b);
        }
      }
    }
  }
}

void StereoSimulator::add_holes(std::vector<float>* disparity, std::vector<uint8_t>* label) {
  const StereoOptions& o = options_;
  const int n = poisson(o.holes_per_frame);
  const int pixels = o.width * o.height;
  for (int i = 0; i < n; ++i) {
    const int area = o.hole_min_area_px +
                     static_cast<int>(uniform01() * (o.hole_max_area_px - o.hole_min_area_px + 1));
    const int seed = static_cast<int>(next_random() % static_cast<uint64_t>(pixels));
    grow_blob(seed, area, [&](int p) { return (*disparity)[p] > 0.0f; }, &blob_pixels_);
    for (int p : blob_pixels_) {
      (*disparity)[p] = 0.0f;
      (*label)[p] = kPixelHole;
    }
  }
}

void StereoSimulator::add_speckles(std::vector<float>* disparity, std::vector<uint8_t>* label,
                                   std::vector<int>* areas) {
  const StereoOptions& o = options_;
  const int W = o.width, H = o.height;
  const int n = poisson(o.speckles_per_frame);
  const int pixels = W * H;
  // A speckle must differ from every neighbour by more than this, so that it stays a
  // component of its own for a speckle filter that links pixels within 1 px.
  constexpr float kIsolation_px = 2.0f;
  for (int i = 0; i < n; ++i) {
    const int area = o.speckle_min_area_px +
                     static_cast<int>(uniform01() * (o.speckle_max_area_px - o.speckle_min_area_px + 1));
    const int seed = static_cast<int>(next_random() % static_cast<uint64_t>(pixels));
    if ((*disparity)[seed] <= 0.0f) continue;
    grow_blob(seed, area, [&](int p) { return (*disparity)[p] > 0.0f && (*label)[p] != kPixelSpeckle; },
              &blob_pixels_);
    if (static_cast<int>(blob_pixels_.size()) < o.speckle_min_area_px) {
      for (int p : blob_pixels_) blob_stamp_[p] = 0;
      continue;
    }
    // Neighbour disparities just outside the blob.
    float lo = 1e30f, hi = -1e30f;
    for (int p : blob_pixels_) {
      const int u = p % W, v = p / W;
      const int neighbours[4] = {u > 0 ? p - 1 : -1, u + 1 < W ? p + 1 : -1, v > 0 ? p - W : -1,
                                 v + 1 < H ? p + W : -1};
      for (int q : neighbours) {
        if (q < 0 || blob_stamp_[q] == stamp_) continue;
        const float d = (*disparity)[q];
        if (d > 0.0f) lo = std::min(lo, d), hi = std::max(hi, d);
      }
    }
    const float offset = static_cast<float>(
        o.speckle_offset_min_px + uniform01() * (o.speckle_offset_max_px - o.speckle_offset_min_px));
    const float base = (*disparity)[seed];
    // Nearer than everything around it, or farther, whichever the disparity range allows.
    float value = uniform01() < 0.5 ? base - offset : base + offset;
    if (hi >= lo) {
      if (value < base) value = std::min(value, lo - kIsolation_px - 0.5f);
      else value = std::max(value, hi + kIsolation_px + 0.5f);
      if (value < o.min_disparity_px + 0.5) value = static_cast<float>(hi + kIsolation_px + offset);
    }
    if (value > o.max_disparity_px || value < o.min_disparity_px) {
      for (int p : blob_pixels_) blob_stamp_[p] = 0;
      continue;
    }
    for (int p : blob_pixels_) {
      (*disparity)[p] = value + 0.1f * gauss_table_[next_random() >> 48];
      (*label)[p] = kPixelSpeckle;
    }
    areas->push_back(static_cast<int>(blob_pixels_.size()));
  }
}

void StereoSimulator::render(const Eigen::Isometry3d& X_WC, StereoFrame* frame) {
  const StereoOptions& o = options_;
  const int W = o.width, H = o.height;
  const std::size_t pixels = static_cast<std::size_t>(W) * H;
  const double fb = o.fx_px * o.baseline_m;

  rasterise(X_WC, &inv_depth_left_, &face_left_);
  if (o.occlusion_holes) {
    Eigen::Isometry3d X_WR = X_WC;
    X_WR.translation() += X_WC.linear().col(0) * o.baseline_m;
    rasterise(X_WR, &inv_depth_right_, &face_right_);
  }

  frame->true_disparity.create(H, W, CV_32FC1);
  frame->depth_mm.create(H, W, CV_16UC1);
  frame->disparity.create(H, W, CV_16UC1);
  frame->left.create(H, W, CV_8UC1);
  frame->error_label.create(H, W, CV_8UC1);
  frame->speckle_areas_px.clear();
  disparity_.resize(pixels);
  label_.resize(pixels);

  float* true_disparity = frame->true_disparity.ptr<float>();
  uint16_t* depth_mm = frame->depth_mm.ptr<uint16_t>();
  const float fb_f = static_cast<float>(fb);
  const float min_d = static_cast<float>(o.min_disparity_px), max_d = static_cast<float>(o.max_disparity_px);
  for (int v = 0; v < H; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * W;
    const float* inv_row = inv_depth_left_.data() + row;
    const float* right_row = o.occlusion_holes ? inv_depth_right_.data() + row : nullptr;
    for (int u = 0; u < W; ++u) {
      const std::size_t p = row + u;
      const float inv = inv_row[u];
      const float d = fb_f * inv;
      true_disparity[p] = inv > 0.0f ? d : 0.0f;
      const float z_mm = inv > 0.0f ? 1000.0f / inv : 0.0f;
      depth_mm[p] = z_mm > 0.0f && z_mm < 65535.0f ? static_cast<uint16_t>(z_mm + 0.5f) : 0;
      if (inv <= 0.0f || d < min_d || d > max_d) {
        disparity_[p] = 0.0f;
        label_[p] = kPixelEmpty;
        continue;
      }
      disparity_[p] = d;
      label_[p] = kPixelTrue;
      if (right_row) {
        // Where this point lands in the right image, and whether something nearer is there.
        const float ur = static_cast<float>(u) - d + 0.5f;
        if (ur < 0.0f || fb_f * right_row[static_cast<int>(ur)] > d + 0.5f) {
          disparity_[p] = 0.0f;
          label_[p] = kPixelOccluded;
        }
      }
    }
  }

  if (o.wavy_edges && o.edge_amplitude_px > 0) add_wavy_edges(&disparity_, &label_);

  // Sub-pixel noise, larger where the surface is seen at a slant.
  const Eigen::Matrix3d R_CW = X_WC.linear().transpose();
  const std::vector<terrain::Box>& boxes = world_.course().boxes;
  std::vector<Eigen::Vector3f> normal_C(boxes.size() * 6 + 1);
  normal_C[0] = (R_CW * Eigen::Vector3d::UnitZ()).cast<float>();
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    for (int f = 0; f < 6; ++f) {
      const double sign = f % 2 == 0 ? 1.0 : -1.0;
      normal_C[1 + b * 6 + f] = (R_CW * (sign * boxes[b].X_WB.linear().col(f / 2))).cast<float>();
    }
  }
  const float cos_max = static_cast<float>(std::cos(o.slant_max_deg * M_PI / 180.0));
  const float sigma_min = static_cast<float>(o.sigma_min_px);
  const float sigma_span = static_cast<float>(o.sigma_max_px - o.sigma_min_px);
  const float light_C[3] = {static_cast<float>((R_CW * Eigen::Vector3d(0.3, 0.4, 0.87)).x()),
                            static_cast<float>((R_CW * Eigen::Vector3d(0.3, 0.4, 0.87)).y()),
                            static_cast<float>((R_CW * Eigen::Vector3d(0.3, 0.4, 0.87)).z())};
  uint8_t* gray = frame->left.ptr<uint8_t>();
  for (int v = 0; v < H; ++v) {
    const float ry = static_cast<float>((v - o.cy_px) / o.fy_px);
    for (int u = 0; u < W; ++u) {
      const std::size_t p = static_cast<std::size_t>(v) * W + u;
      const int32_t id = face_left_[p];
      const uint64_t r = next_random();
      if (id == kNoFace) {
        gray[p] = static_cast<uint8_t>(200 + (r & 7));
        continue;
      }
      const Eigen::Vector3f& n = normal_C[id + 1];
      const float rx = static_cast<float>((u - o.cx_px) / o.fx_px);
      const float cos_inc = std::abs(n.x() * rx + n.y() * ry + n.z()) / std::sqrt(rx * rx + ry * ry + 1.0f);
      const float shade = std::max(0.0f, n.x() * light_C[0] + n.y() * light_C[1] + n.z() * light_C[2]);
      const float albedo = id == kGroundFace ? 0.55f : 0.45f + 0.05f * static_cast<float>((id / 6) % 5);
      gray[p] = static_cast<uint8_t>(std::min(255.0f, 255.0f * albedo * (0.35f + 0.65f * shade)) *
                                         0.92f + static_cast<float>((r >> 8) & 15));
      if (disparity_[p] <= 0.0f || label_[p] != kPixelTrue) continue;
      const float slant = std::min(1.0f, (1.0f - cos_inc) / (1.0f - cos_max));
      disparity_[p] += (sigma_min + sigma_span * slant) * gauss_table_[r >> 48];
    }
  }

  if (o.holes) add_holes(&disparity_, &label_);
  if (o.speckles) add_speckles(&disparity_, &label_, &frame->speckle_areas_px);
  // Stamps only need to keep blobs of one frame apart.
  std::fill(blob_stamp_.begin(), blob_stamp_.end(), 0u);
  stamp_ = 0;

  uint16_t* out = frame->disparity.ptr<uint16_t>();
  uint8_t* labels = frame->error_label.ptr<uint8_t>();
  for (std::size_t p = 0; p < pixels; ++p) {
    const float d16 = disparity_[p] * 16.0f + 0.5f;
    out[p] = disparity_[p] > 0.0f ? static_cast<uint16_t>(std::min(65535.0f, std::max(1.0f, d16))) : 0;
    labels[p] = label_[p];
  }
}

}  // namespace foothold::multisense_sim
