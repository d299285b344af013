// Phantoms: labelled triangle meshes (mm, the "CT" frame) of the anatomy the endoscope explores.
//
//   CAO — a trachea (16–20 mm inner diameter, 80–100 mm long) on a gently curved centreline,
//         cartilage rings as shallow ridges every few mm, a flatter posterior (membranous) wall
//         and an irregular lumpy tumour on the wall that blocks about half of the lumen's
//         cross-section. Labels: 0 wall, 1 tumour.
//   BPH — a prostatic urethra squeezed into a slit by two lateral lobes, a median lobe at the
//         bladder neck, opening into a large bladder cavity. Labels: 0 other tissue,
//         1 left lobe, 2 right lobe, 3 median lobe.
//
// Both are built from a parametric surface around a centreline (rows along the lumen, columns
// around it, each row sampled at about `mesh_spacing_mm`), so the mesh is dense enough to be the
// "segmented CT" surface itself. Each seed gives a different phantom of the same kind.
//
// CT frame: the lumen starts near the origin and runs along +z; +x is the patient's left, +y
// anterior (so the CAO's posterior wall and the BPH's median lobe lie towards -y).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace perseus::sim {

enum class PhantomKind { kCao, kBph };

// "cao" / "bph"; ParsePhantomKind throws InputError naming the accepted values.
std::string PhantomKindName(PhantomKind kind);
PhantomKind ParsePhantomKind(const std::string& name);

struct PhantomOptions {
  PhantomKind kind = PhantomKind::kCao;
  uint64_t seed = 1;
  // Target edge length of the mesh (mm). 0.25 keeps edges under about 0.3 mm; tests may use a
  // coarser mesh (0.5–1.0) for speed — the ground truth stays exact for any spacing because it
  // is computed from the same mesh that is rendered.
  double mesh_spacing_mm = 0.25;
  bool Check() const;
};

// A point of the collision-free path along the lumen that trajectories follow.
struct PathSample {
  double s_mm = 0;           // arc length from the first sample
  Eigen::Vector3d position;  // CT frame, mm
  Eigen::Vector3d tangent;   // unit, along the lumen (into the anatomy)
  Eigen::Vector3d lateral;   // unit, perpendicular to tangent (towards +x of the CT frame)
};

struct Phantom {
  PhantomKind kind = PhantomKind::kCao;
  uint64_t seed = 0;

  // The mesh (CT frame, mm). Normals are unit vertex normals pointing into the lumen.
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<uint8_t> vertex_labels;
  std::vector<uint8_t> triangle_labels;  // the label every rendered pixel of that triangle gets
  // Linear RGB albedo in [0, 1]: full detail, and its smooth per-region base (the renderer
  // blends them to scale texture contrast).
  std::vector<Eigen::Vector3f> albedo;
  std::vector<Eigen::Vector3f> albedo_base;
  // Per-vertex wetness in [0, 1] scaling the specular highlight.
  std::vector<float> wetness;

  // The collision-free path trajectories follow, from the entrance into the anatomy, and the
  // range of it that trajectories should explore.
  std::vector<PathSample> path;
  double explore_start_mm = 0, explore_end_mm = 0;

  // Names of the labels (index = label value) and the shape parameters drawn from the seed
  // (written into meta.yaml).
  std::vector<std::string> label_names;
  std::map<std::string, double> parameters;

  // The path point at arc length s (clamped to the path), interpolated smoothly.
  PathSample PathAt(double s_mm) const;
  double path_length_mm() const { return path.empty() ? 0.0 : path.back().s_mm; }
};

// The point of a path at arc length s (clamped), Catmull–Rom through the samples.
PathSample InterpolatePath(const std::vector<PathSample>& path, double s_mm);

Phantom MakePhantom(const PhantomOptions& options);
// Shorthands with the default mesh spacing (or a given one).
Phantom MakeCaoPhantom(uint64_t seed, double mesh_spacing_mm = 0.25);
Phantom MakeBphPhantom(uint64_t seed, double mesh_spacing_mm = 0.25);

}  // namespace perseus::sim
