#include "muscle/simplify.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <algorithm>

#include <string>

#include "util/error.h"

namespace facecap {
namespace {

struct SimplifyTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using SimplifyMesh = OpenMesh::TriMesh_ArrayKernelT<SimplifyTraits>;

}  // namespace

DisplayMesh SimplifyForDisplay(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                               int target_triangles, const std::vector<int>& keep, double max_normal_deviation_deg) {
  if (target_triangles < 4) {
    throw InputError("SimplifyForDisplay: the target of " + std::to_string(target_triangles) + " triangles is below 4");
  }
  const int n = static_cast<int>(positions.cols());
  for (const Eigen::Vector3i& t : triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      throw InputError("SimplifyForDisplay: a triangle corner lies outside the " + std::to_string(n) + " vertices");
    }
  }
  for (const int v : keep) {
    if (v < 0 || v >= n) {
      throw InputError("SimplifyForDisplay: vertex " + std::to_string(v) + " to keep lies outside the " +
                       std::to_string(n) + " vertices");
    }
  }
  DisplayMesh out;
  if (static_cast<int>(triangles.size()) <= target_triangles) {
    out.vertices.resize(n);
    for (int v = 0; v < n; ++v) out.vertices[v] = v;
    out.triangles = triangles;
    return out;
  }

  SimplifyMesh mesh;
  OpenMesh::VPropHandleT<int> original;
  mesh.add_property(original);
  std::vector<SimplifyMesh::VertexHandle> handles(n);
  for (int v = 0; v < n; ++v) {
    handles[v] = mesh.add_vertex(SimplifyMesh::Point(positions(0, v), positions(1, v), positions(2, v)));
    mesh.property(original, handles[v]) = v;
  }
  size_t refused = 0;
  for (const Eigen::Vector3i& t : triangles) {
    if (!mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid()) ++refused;
  }
  if (refused > 0) {
    throw InputError("SimplifyForDisplay: " + std::to_string(refused) +
                     " triangles make a non-manifold edge or vertex; repair the mesh (e.g. in "
                     "MeshLab) or draw it at full detail");
  }

  mesh.request_vertex_status();
  for (const int v : keep) mesh.status(handles[v]).set_locked(true);  // the decimater collapses no locked vertex
  mesh.request_face_normals();                                        // for ModNormalFlippingT
  mesh.update_face_normals();
  OpenMesh::Decimater::DecimaterT<SimplifyMesh> decimater(mesh);
  OpenMesh::Decimater::ModQuadricT<SimplifyMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<SimplifyMesh>::Handle flipping;
  decimater.add(quadric);
  decimater.add(flipping);
  decimater.module(quadric).unset_max_err();
  decimater.module(flipping).set_max_normal_deviation(static_cast<float>(max_normal_deviation_deg));
  decimater.initialize();
  decimater.decimate_to_faces(0, static_cast<size_t>(target_triangles));
  mesh.garbage_collection();

  std::vector<int> local(n, -1);
  for (const auto vh : mesh.vertices()) {
    if (mesh.is_isolated(vh)) continue;
    out.vertices.push_back(mesh.property(original, vh));
  }
  std::sort(out.vertices.begin(), out.vertices.end());
  for (int i = 0; i < static_cast<int>(out.vertices.size()); ++i) local[out.vertices[i]] = i;
  out.triangles.reserve(mesh.n_faces());
  for (const auto fh : mesh.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (const auto vh : mesh.fv_range(fh)) t[k++] = local[mesh.property(original, vh)];
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace facecap
