#include "perseus/sim/surface_index.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>

#include "perseus/util/check.h"

namespace perseus::sim {

struct SurfaceIndex::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
};

namespace {

struct QueryData {
  const std::vector<Eigen::Vector3f>* v;
  const std::vector<Eigen::Vector3i>* f;
  ClosestPointResult* result;
};

bool ClosestPointCallback(RTCPointQueryFunctionArguments* args) {
  auto* data = static_cast<QueryData*>(args->userPtr);
  const uint32_t prim = args->primID;
  const Eigen::Vector3i& tri = (*data->f)[prim];
  const Eigen::Vector3d p(args->query->x, args->query->y, args->query->z);
  const Eigen::Vector3d q =
      ClosestPointOnTriangle(p, (*data->v)[tri[0]].cast<double>(),
                             (*data->v)[tri[1]].cast<double>(), (*data->v)[tri[2]].cast<double>());
  const double d = (q - p).norm();
  if (d < data->result->distance) {
    data->result->distance = d;
    data->result->prim = prim;
    data->result->point = q;
    args->query->radius = static_cast<float>(d);
    return true;
  }
  return false;
}

}  // namespace

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Region tests on the barycentric coordinates of p's projection (vertex, edge, face regions).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = va + vb + vc;
  if (std::abs(denom) < 1e-300) return a;  // degenerate triangle
  const double v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

SurfaceIndex::SurfaceIndex(const std::vector<Eigen::Vector3f>& vertices,
                           const std::vector<Eigen::Vector3i>& triangles)
    : impl_(std::make_unique<Impl>()) {
  PERSEUS_REQUIRE(!vertices.empty() && !triangles.empty(), "empty mesh");
  impl_->v = vertices;
  impl_->f = triangles;
  impl_->device = rtcNewDevice("threads=1");
  PERSEUS_REQUIRE(impl_->device != nullptr, "rtcNewDevice failed");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) {
    vb[3 * i] = vertices[i].x();
    vb[3 * i + 1] = vertices[i].y();
    vb[3 * i + 2] = vertices[i].z();
  }
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles.size()));
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(triangles[i][k]);
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
}

SurfaceIndex::~SurfaceIndex() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

RayHit SurfaceIndex::Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                               float t_near, float t_far) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFF;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayHit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.valid = true;
    hit.t = rh.ray.tfar;
    hit.prim = rh.hit.primID;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
  }
  return hit;
}

void SurfaceIndex::Intersect8(const Eigen::Vector3f& origin, const Eigen::Vector3f* dirs,
                              const bool* active, RayHit* hits) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[8];
  for (int i = 0; i < 8; ++i) {
    valid[i] = active[i] ? -1 : 0;
    rh.ray.org_x[i] = origin.x();
    rh.ray.org_y[i] = origin.y();
    rh.ray.org_z[i] = origin.z();
    rh.ray.dir_x[i] = dirs[i].x();
    rh.ray.dir_y[i] = dirs[i].y();
    rh.ray.dir_z[i] = dirs[i].z();
    rh.ray.tnear[i] = 0.f;
    rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
    rh.ray.time[i] = 0.f;
    rh.ray.mask[i] = 0xFFFFFFFF;
    rh.ray.id[i] = i;
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect8(valid, impl_->scene, &context, &rh);
  for (int i = 0; i < 8; ++i) {
    hits[i] = RayHit();
    if (active[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      hits[i].valid = true;
      hits[i].t = rh.ray.tfar[i];
      hits[i].prim = rh.hit.primID[i];
      hits[i].u = rh.hit.u[i];
      hits[i].v = rh.hit.v[i];
    }
  }
}

ClosestPointResult SurfaceIndex::ClosestPoint(const Eigen::Vector3d& p, double max_distance) const {
  ClosestPointResult result;
  QueryData data{&impl_->v, &impl_->f, &result};
  RTCPointQuery query;
  query.x = static_cast<float>(p.x());
  query.y = static_cast<float>(p.y());
  query.z = static_cast<float>(p.z());
  query.time = 0.f;
  query.radius = static_cast<float>(std::min(max_distance, 1e7));
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, ClosestPointCallback, &data);
  return result;
}

}  // namespace perseus::sim
