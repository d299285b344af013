#include "perseus/sim/phantom.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "perseus/sim/camera_path.h"
#include "perseus/sim/noise.h"
#include "perseus/sim/surface_index.h"
#include "perseus/util/check.h"
#include "perseus/util/random.h"

namespace perseus::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;

// Frame of the centreline at z: tangent T, N towards +x (patient left), B = T × N (anterior).
struct Frame {
  Vec3 c, t, n, b;
};

// What the surface looks like at one parameter point: the displacement along the inward normal
// (or along a fixed direction for masses), the label, and texture hints.
struct SurfacePoint {
  Vec3 offset = Vec3::Zero();  // added to the undisplaced point, mm
  uint8_t label = 0;
  double ring = 0;        // cartilage ring intensity (0..1), CAO only
  double membranous = 0;  // posterior membranous wall weight, CAO only
  double bladder = 0;     // 1 inside the bladder, BPH only
};

// One row of the mesh: a cross-section at profile arc length t.
struct ProfileRow {
  double t = 0, z = 0, r = 0;  // profile arc length, axial position, profile radius
  double nz = 0, nr = 0;       // inward normal of the surface of revolution (meridian plane)
};

struct LumenSpec {
  std::function<Vec3(double z)> centre;
  std::vector<Vec2> profile;  // (z, r) polyline of the meridian
  // Cross-section radius at angle phi (for the row's profile radius r_p).
  std::function<double(const ProfileRow& row, double phi)> radius;
  // Detail at the undisplaced point p0 with unit inward normal n_in.
  std::function<SurfacePoint(const ProfileRow& row, double phi, const Vec3& p0, const Vec3& n_in,
                             const Frame& frame)>
      detail;
  // Linear RGB albedo (full detail and base) and wetness at the final point.
  std::function<void(const Vec3& p, const SurfacePoint& sp, Eigen::Vector3f* albedo,
                     Eigen::Vector3f* base, float* wetness)>
      shade;
  // Row spacing as a function of z (mm).
  std::function<double(double z)> row_spacing;
  double column_spacing = 0.25;
};

Frame FrameAt(const std::function<Vec3(double)>& centre, double z) {
  Frame f;
  f.c = centre(z);
  const double h = 0.05;
  f.t = (centre(z + h) - centre(z - h)).normalized();
  const Vec3 x(1, 0, 0);
  f.n = (x - x.dot(f.t) * f.t).normalized();
  f.b = f.t.cross(f.n);
  return f;
}

// Resamples a polyline at (variable) arc-length spacing.
std::vector<ProfileRow> ResampleProfile(const std::vector<Vec2>& poly,
                                        const std::function<double(double)>& spacing) {
  std::vector<double> arc(poly.size(), 0.0);
  for (size_t i = 1; i < poly.size(); ++i) arc[i] = arc[i - 1] + (poly[i] - poly[i - 1]).norm();
  const double total = arc.back();
  auto at = [&](double t) {
    const size_t k = std::min<size_t>(std::upper_bound(arc.begin(), arc.end(), t) - arc.begin(),
                                      poly.size() - 1);
    const size_t i = k == 0 ? 0 : k - 1;
    const double seg = std::max(arc[i + 1] - arc[i], 1e-12);
    const double s = std::clamp((t - arc[i]) / seg, 0.0, 1.0);
    return Vec2(poly[i] + s * (poly[i + 1] - poly[i]));
  };
  std::vector<double> ts{0.0};
  while (ts.back() < total) {
    const Vec2 p = at(ts.back());
    ts.push_back(ts.back() + spacing(p.x()));
  }
  // Stretch so the last row lands exactly on the end of the profile.
  const double scale = total / ts.back();
  std::vector<ProfileRow> rows;
  for (double t : ts) {
    ProfileRow row;
    row.t = t * scale;
    const Vec2 p = at(row.t);
    const Vec2 d = (at(std::min(total, row.t + 0.05)) - at(std::max(0.0, row.t - 0.05)));
    const Vec2 dn = d.normalized();
    row.z = p.x();
    row.r = std::max(0.0, p.y());
    row.nz = dn.y();
    row.nr = -dn.x();
    rows.push_back(row);
  }
  return rows;
}

void ComputeNormals(Phantom* ph) {
  ph->normals.assign(ph->vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& tri : ph->triangles) {
    const Eigen::Vector3f a = ph->vertices[tri[0]], b = ph->vertices[tri[1]],
                          c = ph->vertices[tri[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);  // length = 2 area: area weighting
    for (int k = 0; k < 3; ++k) ph->normals[tri[k]] += n;
  }
  for (auto& n : ph->normals) {
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f(0, 0, 1);
  }
}

// Builds the mesh of a lumen: rows along the profile, columns around the centreline (as many as
// the row's circumference needs), neighbouring rows zipped into triangles.
void BuildLumenMesh(const LumenSpec& spec, Phantom* ph) {
  const std::vector<ProfileRow> rows = ResampleProfile(spec.profile, spec.row_spacing);
  std::vector<int> row_start, row_count;
  std::vector<std::vector<Vec3>> inward;  // inward normals per row (for orientation)
  for (const ProfileRow& row : rows) {
    const Frame f = FrameAt(spec.centre, row.z);
    double max_r = 0;
    for (int k = 0; k < 64; ++k) max_r = std::max(max_r, spec.radius(row, 2 * M_PI * k / 64));
    const int n =
        row.r < 1e-6
            ? 1
            : std::max(8, static_cast<int>(std::ceil(2 * M_PI * max_r / spec.column_spacing)));
    row_start.push_back(static_cast<int>(ph->vertices.size()));
    row_count.push_back(n);
    for (int j = 0; j < n; ++j) {
      const double phi = 2 * M_PI * j / n;
      const Vec3 u = std::cos(phi) * f.n + std::sin(phi) * f.b;
      const double r = n == 1 ? 0.0 : spec.radius(row, phi);
      const Vec3 p0 = f.c + r * u;
      const Vec3 n_in = (row.nz * f.t + row.nr * u).normalized();
      const SurfacePoint sp = spec.detail(row, phi, p0, n_in, f);
      const Vec3 p = p0 + sp.offset;
      ph->vertices.push_back(p.cast<float>());
      ph->vertex_labels.push_back(sp.label);
      Eigen::Vector3f albedo, base;
      float wet;
      spec.shade(p, sp, &albedo, &base, &wet);
      ph->albedo.push_back(albedo);
      ph->albedo_base.push_back(base);
      ph->wetness.push_back(wet);
    }
  }
  for (size_t i = 0; i + 1 < rows.size(); ++i) {
    const int a0 = row_start[i], na = row_count[i], b0 = row_start[i + 1], nb = row_count[i + 1];
    int ia = 0, ib = 0;
    while (ia < na || ib < nb) {
      const double fa = static_cast<double>(ia + 1) / na, fb = static_cast<double>(ib + 1) / nb;
      Eigen::Vector3i tri;
      if (ib >= nb || (ia < na && fa <= fb)) {
        tri = {a0 + ia % na, a0 + (ia + 1) % na, b0 + ib % nb};
        ++ia;
      } else {
        tri = {a0 + ia % na, b0 + (ib + 1) % nb, b0 + ib % nb};
        ++ib;
      }
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      ph->triangles.push_back(tri);
    }
  }
  // Triangle labels: the majority of the vertex labels (the highest on a three-way tie).
  ph->triangle_labels.reserve(ph->triangles.size());
  for (const auto& tri : ph->triangles) {
    const uint8_t a = ph->vertex_labels[tri[0]], b = ph->vertex_labels[tri[1]],
                  c = ph->vertex_labels[tri[2]];
    ph->triangle_labels.push_back((a == b || a == c) ? a : (b == c ? b : std::max({a, b, c})));
  }
  ComputeNormals(ph);
  // Orient normals into the lumen: compare with the inward direction at the rows' vertices.
  double agree = 0;
  for (size_t i = 0; i < rows.size(); i += 7) {
    const Frame f = FrameAt(spec.centre, rows[i].z);
    const int n = row_count[i];
    for (int j = 0; j < n; j += std::max(1, n / 16)) {
      const double phi = 2 * M_PI * j / n;
      const Vec3 u = std::cos(phi) * f.n + std::sin(phi) * f.b;
      const Vec3 n_in = (rows[i].nz * f.t + rows[i].nr * u).normalized();
      agree += n_in.dot(ph->normals[row_start[i] + j].cast<double>());
    }
  }
  if (agree < 0) {
    for (auto& tri : ph->triangles) std::swap(tri[1], tri[2]);
    for (auto& n : ph->normals) n = -n;
  }
}

// Collision-free path: at each station along the centreline, the point of the cross-section
// farthest from the wall (coarse-to-fine search), smoothed along the lumen.
void BuildPath(const LumenSpec& spec, const SurfaceIndex& index, double z0, double z1,
               double search_radius, Phantom* ph) {
  const double dz = 0.5;
  // Signed clearance: negative outside the lumen (behind the wall, by the inward face normal).
  auto clearance = [&](const Vec3& q) { return WallClearance(*ph, index, q); };
  std::vector<Vec3> pts;
  for (double z = z0; z <= z1 + 1e-9; z += dz) {
    const Frame f = FrameAt(spec.centre, z);
    Vec2 best(0, 0);
    double best_d = clearance(f.c);
    double step = search_radius / 3;
    for (int level = 0; level < 5; ++level) {
      const Vec2 centre = best;
      for (int a = -3; a <= 3; ++a) {
        for (int b = -3; b <= 3; ++b) {
          const Vec2 q = centre + step * Vec2(a, b);
          if (q.norm() > search_radius) continue;
          const double d = clearance(f.c + q.x() * f.n + q.y() * f.b);
          if (d > best_d + 1e-9) {
            best_d = d;
            best = q;
          }
        }
      }
      step /= 3;
    }
    pts.push_back(f.c + best.x() * f.n + best.y() * f.b);
  }
  // Gaussian smoothing (sigma 3 mm), keeping the ends in place.
  const int half = static_cast<int>(std::ceil(9.0 / dz));
  std::vector<Vec3> smooth(pts.size());
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    Vec3 sum = Vec3::Zero();
    double wsum = 0;
    for (int k = -half; k <= half; ++k) {
      const int j = std::clamp(i + k, 0, static_cast<int>(pts.size()) - 1);
      const double w = std::exp(-0.5 * std::pow(k * dz / 3.0, 2));
      sum += w * pts[j];
      wsum += w;
    }
    smooth[i] = sum / wsum;
  }
  ph->path.clear();
  double s = 0;
  for (size_t i = 0; i < smooth.size(); ++i) {
    if (i > 0) s += (smooth[i] - smooth[i - 1]).norm();
    PathSample ps;
    ps.s_mm = s;
    ps.position = smooth[i];
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, smooth.size() - 1);
    ps.tangent = (smooth[b] - smooth[a]).normalized();
    const Vec3 x(1, 0, 0);
    ps.lateral = (x - x.dot(ps.tangent) * ps.tangent).normalized();
    ph->path.push_back(ps);
  }
}

// Where the lumen closes over the path (a median lobe rising from the bladder neck can fill it),
// the exploration stops short: the explored range ends 2 mm before the first path point within
// 1 mm of the wall (the camera keeps 1 mm, ExplorationOptions::min_clearance_mm).
void EndExplorationBeforeTheWall(const SurfaceIndex& index, Phantom* ph) {
  for (double s = ph->explore_start_mm; s <= ph->explore_end_mm; s += 0.25) {
    if (WallClearance(*ph, index, ph->PathAt(s).position) < 1.0) {
      ph->explore_end_mm = std::max(ph->explore_start_mm + 1.0, s - 2.0);
      return;
    }
  }
}

double SoftMin(double a, double b, double k) {
  const double m = std::min(a, b);
  return m - k * std::log(std::exp(-(a - m) / k) + std::exp(-(b - m) / k));
}

double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, 2 * M_PI);
  if (d > M_PI) d -= 2 * M_PI;
  if (d < -M_PI) d += 2 * M_PI;
  return d;
}

Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double t) {
  return a + static_cast<float>(t) * (b - a);
}

// Shared tissue texture: low-frequency colour variation and two scales of vessels.
Eigen::Vector3f Mucosa(const Noise3& noise, const Vec3& p, const Eigen::Vector3f& base,
                       double vessel_strength, double vessel_scale_mm) {
  Eigen::Vector3f c = base;
  const double var = noise.Fbm(p / 7.0, 3);
  const double hue = noise.Fbm(p / 11.0 + Vec3(40, 0, 0), 2);
  c *= static_cast<float>(1.0 + 0.12 * var);
  c.y() *= static_cast<float>(1.0 + 0.10 * hue);
  c.z() *= static_cast<float>(1.0 + 0.12 * hue);
  const double big = noise.Ridge(p / vessel_scale_mm + Vec3(0, 0, 100), 0.07);
  const double small = noise.Ridge(p / (0.4 * vessel_scale_mm) + Vec3(50, 0, 0), 0.05);
  // Vessel visibility varies over the surface (deeper vessels fade).
  const double vis = SmoothStep(-0.4, 0.6, noise.Value(p / 9.0 + Vec3(-30, 0, 0)));
  const double v = vessel_strength * vis * std::max(big, 0.6 * small);
  const Eigen::Vector3f vessel_tint(0.75f, 0.40f, 0.45f);
  c = c.cwiseProduct(Mix(Eigen::Vector3f::Ones(), vessel_tint, v));
  return c.cwiseMax(0.f).cwiseMin(1.f);
}

// ------------------------------------------------------------------------------------ CAO

Phantom BuildCao(const PhantomOptions& options) {
  Phantom ph;
  ph.kind = PhantomKind::kCao;
  ph.seed = options.seed;
  ph.label_names = {"wall", "tumour"};
  Rng rng(MixSeed(options.seed, 0xCA0));
  const double R0 = rng.Uniform(8.0, 10.0);
  const double L = rng.Uniform(80.0, 100.0);
  const double ellipticity = rng.Uniform(0.92, 1.04);  // lateral / anterior-posterior
  const double flat = rng.Uniform(0.72, 0.82);         // posterior chord distance / R0
  const double ring_spacing = rng.Uniform(3.5, 4.5);
  const double ring_amp = rng.Uniform(0.3, 0.5);
  const double ring_sigma = rng.Uniform(0.6, 0.9);
  const double ring_phase = rng.Uniform(0.0, ring_spacing);
  const double bend_x = rng.Uniform(-5.0, 5.0), bend_y = rng.Uniform(-4.0, 4.0);
  const double bend_px = rng.Uniform(0, M_PI), bend_py = rng.Uniform(0, M_PI);
  const double tumour_z = rng.Uniform(0.55, 0.68) * L;
  const double tumour_phi = rng.Uniform(-M_PI, M_PI);
  const double tumour_sz = rng.Uniform(5.5, 7.5);
  const double tumour_sphi = rng.Uniform(1.1, 1.3);
  const double target_block = rng.Uniform(0.45, 0.55);
  struct Nodule {
    double dz, dphi, radius, height;
  };
  std::vector<Nodule> nodules;
  for (int i = 0; i < 7; ++i) {
    nodules.push_back({rng.Uniform(-1.0, 1.0) * tumour_sz, rng.Uniform(-1.0, 1.0) * tumour_sphi,
                       rng.Uniform(1.5, 3.0), rng.Uniform(0.8, 2.0)});
  }
  const Noise3 noise(MixSeed(options.seed, 0x7E57));
  const Noise3 lump(MixSeed(options.seed, 0x1A3));

  LumenSpec spec;
  spec.column_spacing = options.mesh_spacing_mm;
  spec.centre = [=](double z) {
    return Vec3(bend_x * (std::sin(M_PI * z / L + bend_px) - std::sin(bend_px)),
                bend_y * (std::sin(1.3 * M_PI * z / L + bend_py) - std::sin(bend_py)), z);
  };
  // The tube, closed at the far end by a dome (where the carina would be): rays never escape,
  // and the far lumen fades to black by the light's fall-off, not by a hole in the mesh.
  spec.profile = {Vec2(0, R0), Vec2(L, R0)};
  for (int k = 1; k <= 60; ++k) {
    const double a = 0.5 * M_PI * k / 60;
    spec.profile.emplace_back(L + 0.9 * R0 * std::sin(a), R0 * std::cos(a));
  }
  spec.row_spacing = [=](double z) {
    // Denser rows over the tumour, whose steep sides stretch the triangles.
    const double near = std::abs(z - tumour_z) < 1.8 * tumour_sz ? 0.55 : 1.0;
    return options.mesh_spacing_mm * near;
  };
  auto base_radius = [=](double phi) {
    const double c = std::cos(phi) / ellipticity, s = std::sin(phi);
    const double r_ell = R0 / std::sqrt(c * c + s * s);
    const double post = -s;
    const double r_flat = post > 1e-3 ? flat * R0 / post : 1e9;
    return SoftMin(r_ell, r_flat, 0.8);
  };
  spec.radius = [=](const ProfileRow& row, double phi) { return base_radius(phi) * row.r / R0; };
  // Tumour height along d = -u(tumour_phi) before scaling (H = 1).
  auto tumour_shape = [=](double z, double phi, const Vec3& p0) {
    const double dz = z - tumour_z, dphi = AngleDiff(phi, tumour_phi);
    double h = std::exp(-std::pow(dz / tumour_sz, 4)) * std::exp(-std::pow(dphi / tumour_sphi, 4));
    h *= 1.0 + 0.22 * lump.Fbm(p0 / 3.5, 3);
    for (const Nodule& n : nodules) {
      const double ez = dz - n.dz, ea = R0 * AngleDiff(dphi, n.dphi);
      h += n.height / R0 * std::exp(-(ez * ez + ea * ea) / (2 * n.radius * n.radius)) *
           std::exp(-std::pow(dphi / (1.3 * tumour_sphi), 8));
    }
    return std::max(0.0, h);
  };
  // Scale the tumour so it blocks the target share of the cross-section at its centre.
  const Frame ft = FrameAt(spec.centre, tumour_z);
  const Vec3 d_t = -(std::cos(tumour_phi) * ft.n + std::sin(tumour_phi) * ft.b);
  auto section_area = [&](double H) {
    double area = 0;
    const int n = 720;
    Vec2 prev;
    for (int k = 0; k <= n; ++k) {
      const double phi = 2 * M_PI * k / n;
      const Vec3 u = std::cos(phi) * ft.n + std::sin(phi) * ft.b;
      const Vec3 p0 = ft.c + base_radius(phi) * u;
      const Vec3 p = p0 + H * tumour_shape(tumour_z, phi, p0) * d_t;
      const Vec2 q((p - ft.c).dot(ft.n), (p - ft.c).dot(ft.b));
      if (k > 0) area += 0.5 * (prev.x() * q.y() - q.x() * prev.y());
      prev = q;
    }
    return std::abs(area);
  };
  const double area0 = section_area(0);
  double lo = 0, hi = 2.2 * R0;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (1 - section_area(mid) / area0 < target_block ? lo : hi) = mid;
  }
  const double H = 0.5 * (lo + hi);
  const double blocked = 1 - section_area(H) / area0;

  spec.detail = [=](const ProfileRow& row, double phi, const Vec3& p0, const Vec3& n_in,
                    const Frame&) {
    SurfacePoint sp;
    const double post = -std::sin(phi);
    sp.membranous = SmoothStep(0.5, 0.75, post);
    const double zr = row.z - ring_phase + 0.35 * noise.Value(p0 / 4.0 + Vec3(0, 0, 7));
    const double k = std::round(zr / ring_spacing);
    const double dz = zr - k * ring_spacing;
    const double amp = ring_amp * (1.0 + 0.25 * noise.Value(Vec3(k * 1.7, phi, 3.0)));
    sp.ring = (1 - sp.membranous) * std::exp(-dz * dz / (2 * ring_sigma * ring_sigma)) *
              (1 - SmoothStep(L - 6.0, L - 1.0, row.z));
    double inward = amp * sp.ring;
    // Longitudinal folds of the membranous wall and fine mucosal relief.
    inward += sp.membranous * 0.18 *
              noise.Value(Vec3(p0.x() / 0.9, p0.y() / 0.9, p0.z() / 7.0) + Vec3(5, 5, 5));
    inward += 0.08 * noise.Fbm(p0 / 1.5, 2);
    const double h = H * tumour_shape(row.z, phi, p0);
    sp.offset = inward * n_in + h * d_t;
    if (h > 0.3) sp.label = 1;
    return sp;
  };
  spec.shade = [=](const Vec3& p, const SurfacePoint& sp, Eigen::Vector3f* albedo,
                   Eigen::Vector3f* base, float* wet) {
    const Eigen::Vector3f mucosa(0.80f, 0.27f, 0.17f), ring(0.84f, 0.38f, 0.27f),
        membranous(0.78f, 0.24f, 0.16f), tumour(0.66f, 0.17f, 0.13f), necrosis(0.78f, 0.42f, 0.32f);
    Eigen::Vector3f b = Mix(Mix(mucosa, membranous, sp.membranous), ring, 0.6 * sp.ring);
    if (sp.label == 1) b = tumour;
    Eigen::Vector3f a;
    if (sp.label == 1) {
      a = Mucosa(noise, p * 1.4, tumour, 0.9, 2.5);
      const double patch = SmoothStep(0.25, 0.6, lump.Fbm(p / 2.0 + Vec3(9, 9, 9), 3));
      a = Mix(a, necrosis, 0.45 * patch);
    } else {
      a = Mucosa(noise, p, b, 0.55, 4.0);
    }
    *albedo = a;
    *base = b;
    *wet = static_cast<float>(sp.label == 1 ? 0.8 : 1.0);
  };
  BuildLumenMesh(spec, &ph);
  SurfaceIndex index(ph.vertices, ph.triangles);
  BuildPath(spec, index, 3.0, L - 3.0, 0.8 * R0, &ph);
  ph.explore_start_mm = std::max(4.0, tumour_z - 32.0);
  ph.explore_end_mm = std::min(ph.path_length_mm() - 8.0, tumour_z + 1.5 * tumour_sz + 8.0);
  EndExplorationBeforeTheWall(index, &ph);
  ph.parameters = {{"inner_radius_mm", R0},           {"length_mm", L},
                   {"ellipticity", ellipticity},      {"posterior_flattening", 1 - flat},
                   {"ring_spacing_mm", ring_spacing}, {"ring_height_mm", ring_amp},
                   {"tumour_z_mm", tumour_z},         {"tumour_angle_rad", tumour_phi},
                   {"tumour_height_mm", H},           {"tumour_blocked_fraction", blocked}};
  return ph;
}

// ------------------------------------------------------------------------------------ BPH

Phantom BuildBph(const PhantomOptions& options) {
  Phantom ph;
  ph.kind = PhantomKind::kBph;
  ph.seed = options.seed;
  ph.label_names = {"other", "left_lobe", "right_lobe", "median_lobe"};
  Rng rng(MixSeed(options.seed, 0xB9B));
  const double Lu = rng.Uniform(28.0, 36.0);    // urethra length up to the bladder neck
  const double apex = rng.Uniform(4.0, 7.0);    // start of the prostatic urethra
  const double slit_w = rng.Uniform(2.3, 3.0);  // half-width between the lateral lobes
  const double slit_h = rng.Uniform(6.0, 8.0);  // half-height (anterior-posterior)
  const double Rb = rng.Uniform(20.0, 25.0);    // bladder radius
  const double neck_r = rng.Uniform(4.5, 6.0);
  const double median_h = rng.Uniform(4.0, 6.5);
  const double median_st = rng.Uniform(3.5, 5.0);
  const double median_sw = rng.Uniform(3.5, 5.0);
  const double median_t_off = rng.Uniform(0.5, 2.5);
  const double median_phi = -M_PI / 2 + rng.Uniform(-0.2, 0.2);
  const double lobe_bulge = rng.Uniform(1.5, 2.5);  // intravesical part of the lateral lobes
  const double bend_y = rng.Uniform(-3.0, 3.0), bend_x = rng.Uniform(-2.0, 2.0);
  const Noise3 noise(MixSeed(options.seed, 0xB1AD));
  const Noise3 lump(MixSeed(options.seed, 0x10BE));

  LumenSpec spec;
  spec.column_spacing = options.mesh_spacing_mm;
  spec.row_spacing = [=](double) { return options.mesh_spacing_mm; };
  spec.centre = [=](double z) {
    const double s = std::min(z, Lu) / Lu;
    return Vec3(bend_x * s * s, bend_y * s * s, z);
  };
  // Meridian profile: urethra (its radius only sets the row's column count; the slit shape
  // comes from `radius`), then the bladder sphere from the neck to the dome, with the neck
  // rounded by a moving average.
  const double zc = Lu + std::sqrt(Rb * Rb - neck_r * neck_r);
  std::vector<Vec2> poly;
  for (double z = 0; z < Lu; z += 0.1) poly.emplace_back(z, neck_r);
  const double beta0 = std::asin(neck_r / Rb);
  for (double beta = beta0; beta < M_PI; beta += 0.1 / Rb) {
    poly.emplace_back(zc - Rb * std::cos(beta), Rb * std::sin(beta));
  }
  poly.emplace_back(zc + Rb, 0.0);
  {
    std::vector<Vec2> sm = poly;
    const int half = 25;  // ±2.5 mm
    for (int i = 1; i + 1 < static_cast<int>(poly.size()); ++i) {
      Vec2 sum = Vec2::Zero();
      int n = 0;
      for (int k = -half; k <= half; ++k) {
        const int j = i + k;
        if (j < 0 || j >= static_cast<int>(poly.size())) continue;
        sum += poly[j];
        ++n;
      }
      sm[i] = sum / n;
    }
    poly = sm;
  }
  spec.profile = poly;
  double t_neck = 0;
  for (size_t i = 1; i < poly.size() && poly[i].x() < Lu; ++i) {
    t_neck += (poly[i] - poly[i - 1]).norm();
  }
  auto bladder_blend = [=](double z) { return SmoothStep(Lu - 3.0, Lu + 3.0, z); };
  spec.radius = [=](const ProfileRow& row, double phi) {
    // The slit between the lateral lobes: narrow mid-gland, wider at apex and neck.
    const double zn = std::clamp((row.z - apex) / (Lu - apex), 0.0, 1.0);
    const double w = slit_w * (1.0 + 0.6 * std::pow(2 * zn - 1, 4));
    const double c = std::cos(phi) / w, s = std::sin(phi) / slit_h;
    const double slit = 1.0 / std::sqrt(c * c + s * s);
    const double membr = 3.2;  // round membranous urethra before the apex
    const double urethra =
        row.z < apex ? membr + (slit - membr) * SmoothStep(apex - 3, apex, row.z) : slit;
    const double b = bladder_blend(row.z);
    return (1 - b) * urethra + b * row.r;
  };
  spec.detail = [=](const ProfileRow& row, double phi, const Vec3& p0, const Vec3& n_in,
                    const Frame&) {
    SurfacePoint sp;
    sp.bladder = SmoothStep(Lu + 1.0, Lu + 5.0, row.z);
    double inward = 0.06 * noise.Fbm(p0 / 1.2, 2);
    // Bladder trabeculation: a network of shallow ridges.
    inward += sp.bladder * 0.07 * noise.Ridge(p0 / 12.0 + Vec3(3, 3, 3), 0.3);
    // Median lobe: a lumpy mound on the posterior bladder neck.
    const double dt = row.t - (t_neck + median_t_off);
    const double rw = std::max(row.r, 3.0);
    const double dw = rw * AngleDiff(phi, median_phi);
    double median = median_h * std::exp(-0.5 * dt * dt / (median_st * median_st)) *
                    std::exp(-0.5 * dw * dw / (median_sw * median_sw));
    median *= 1.0 + 0.25 * lump.Fbm(p0 / 3.0, 3);
    // Intravesical bulge of the lateral lobes at the neck.
    const double dtl = row.t - (t_neck + 0.5);
    const double lateral =
        lobe_bulge * std::exp(-0.5 * dtl * dtl / 9.0) * std::pow(std::abs(std::cos(phi)), 3.0);
    inward += median + lateral;
    sp.offset = inward * n_in;
    const bool prostatic = row.z > apex && row.t < t_neck + 5.0;
    if (median > std::max(0.4, 0.25 * median_h)) {
      sp.label = 3;
    } else if (prostatic && std::cos(phi) > 0.3) {
      sp.label = 1;
    } else if (prostatic && std::cos(phi) < -0.3) {
      sp.label = 2;
    }
    return sp;
  };
  spec.shade = [=](const Vec3& p, const SurfacePoint& sp, Eigen::Vector3f* albedo,
                   Eigen::Vector3f* base, float* wet) {
    const Eigen::Vector3f urethra(0.80f, 0.30f, 0.22f), lobe(0.82f, 0.40f, 0.32f),
        median(0.82f, 0.37f, 0.30f), bladder(0.85f, 0.40f, 0.29f);
    Eigen::Vector3f b = Mix(urethra, bladder, sp.bladder);
    if (sp.label == 1 || sp.label == 2) b = lobe;
    if (sp.label == 3) b = median;
    double vessels = 0.45 + 0.45 * sp.bladder;
    if (sp.label != 0) vessels = 0.5;
    Eigen::Vector3f a = Mucosa(noise, p, b, vessels, sp.bladder > 0.5 ? 6.0 : 3.5);
    if (sp.label != 0) {
      // Adenomatous lobes: paler, slightly mottled.
      const double mottle = lump.Fbm(p / 1.8 + Vec3(2, 2, 2), 3);
      a *= static_cast<float>(1.0 + 0.08 * mottle);
    }
    *albedo = a.cwiseMin(1.f);
    *base = b;
    *wet = static_cast<float>(sp.label != 0 ? 0.9 : 1.0);
  };
  BuildLumenMesh(spec, &ph);
  SurfaceIndex index(ph.vertices, ph.triangles);
  BuildPath(spec, index, 2.0, zc, 6.0, &ph);
  double s_neck = 0;
  for (const PathSample& ps : ph.path) {
    if (ps.position.z() < Lu) s_neck = ps.s_mm;
  }
  ph.explore_start_mm = std::max(2.0, apex - 1.0);
  ph.explore_end_mm = std::min(ph.path_length_mm() - 6.0, s_neck + 10.0);
  EndExplorationBeforeTheWall(index, &ph);
  ph.parameters = {{"urethra_length_mm", Lu},           {"prostate_apex_mm", apex},
                   {"slit_half_width_mm", slit_w},      {"slit_half_height_mm", slit_h},
                   {"bladder_radius_mm", Rb},           {"bladder_neck_radius_mm", neck_r},
                   {"median_lobe_height_mm", median_h}, {"lateral_lobe_bulge_mm", lobe_bulge}};
  return ph;
}

}  // namespace

std::string PhantomKindName(PhantomKind kind) { return kind == PhantomKind::kCao ? "cao" : "bph"; }

PhantomKind ParsePhantomKind(const std::string& name) {
  if (name == "cao") return PhantomKind::kCao;
  if (name == "bph") return PhantomKind::kBph;
  PERSEUS_THROW_INPUT("phantom: expected 'cao' or 'bph', found '{}'", name);
}

bool PhantomOptions::Check() const {
  PERSEUS_CHECK(mesh_spacing_mm >= 0.05 && mesh_spacing_mm <= 2.0,
                "phantom: mesh_spacing_mm must be in [0.05, 2], found {}", mesh_spacing_mm);
  return true;
}

PathSample Phantom::PathAt(double s_mm) const { return InterpolatePath(path, s_mm); }

PathSample InterpolatePath(const std::vector<PathSample>& path, double s_mm) {
  PERSEUS_REQUIRE(path.size() >= 2, "phantom has no path");
  const double s = std::clamp(s_mm, 0.0, path.back().s_mm);
  size_t i = std::upper_bound(path.begin(), path.end(), s,
                              [](double v, const PathSample& p) { return v < p.s_mm; }) -
             path.begin();
  i = std::clamp<size_t>(i, 1, path.size() - 1) - 1;
  // Catmull–Rom through the neighbouring samples: C1-smooth positions.
  const PathSample& p1 = path[i];
  const PathSample& p2 = path[i + 1];
  const PathSample& p0 = path[i == 0 ? 0 : i - 1];
  const PathSample& p3 = path[std::min(i + 2, path.size() - 1)];
  const double u = (s - p1.s_mm) / std::max(p2.s_mm - p1.s_mm, 1e-12);
  const double u2 = u * u, u3 = u2 * u;
  PathSample out;
  out.s_mm = s;
  out.position = 0.5 * ((2 * p1.position) + (-p0.position + p2.position) * u +
                        (2 * p0.position - 5 * p1.position + 4 * p2.position - p3.position) * u2 +
                        (-p0.position + 3 * p1.position - 3 * p2.position + p3.position) * u3);
  out.tangent = ((1 - u) * p1.tangent + u * p2.tangent).normalized();
  const Vec3 x(1, 0, 0);
  out.lateral = (x - x.dot(out.tangent) * out.tangent).normalized();
  return out;
}

Phantom MakePhantom(const PhantomOptions& options) {
  options.Check();
  return options.kind == PhantomKind::kCao ? BuildCao(options) : BuildBph(options);
}

Phantom MakeCaoPhantom(uint64_t seed, double mesh_spacing_mm) {
  PhantomOptions o;
  o.kind = PhantomKind::kCao;
  o.seed = seed;
  o.mesh_spacing_mm = mesh_spacing_mm;
  return MakePhantom(o);
}

Phantom MakeBphPhantom(uint64_t seed, double mesh_spacing_mm) {
  PhantomOptions o;
  o.kind = PhantomKind::kBph;
  o.seed = seed;
  o.mesh_spacing_mm = mesh_spacing_mm;
  return MakePhantom(o);
}

}  // namespace perseus::sim
