#include "render/face_viewport.h"

#include <QCoreApplication>
#include <QLineF>
#include <QMouseEvent>
#include <QOpenGLFramebufferObject>
#include <QThreadPool>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <limits>

#include "muscle/deformer.h"
#include "muscle/simplify.h"

namespace facecap {
namespace {

// Skin: Blinn-Phong with a warm key light, a cool fill, a rim light and hemisphere ambient;
// a soft wrap on the diffuse term keeps skin from looking like plastic. Colours are given in
// sRGB: the vertex shader linearises them once per vertex (not per fragment and light), the
// light directions are constants, and the output is gamma-encoded. On a software rasteriser the
// fragment shader is most of the cost of a frame, so it does no work a vertex can do.
constexpr const char* kLitVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_mvp;
uniform mat4 u_model_view;
out vec3 v_position;
out vec3 v_normal;
out vec3 v_albedo;
void main() {
  v_position = (u_model_view * vec4(a_position, 1.0)).xyz;
  v_normal = mat3(u_model_view) * a_normal;
  v_albedo = pow(a_colour, vec3(2.2));
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

constexpr const char* kLitFragment = R"(#version 330 core
in vec3 v_position;
in vec3 v_normal;
in vec3 v_albedo;
uniform float u_shininess;
uniform float u_specular;
out vec4 frag_colour;
const vec3 kKey = vec3(-0.4355, 0.5323, 0.7259);   // normalize(-0.45, 0.55, 0.75)
const vec3 kFill = vec3(0.7814, 0.1116, 0.6140);   // normalize(0.70, 0.10, 0.55)
const vec3 kRim = vec3(0.0, 0.2873, -0.9578);      // normalize(0.0, 0.3, -1.0)
vec3 light(vec3 n, vec3 v, vec3 l, vec3 colour, float wrap) {
  float nl = dot(n, l);
  float diffuse = max((nl + wrap) / (1.0 + wrap), 0.0);
  float spec = nl > 0.0 ? pow(max(dot(n, normalize(l + v)), 0.0), u_shininess) * u_specular : 0.0;
  return colour * (diffuse * v_albedo + vec3(spec));
}
void main() {
  vec3 n = normalize(v_normal);
  vec3 v = normalize(-v_position);
  if (dot(n, v) < 0.0) n = -n;
  vec3 c = light(n, v, kKey, vec3(0.950, 0.9025, 0.836), 0.25);
  c += light(n, v, kFill, vec3(0.245, 0.280, 0.350), 0.4);
  c += light(n, v, kRim, vec3(0.25), 0.0);
  float up = 0.5 + 0.5 * n.y;
  c += v_albedo * mix(vec3(0.16, 0.13, 0.12), vec3(0.20, 0.22, 0.26), up);
  frag_colour = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
)";

// The skin of a dense mesh, cheaper: it is most of the pixels, and on a software rasteriser
// (Mesa's llvmpipe) the per-fragment lighting above was half of a frame's cost (measured: 10 →
// 5 ms of rasterisation per frame). With a vertex every few pixels (the default head), lighting
// each vertex and interpolating the result (Gouraud) looks the same: the same lights, wrap,
// ambient and gamma, the specular sheen of the key light included. Coarse meshes keep the
// per-fragment shader (FaceViewport::kDenseSkinVertices).
constexpr const char* kSkinVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_mvp;
uniform mat4 u_model_view;
uniform float u_shininess;
uniform float u_specular;
out vec3 v_colour;
const vec3 kKey = vec3(-0.4355, 0.5323, 0.7259);   // normalize(-0.45, 0.55, 0.75)
const vec3 kFill = vec3(0.7814, 0.1116, 0.6140);   // normalize(0.70, 0.10, 0.55)
const vec3 kRim = vec3(0.0, 0.2873, -0.9578);      // normalize(0.0, 0.3, -1.0)
vec3 light(vec3 n, vec3 v, vec3 l, vec3 colour, float wrap, vec3 albedo) {
  float nl = dot(n, l);
  float diffuse = max((nl + wrap) / (1.0 + wrap), 0.0);
  float spec = nl > 0.0 ? pow(max(dot(n, normalize(l + v)), 0.0), u_shininess) * u_specular : 0.0;
  return colour * (diffuse * albedo + vec3(spec));
}
void main() {
  vec3 position = (u_model_view * vec4(a_position, 1.0)).xyz;
  vec3 n = normalize(mat3(u_model_view) * a_normal);
  vec3 v = normalize(-position);
  if (dot(n, v) < 0.0) n = -n;
  vec3 albedo = pow(a_colour, vec3(2.2));
  vec3 c = light(n, v, kKey, vec3(0.950, 0.9025, 0.836), 0.25, albedo);
  c += light(n, v, kFill, vec3(0.245, 0.280, 0.350), 0.4, albedo);
  c += light(n, v, kRim, vec3(0.25), 0.0, albedo);
  c += albedo * mix(vec3(0.16, 0.13, 0.12), vec3(0.20, 0.22, 0.26), 0.5 + 0.5 * n.y);
  v_colour = pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2));
  gl_Position = u_mvp * vec4(a_position, 1.0);
}
)";

constexpr const char* kSkinFragment = R"(#version 330 core
in vec3 v_colour;
out vec4 frag_colour;
void main() { frag_colour = vec4(v_colour, 1.0); }
)";

constexpr const char* kFlatVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_mvp;
uniform float u_point_size;
out vec3 v_colour;
void main() {
  v_colour = a_colour;
  gl_Position = u_mvp * vec4(a_position, 1.0);
  gl_PointSize = u_point_size;
}
)";

constexpr const char* kFlatFragment = R"(#version 330 core
in vec3 v_colour;
uniform vec4 u_override;
uniform bool u_round;
out vec4 frag_colour;
void main() {
  if (u_round) {
    vec2 d = gl_PointCoord - vec2(0.5);
    if (dot(d, d) > 0.25) discard;
  }
  frag_colour = vec4(u_override.a > 0.0 ? u_override.rgb : v_colour, 1.0);
}
)";

void Put(float out[3], const Eigen::Vector3d& v) {
  out[0] = static_cast<float>(v.x());
  out[1] = static_cast<float>(v.y());
  out[2] = static_cast<float>(v.z());
}
void Put(float out[3], const Eigen::Vector3f& v) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

// Heat colour for a zone of influence (0 → skin, 1 → saturated orange-red).
Eigen::Vector3f ZoneColour(const Eigen::Vector3f& skin, double t) {
  const Eigen::Vector3f hot(0.95f, 0.25f, 0.10f);
  const float a = static_cast<float>(std::clamp(t, 0.0, 1.0));
  return skin * (1.0f - a) + hot * a;
}

// A unit sphere (latitude/longitude), for handles.
void SphereMesh(int stacks, int slices, std::vector<Eigen::Vector3d>* points, std::vector<Eigen::Vector3i>* triangles) {
  for (int i = 0; i <= stacks; ++i) {
    const double theta = M_PI * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const double phi = 2.0 * M_PI * j / slices;
      points->emplace_back(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    }
  }
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const int a = i * (slices + 1) + j, b = a + slices + 1;
      triangles->emplace_back(a, b, a + 1);
      triangles->emplace_back(a + 1, b, b + 1);
    }
  }
}

Eigen::Vector3d ToEigen(const QVector3D& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

}  // namespace

FaceViewport::FaceViewport(QWindow* parent) : QOpenGLWindow(NoPartialUpdate, parent) {
  reduced_poll_.setInterval(100);
  connect(&reduced_poll_, &QTimer::timeout, this, &FaceViewport::PollReducedSkin);
}

FaceViewport::~FaceViewport() {
  if (!gl_ready_) return;
  makeCurrent();
  for (DrawBuffer* b : {&skin_, &eyes_, &markers_, &muscles_, &handles_, &goals_}) {
    b->vao.destroy();
    b->vbo.destroy();
    b->ibo.destroy();
  }
  lit_.reset();
  skin_program_.reset();
  flat_.reset();
  doneCurrent();
}

void FaceViewport::SetFace(const FaceModel* face) {
  face_ = face;
  positions_ = face ? face->neutral : Eigen::Matrix3Xd();
  eye_meshes_.clear();
  eye_poses_.clear();
  if (face) {
    cull_eyes_ = true;
    for (const EyeSpec& e : face->rig.eyes) {
      eye_meshes_.push_back(MakeEyeMesh(e));
      eye_poses_.push_back(Eigen::Isometry3d::Identity());
      cull_eyes_ = cull_eyes_ && IsClosedOutward(eye_meshes_.back().positions, eye_meshes_.back().triangles);
    }
    const Eigen::Vector3d lo = face->neutral.rowwise().minCoeff();
    const Eigen::Vector3d hi = face->neutral.rowwise().maxCoeff();
    const Eigen::Vector3d c = 0.5 * (lo + hi);
    target_ = QVector3D(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
    radius_ = static_cast<float>(0.5 * (hi - lo).norm());
  }
  cull_skin_ = face && IsClosedOutward(face->neutral, face->triangles);
  reduced_build_.reset();  // a build still running for the last face finishes unseen
  skin_reduced_ = false;
  full_normals_ = false;
  around_ = face ? BuildVertexTriangles(face->VertexCount(), face->triangles) : VertexTriangles{};
  SetView(View::kFront);
  skin_dirty_ = eyes_dirty_ = overlays_dirty_ = skin_topology_dirty_ = true;
  update();
}

void FaceViewport::SetDeformation(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Isometry3d>& eye_poses,
                                  bool paint_now) {
  positions_ = positions;
  if (eye_poses.size() == eye_meshes_.size()) eye_poses_ = eye_poses;
  skin_dirty_ = eyes_dirty_ = overlays_dirty_ = true;
  // A new face is drawn at once, not after the 5 ms by which Qt defers update() to coalesce
  // requests (QT_QPA_UPDATE_IDLE_TIME): for a live capture those 5 ms are latency. One
  // UpdateRequest and no update(): QOpenGLWindow paints on every UpdateRequest, so update() as
  // well drew each live frame twice (measured: 106 draws a second for 59 frames).
  if (paint_now && isExposed()) {
    QEvent request(QEvent::UpdateRequest);
    QCoreApplication::sendEvent(this, &request);
  } else {
    QCoreApplication::postEvent(this, new QEvent(QEvent::UpdateRequest));
  }
}

void FaceViewport::SetView(View view) {
  pitch_ = 0.0f;
  switch (view) {
    case View::kFront:
      yaw_ = 0.0f;
      break;
    case View::kThreeQuarter:
      yaw_ = -35.0f;
      pitch_ = 5.0f;
      break;
    case View::kSide:
      yaw_ = -90.0f;
      break;
  }
  distance_ = radius_ * 3.3f;
  update();
}

void FaceViewport::SetWireframe(bool on) {
  wireframe_ = on;
  skin_dirty_ = true;  // the wireframe shows the full mesh
  update();
}

void FaceViewport::SetMeshDetail(MeshDetail detail) {
  mesh_detail_ = detail;
  skin_dirty_ = true;
  update();
}

bool FaceViewport::IsSoftwareRenderer(const QString& renderer) {
  const QString r = renderer.toLower();
  for (const char* name :
       {"llvmpipe", "softpipe", "swrast", "software rasterizer", "swiftshader", "basic render driver", "gdi generic"}) {
    if (r.contains(QLatin1String(name))) return true;
  }
  return false;
}
void FaceViewport::SetShowMarkers(bool on) {
  show_markers_ = on;
  update();
}
void FaceViewport::SetShowMuscles(bool on) {
  show_muscles_ = on;
  overlays_dirty_ = true;
  update();
}
void FaceViewport::SetSelectedMuscle(int muscle) {
  if (muscle == selected_muscle_) return;
  selected_muscle_ = muscle;
  skin_dirty_ = overlays_dirty_ = true;
  update();
}
void FaceViewport::SetShowMotion(bool on) {
  show_motion_ = on;
  overlays_dirty_ = true;
  update();
}
void FaceViewport::SetMarkerGoals(const Eigen::Matrix3Xd& goals) {
  goals_model_ = goals;
  overlays_dirty_ = true;
  update();
}
void FaceViewport::SetHighlightedMarker(int marker) {
  highlighted_marker_ = marker;
  overlays_dirty_ = true;
  update();
}
void FaceViewport::RigChanged() {
  skin_dirty_ = overlays_dirty_ = true;
  update();
}

QPointF FaceViewport::Project(const Eigen::Vector3d& point) const {
  const QMatrix4x4 mvp = ProjectionMatrix() * ViewMatrix();
  const QVector3D ndc =
      mvp.map(QVector3D(static_cast<float>(point.x()), static_cast<float>(point.y()), static_cast<float>(point.z())));
  return QPointF((ndc.x() + 1.0) * 0.5 * width(), (1.0 - ndc.y()) * 0.5 * height());
}

void FaceViewport::Ray(const QPointF& pixel, Eigen::Vector3d* origin, Eigen::Vector3d* direction) const {
  const QMatrix4x4 inverse = (ProjectionMatrix() * ViewMatrix()).inverted();
  const float x = static_cast<float>(2.0 * pixel.x() / std::max(1, width()) - 1.0);
  const float y = static_cast<float>(1.0 - 2.0 * pixel.y() / std::max(1, height()));
  const Eigen::Vector3d near_point = ToEigen(inverse.map(QVector3D(x, y, -1.0f)));
  const Eigen::Vector3d far_point = ToEigen(inverse.map(QVector3D(x, y, 1.0f)));
  *origin = near_point;
  *direction = (far_point - near_point).normalized();
}

int FaceViewport::PickVertex(const QPointF& pixel, Eigen::Vector3d* hit) const {
  if (!face_ || positions_.cols() != face_->VertexCount()) return -1;
  Eigen::Vector3d o, d;
  Ray(pixel, &o, &d);
  int vertex = -1;
  return IntersectMesh(positions_, face_->triangles, o, d, hit, &vertex) ? vertex : -1;
}

std::pair<int, int> FaceViewport::PickHandle(const QPointF& pixel) const {
  if (!face_) return {-1, -1};
  constexpr double kReachPx = 12.0;
  std::pair<int, int> best = {-1, -1};
  double best_d = kReachPx;
  const int n = static_cast<int>(face_->rig.muscles.size());
  for (int m = 0; m < n; ++m) {
    if (!show_muscles_ && m != selected_muscle_) continue;
    const std::vector<Eigen::Vector3d> handles = MuscleHandles(face_->rig.muscles[m]);
    for (int h = 0; h < static_cast<int>(handles.size()); ++h) {
      // The selected muscle's handles win ties with the others'.
      const double d = QLineF(Project(handles[h]), pixel).length() - (m == selected_muscle_ ? 3.0 : 0.0);
      if (d < best_d) {
        best_d = d;
        best = {m, h};
      }
    }
  }
  return best;
}

void FaceViewport::initializeGL() {
  initializeOpenGLFunctions();
  lit_ = std::make_unique<QOpenGLShaderProgram>();
  lit_->addShaderFromSourceCode(QOpenGLShader::Vertex, kLitVertex);
  lit_->addShaderFromSourceCode(QOpenGLShader::Fragment, kLitFragment);
  lit_->link();
  skin_program_ = std::make_unique<QOpenGLShaderProgram>();
  skin_program_->addShaderFromSourceCode(QOpenGLShader::Vertex, kSkinVertex);
  skin_program_->addShaderFromSourceCode(QOpenGLShader::Fragment, kSkinFragment);
  skin_program_->link();
  flat_ = std::make_unique<QOpenGLShaderProgram>();
  flat_->addShaderFromSourceCode(QOpenGLShader::Vertex, kFlatVertex);
  flat_->addShaderFromSourceCode(QOpenGLShader::Fragment, kFlatFragment);
  flat_->link();
  for (DrawBuffer* b : {&skin_, &eyes_, &markers_, &muscles_, &handles_, &goals_}) {
    b->vao.create();
    b->vbo.create();
    b->ibo.create();
  }
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_PROGRAM_POINT_SIZE);
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  renderer_ = renderer ? QString::fromLatin1(renderer) : QString();
  software_renderer_ = IsSoftwareRenderer(renderer_);
  gl_ready_ = true;
}

void FaceViewport::resizeGL(int, int) {}

void FaceViewport::Upload(DrawBuffer* buffer, const std::vector<Vertex>& vertices,
                          const std::vector<unsigned>& indices) {
  buffer->vao.bind();
  buffer->vbo.bind();
  buffer->vbo.setUsagePattern(QOpenGLBuffer::DynamicDraw);
  buffer->vbo.allocate(vertices.data(), static_cast<int>(vertices.size() * sizeof(Vertex)));
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, position)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, normal)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, colour)));
  buffer->ibo.bind();
  buffer->ibo.allocate(indices.data(), static_cast<int>(indices.size() * sizeof(unsigned)));
  buffer->vao.release();
  buffer->index_count = static_cast<int>(indices.size());
  buffer->vertex_count = static_cast<int>(vertices.size());
}

void FaceViewport::UploadSkin() {
  skin_dirty_ = false;
  if (!face_ || positions_.cols() != face_->VertexCount()) {
    skin_.index_count = 0;
    return;
  }
  const bool reduced = UseReducedSkin();
  if (reduced && !show_motion_) {
    // The full mesh's normals at the kept vertices only: the reduced skin shades as the full
    // one (its own normals, from fewer and longer triangles, showed ripples on the cheeks).
    // Motion vectors start all over the skin and need them all.
    ComputeVertexNormalsAt(positions_, face_->triangles, around_, reduced_build_->mesh.vertices, &normals_);
    full_normals_ = false;
  } else {
    ComputeVertexNormals(positions_, face_->triangles, &normals_);
    full_normals_ = true;
  }
  std::vector<double> zone;
  if (selected_muscle_ >= 0 && selected_muscle_ < static_cast<int>(face_->rig.muscles.size())) {
    const Muscle& m = face_->rig.muscles[selected_muscle_];
    zone.assign(face_->VertexCount(), 0.0);
    double peak = 0.0;
    for (int v = 0; v < face_->VertexCount(); ++v) {
      zone[v] = UnitDisplacement(m, face_->neutral.col(v)).norm();
      peak = std::max(peak, zone[v]);
    }
    if (peak > 0.0) {
      for (double& z : zone) z /= peak;
    }
  }
  const DisplayMesh* shown = reduced ? &reduced_build_->mesh : nullptr;
  const int count = shown ? static_cast<int>(shown->vertices.size()) : face_->VertexCount();
  std::vector<Vertex>& vertices = skin_vertices_;
  vertices.resize(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const int v = shown ? shown->vertices[i] : i;
    Put(vertices[i].position, Eigen::Vector3d(positions_.col(v)));
    Put(vertices[i].normal, Eigen::Vector3d(normals_.col(v)));
    Put(vertices[i].colour, zone.empty() ? face_->skin_colour : ZoneColour(face_->skin_colour, std::sqrt(zone[v])));
  }
  const std::vector<Eigen::Vector3i>& triangles = shown ? shown->triangles : face_->triangles;
  const int index_count = static_cast<int>(3 * triangles.size());
  if (!skin_topology_dirty_ && skin_reduced_ == reduced && skin_.vertex_count == count &&
      skin_.index_count == index_count) {
    // The triangles do not change with the expression: only the vertices go to the GPU again
    // (the 85,000 indices of the default head were rebuilt and re-sent with every frame).
    skin_.vbo.bind();
    skin_.vbo.allocate(vertices.data(), static_cast<int>(vertices.size() * sizeof(Vertex)));
    skin_.vbo.release();
    return;
  }
  skin_topology_dirty_ = false;
  skin_reduced_ = reduced;
  std::vector<unsigned> indices;
  indices.reserve(triangles.size() * 3);
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<unsigned>(t[k]));
  }
  Upload(&skin_, vertices, indices);
}

bool FaceViewport::UseReducedSkin() {
  if (!face_ || wireframe_) return false;
  const bool want =
      mesh_detail_ == MeshDetail::kReduced || (mesh_detail_ == MeshDetail::kAutomatic && software_renderer_);
  if (!want || face_->TriangleCount() <= kReducedSkinTriangles) return false;
  // The marker vertices stay in the reduced mesh, so the markers lie on the surface drawn; a
  // marker bound to another vertex (the tracking dock) asks for a new one.
  std::vector<int> markers;
  for (const MarkerSpec& mk : face_->rig.markers) markers.push_back(mk.vertex);
  if (reduced_build_ && reduced_build_->markers != markers) reduced_build_.reset();
  if (!reduced_build_) {
    // The decimation takes about a second for the default head: it runs on Qt's thread pool
    // on copies of the geometry, and the full skin is drawn until it is done (PollReducedSkin).
    auto build = std::make_shared<ReducedBuild>();
    build->markers = markers;
    reduced_build_ = build;
    QThreadPool::globalInstance()->start([build, neutral = face_->neutral, triangles = face_->triangles] {
      // Nobody waits for a build the viewport has dropped (another face, other markers).
      if (build.use_count() > 1) {
        try {
          build->mesh = SimplifyForDisplay(neutral, triangles, kReducedSkinTriangles, build->markers);
          build->closed = IsClosedOutward(neutral(Eigen::all, build->mesh.vertices), build->mesh.triangles);
        } catch (...) {
          build->mesh = {};  // a mesh the decimater cannot hold is drawn whole
        }
      }
      build->done.store(true, std::memory_order_release);
    });
    reduced_poll_.start();
  }
  return reduced_build_->done.load(std::memory_order_acquire) && !reduced_build_->mesh.triangles.empty();
}

void FaceViewport::PollReducedSkin() {
  if (!reduced_build_ || reduced_build_->done.load(std::memory_order_acquire)) {
    reduced_poll_.stop();
    skin_dirty_ = true;
    update();
  }
}

void FaceViewport::UploadEyes() {
  eyes_dirty_ = false;
  std::vector<Vertex> vertices;
  std::vector<unsigned> indices;
  for (size_t e = 0; e < eye_meshes_.size(); ++e) {
    const EyeMesh& mesh = eye_meshes_[e];
    const Eigen::Isometry3d& pose = eye_poses_[e];
    const auto base = static_cast<unsigned>(vertices.size());
    for (Eigen::Index i = 0; i < mesh.positions.cols(); ++i) {
      Vertex vx{};
      Put(vx.position, Eigen::Vector3d(pose * Eigen::Vector3d(mesh.positions.col(i))));
      Put(vx.normal, Eigen::Vector3d(pose.linear() * mesh.normals.col(i)));
      Put(vx.colour, Eigen::Vector3f(mesh.colours.col(i)));
      vertices.push_back(vx);
    }
    for (const auto& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) indices.push_back(base + static_cast<unsigned>(t[k]));
    }
  }
  Upload(&eyes_, vertices, indices);
}

void FaceViewport::OverlayNormals() {
  if (full_normals_) return;
  if (show_motion_) {  // motion vectors start all over the skin
    ComputeVertexNormals(positions_, face_->triangles, &normals_);
    full_normals_ = true;
    return;
  }
  overlay_vertices_.clear();
  for (const MarkerSpec& mk : face_->rig.markers) overlay_vertices_.push_back(mk.vertex);
  ComputeVertexNormalsAt(positions_, face_->triangles, around_, overlay_vertices_, &normals_);
}

void FaceViewport::UploadOverlays() {
  overlays_dirty_ = false;
  if (!face_ || positions_.cols() != face_->VertexCount()) return;
  OverlayNormals();
  const double lift = 0.004 * radius_;
  const bool goals = goals_model_.cols() == static_cast<Eigen::Index>(face_->rig.markers.size());
  UploadMarkerPoints(lift, goals);
  UploadSurfaceLines(lift, goals);
  UploadMuscleLines();
  UploadMuscleHandles();
}

void FaceViewport::UploadMarkerPoints(double lift, bool goals) {
  // Markers: round blue dots lifted slightly off the skin along the normal.
  std::vector<Vertex> points;
  std::vector<unsigned> point_idx;
  for (const MarkerSpec& mk : face_->rig.markers) {
    Vertex vx{};
    Eigen::Vector3d n =
        normals_.cols() == positions_.cols() ? Eigen::Vector3d(normals_.col(mk.vertex)) : Eigen::Vector3d::UnitZ();
    Put(vx.position, Eigen::Vector3d(positions_.col(mk.vertex) + lift * n));
    Put(vx.colour,
        mk.role == MarkerRole::kAnchor ? Eigen::Vector3f(0.05f, 0.75f, 0.95f) : Eigen::Vector3f(0.10f, 0.25f, 0.95f));
    point_idx.push_back(static_cast<unsigned>(points.size()));
    points.push_back(vx);
  }
  // Marker goals (green) and the highlighted marker (yellow, drawn last so it is on top).
  if (goals) {
    for (Eigen::Index j = 0; j < goals_model_.cols(); ++j) {
      if (!goals_model_.col(j).allFinite()) continue;
      Vertex vx{};
      Put(vx.position, Eigen::Vector3d(goals_model_.col(j)));
      Put(vx.colour, Eigen::Vector3f(0.15f, 0.85f, 0.25f));
      point_idx.push_back(static_cast<unsigned>(points.size()));
      points.push_back(vx);
    }
  }
  if (highlighted_marker_ >= 0 && highlighted_marker_ < static_cast<int>(face_->rig.markers.size())) {
    const int v = face_->rig.markers[highlighted_marker_].vertex;
    Vertex vx{};
    Put(vx.position, Eigen::Vector3d(positions_.col(v) + 2.0 * lift * Eigen::Vector3d(normals_.col(v))));
    Put(vx.colour, Eigen::Vector3f(1.0f, 0.85f, 0.1f));
    point_idx.push_back(static_cast<unsigned>(points.size()));
    points.push_back(vx);
  }
  Upload(&markers_, points, point_idx);
}

void FaceViewport::AddSegment(std::vector<Vertex>* out, std::vector<unsigned>* idx, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, const Eigen::Vector3f& ca, const Eigen::Vector3f& cb) {
  Vertex va{}, vb{};
  Put(va.position, a);
  Put(vb.position, b);
  Put(va.colour, ca);
  Put(vb.colour, cb);
  for (const Vertex& v : {va, vb}) {
    idx->push_back(static_cast<unsigned>(out->size()));
    out->push_back(v);
  }
}

void FaceViewport::UploadSurfaceLines(double lift, bool goals) {
  // Depth-tested lines: motion vectors from the neutral face (yellow → red with length, dark at the tail)
  // and goal → bound-vertex connectors.
  std::vector<Vertex> surface_lines;
  std::vector<unsigned> surface_idx;
  auto surface_segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3f& ca,
                             const Eigen::Vector3f& cb) { AddSegment(&surface_lines, &surface_idx, a, b, ca, cb); };
  if (show_motion_) {
    const Eigen::VectorXd length = (positions_ - face_->neutral).colwise().norm();
    const double peak = length.maxCoeff();
    const int stride = std::max(1, face_->VertexCount() / 2500);
    if (peak > 1e-6 * radius_) {
      for (int v = 0; v < face_->VertexCount(); v += stride) {
        if (length[v] < 0.03 * peak) continue;
        const float t = static_cast<float>(length[v] / peak);
        const Eigen::Vector3d n = 3.0 * lift * normals_.col(v);
        const Eigen::Vector3f tip(1.0f, 0.95f - 0.8f * t, 0.25f - 0.2f * t);  // yellow → red
        surface_segment(face_->neutral.col(v) + n, positions_.col(v) + n, 0.55f * tip, tip);
      }
    }
  }
  if (goals) {
    for (Eigen::Index j = 0; j < goals_model_.cols(); ++j) {
      if (!goals_model_.col(j).allFinite()) continue;
      surface_segment(goals_model_.col(j), positions_.col(face_->rig.markers[j].vertex),
                      Eigen::Vector3f(0.15f, 0.85f, 0.25f), Eigen::Vector3f(0.15f, 0.85f, 0.25f));
    }
  }
  Upload(&goals_, surface_lines, surface_idx);
}

void FaceViewport::UploadMuscleLines() {
  // Muscles: linear as origin → insertion with an arrow head; ellipsoids as three axis ellipses.
  std::vector<Vertex> lines;
  std::vector<unsigned> line_idx;
  auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3f& c) {
    AddSegment(&lines, &line_idx, a, b, c, c);
  };
  if (show_muscles_ || selected_muscle_ >= 0) {
    for (size_t i = 0; i < face_->rig.muscles.size(); ++i) {
      const Muscle& m = face_->rig.muscles[i];
      const bool selected = static_cast<int>(i) == selected_muscle_;
      if (!show_muscles_ && !selected) continue;
      const Eigen::Vector3f colour =
          selected ? Eigen::Vector3f(1.0f, 0.85f, 0.1f) : Eigen::Vector3f(0.85f, 0.15f, 0.15f);
      if (m.type == MuscleType::kLinear) {
        segment(m.origin, m.insertion, colour);
        const Eigen::Vector3d dir = (m.insertion - m.origin).normalized();
        Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ());
        if (side.norm() < 1e-6) side = dir.cross(Eigen::Vector3d::UnitY());
        side.normalize();
        const double head = 0.15 * (m.insertion - m.origin).norm();
        segment(m.insertion, m.insertion - head * dir + 0.5 * head * side, colour);
        segment(m.insertion, m.insertion - head * dir - 0.5 * head * side, colour);
      } else {
        constexpr int kSteps = 48;
        for (int plane = 0; plane < 3; ++plane) {
          const int a = plane, b = (plane + 1) % 3;
          for (int s = 0; s < kSteps; ++s) {
            auto at = [&](int k) {
              const double t = 2.0 * M_PI * k / kSteps;
              Eigen::Vector3d local = Eigen::Vector3d::Zero();
              local[a] = m.semi_axes[a] * std::cos(t);
              local[b] = m.semi_axes[b] * std::sin(t);
              return Eigen::Vector3d(m.centre + m.axes.transpose() * local);
            };
            segment(at(s), at(s + 1), colour);
          }
        }
      }
    }
  }
  Upload(&muscles_, lines, line_idx);
}

void FaceViewport::UploadMuscleHandles() {
  // Handles of the selected muscle (all muscles' when they are shown): small lit spheres,
  // the origin/centre red, the insertion/axis tips yellow, the one being dragged white.
  std::vector<Vertex> sphere_vertices;
  std::vector<unsigned> sphere_idx;
  std::vector<Eigen::Vector3d> unit_points;
  std::vector<Eigen::Vector3i> unit_triangles;
  SphereMesh(8, 14, &unit_points, &unit_triangles);
  const int n = static_cast<int>(face_->rig.muscles.size());
  for (int m = 0; m < n; ++m) {
    const bool selected = m == selected_muscle_;
    if (!show_muscles_ && !selected) continue;
    const std::vector<Eigen::Vector3d> handles = MuscleHandles(face_->rig.muscles[m]);
    for (int h = 0; h < static_cast<int>(handles.size()); ++h) {
      const double r = (selected ? 0.022 : 0.012) * radius_;
      Eigen::Vector3f colour = h == 0 ? Eigen::Vector3f(0.90f, 0.20f, 0.15f) : Eigen::Vector3f(1.00f, 0.80f, 0.10f);
      if (!selected) colour *= 0.7f;
      if (m == drag_.muscle && h == drag_.handle) colour = Eigen::Vector3f(1.0f, 1.0f, 1.0f);
      const auto base = static_cast<unsigned>(sphere_vertices.size());
      for (const Eigen::Vector3d& u : unit_points) {
        Vertex vx{};
        Put(vx.position, Eigen::Vector3d(handles[h] + r * u));
        Put(vx.normal, u);
        Put(vx.colour, colour);
        sphere_vertices.push_back(vx);
      }
      for (const auto& t : unit_triangles) {
        for (int k = 0; k < 3; ++k) sphere_idx.push_back(base + static_cast<unsigned>(t[k]));
      }
    }
  }
  Upload(&handles_, sphere_vertices, sphere_idx);
}

QMatrix4x4 FaceViewport::ViewMatrix() const {
  QMatrix4x4 view;
  view.translate(0.0f, 0.0f, -distance_);
  view.rotate(pitch_, 1.0f, 0.0f, 0.0f);
  view.rotate(-yaw_, 0.0f, 1.0f, 0.0f);
  view.translate(-target_);
  return view;
}

QMatrix4x4 FaceViewport::ProjectionMatrix() const {
  QMatrix4x4 proj;
  const float aspect = height() > 0 ? static_cast<float>(width()) / height() : 1.0f;
  proj.perspective(30.0f, aspect, std::max(0.01f, distance_ - 3.0f * radius_), distance_ + 3.0f * radius_);
  return proj;
}

void FaceViewport::paintGL() {
  emit PaintStarted();
  Draw();
  ++frames_drawn_;
}

QImage FaceViewport::Grab() {
  if (!gl_ready_ || !isValid()) return {};
  makeCurrent();
  QOpenGLFramebufferObjectFormat format;
  format.setAttachment(QOpenGLFramebufferObject::Depth);
  QOpenGLFramebufferObject fbo(size() * devicePixelRatio(), format);
  fbo.bind();
  Draw();
  QImage image = fbo.toImage();
  fbo.release();
  doneCurrent();
  image.setDevicePixelRatio(devicePixelRatio());
  return image;
}

void FaceViewport::Draw() {
  const qreal dpr = devicePixelRatio();
  glViewport(0, 0, static_cast<int>(width() * dpr), static_cast<int>(height() * dpr));
  glClearColor(0.17f, 0.18f, 0.20f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (!face_) return;
  if (skin_dirty_) UploadSkin();
  if (eyes_dirty_) UploadEyes();
  if (overlays_dirty_) UploadOverlays();

  const QMatrix4x4 model_view = ViewMatrix();
  const QMatrix4x4 mvp = ProjectionMatrix() * model_view;

  if (skin_.index_count > 0) {
    QOpenGLShaderProgram* program = face_->VertexCount() >= kDenseSkinVertices ? skin_program_.get() : lit_.get();
    program->bind();
    program->setUniformValue("u_mvp", mvp);
    program->setUniformValue("u_model_view", model_view);
    program->setUniformValue("u_shininess", 18.0f);
    program->setUniformValue("u_specular", 0.08f);
    // A closed, outward-wound skin never shows a back face from outside: culling them halves
    // the triangles rasterised (a third of a frame's cost on a software rasteriser).
    if (skin_reduced_ ? reduced_build_ && reduced_build_->closed : cull_skin_) glEnable(GL_CULL_FACE);
    glEnable(GL_POLYGON_OFFSET_FILL);  // the wireframe, when drawn, lies on top
    glPolygonOffset(1.0f, 1.0f);
    skin_.vao.bind();
    glDrawElements(GL_TRIANGLES, skin_.index_count, GL_UNSIGNED_INT, nullptr);
    skin_.vao.release();
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_CULL_FACE);
    program->release();
  }
  if (eyes_.index_count > 0) {
    lit_->bind();
    lit_->setUniformValue("u_mvp", mvp);
    lit_->setUniformValue("u_model_view", model_view);
    lit_->setUniformValue("u_shininess", 80.0f);
    lit_->setUniformValue("u_specular", 0.6f);
    // The far half of an eyeball faces away: culled, as the skin's back faces are.
    if (cull_eyes_) glEnable(GL_CULL_FACE);
    eyes_.vao.bind();
    glDrawElements(GL_TRIANGLES, eyes_.index_count, GL_UNSIGNED_INT, nullptr);
    eyes_.vao.release();
    glDisable(GL_CULL_FACE);
    lit_->release();
  }

  flat_->bind();
  flat_->setUniformValue("u_mvp", mvp);
  flat_->setUniformValue("u_round", false);
  flat_->setUniformValue("u_point_size", 1.0f);
  if (wireframe_ && skin_.index_count > 0) {
    flat_->setUniformValue("u_override", QVector4D(0.25f, 0.18f, 0.15f, 1.0f));
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    skin_.vao.bind();
    glDrawElements(GL_TRIANGLES, skin_.index_count, GL_UNSIGNED_INT, nullptr);
    skin_.vao.release();
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  }
  flat_->setUniformValue("u_override", QVector4D(0.0f, 0.0f, 0.0f, 0.0f));
  if (goals_.index_count > 0) {
    goals_.vao.bind();
    glDrawElements(GL_LINES, goals_.index_count, GL_UNSIGNED_INT, nullptr);
    goals_.vao.release();
  }
  if (muscles_.index_count > 0) {
    glDisable(GL_DEPTH_TEST);
    muscles_.vao.bind();
    glDrawElements(GL_LINES, muscles_.index_count, GL_UNSIGNED_INT, nullptr);
    muscles_.vao.release();
    glEnable(GL_DEPTH_TEST);
  }
  if (show_markers_ && markers_.index_count > 0) {
    flat_->setUniformValue("u_round", true);
    flat_->setUniformValue("u_point_size", std::max(6.0f, 0.012f * height()));
    markers_.vao.bind();
    glDrawElements(GL_POINTS, markers_.index_count, GL_UNSIGNED_INT, nullptr);
    markers_.vao.release();
  }
  flat_->release();
  if (handles_.index_count > 0) {
    // Handles stay visible through the skin (origins lie under it, on the bone).
    glClear(GL_DEPTH_BUFFER_BIT);
    lit_->bind();
    lit_->setUniformValue("u_mvp", mvp);
    lit_->setUniformValue("u_model_view", model_view);
    lit_->setUniformValue("u_shininess", 40.0f);
    lit_->setUniformValue("u_specular", 0.3f);
    handles_.vao.bind();
    glDrawElements(GL_TRIANGLES, handles_.index_count, GL_UNSIGNED_INT, nullptr);
    handles_.vao.release();
    lit_->release();
  }
}

void FaceViewport::mousePressEvent(QMouseEvent* event) {
  last_mouse_ = press_mouse_ = event->position().toPoint();
  moved_since_press_ = false;
  drag_ = Drag{};
  if (event->button() != Qt::LeftButton || !face_) return;
  const auto [m, h] = PickHandle(event->position());
  if (m < 0) return;
  drag_.muscle = m;
  drag_.handle = h;
  const Eigen::Vector3d handle = MuscleHandles(face_->rig.muscles[m])[h];
  drag_.plane_point = handle;
  Eigen::Vector3d hit;
  drag_.on_skin = PickVertex(Project(handle), &hit) >= 0;
  if (drag_.on_skin) drag_.offset = handle - hit;
  overlays_dirty_ = true;
  emit HandlePressed(m, h);
  update();
}

void FaceViewport::mouseReleaseEvent(QMouseEvent* event) {
  if (drag_.muscle >= 0) {
    const Drag done = drag_;
    drag_ = Drag{};
    overlays_dirty_ = true;
    emit HandleReleased(done.muscle, done.handle);
    update();
    return;
  }
  if (event->button() == Qt::LeftButton && !moved_since_press_) {
    Eigen::Vector3d hit;
    const int v = PickVertex(event->position(), &hit);
    if (v >= 0) emit VertexClicked(v, hit);
  }
}

void FaceViewport::mouseMoveEvent(QMouseEvent* event) {
  const QPoint p = event->position().toPoint();
  const QPoint d = p - last_mouse_;
  last_mouse_ = p;
  if ((p - press_mouse_).manhattanLength() > 3) moved_since_press_ = true;
  if (drag_.muscle >= 0 && (event->buttons() & Qt::LeftButton)) {
    // Along the skin, keeping the handle's offset from the skin under it; off the skin, in the
    // screen-parallel plane through where the handle was.
    Eigen::Vector3d hit, position;
    if (drag_.on_skin && PickVertex(event->position(), &hit) >= 0) {
      position = hit + drag_.offset;
    } else {
      Eigen::Vector3d o, dir;
      Ray(event->position(), &o, &dir);
      Eigen::Vector3d forward, unused;
      Ray(QPointF(0.5 * width(), 0.5 * height()), &unused, &forward);
      const double denom = dir.dot(forward);
      if (std::abs(denom) < 1e-9) return;
      position = o + ((drag_.plane_point - o).dot(forward) / denom) * dir;
    }
    emit HandleDragged(drag_.muscle, drag_.handle, position);
    return;
  }
  if (event->buttons() & Qt::LeftButton) {
    yaw_ -= 0.4f * d.x();
    pitch_ = std::clamp(pitch_ + 0.4f * d.y(), -85.0f, 85.0f);
  } else if (event->buttons() & (Qt::RightButton | Qt::MiddleButton)) {
    const float scale = distance_ * 0.0015f;
    QMatrix4x4 rot;
    rot.rotate(yaw_, 0.0f, 1.0f, 0.0f);
    rot.rotate(-pitch_, 1.0f, 0.0f, 0.0f);
    target_ -= rot.map(QVector3D(d.x() * scale, -d.y() * scale, 0.0f));
  }
  update();
}

void FaceViewport::wheelEvent(QWheelEvent* event) {
  const float steps = event->angleDelta().y() / 120.0f;
  distance_ = std::clamp(distance_ * std::pow(0.88f, steps), 0.3f * radius_, 12.0f * radius_);
  update();
}

}  // namespace facecap
