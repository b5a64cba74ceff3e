// The 3-D viewport (a QOpenGLWindow, OpenGL 3.3 core profile): the deformed face lit and
// smooth-shaded with its eyeballs, optional wireframe, marker vertices, marker goals and muscles
// (linear as origin → insertion arrows, ellipsoids as three axis ellipses, the selected muscle's
// zone of influence as a colour map and its handles as small spheres), motion vectors from the
// neutral face (the paper's Fig. 10), with orbit (left drag), pan (right or middle drag), zoom
// (wheel) and front/side/three-quarter views.
//
// Editing: a left press on a muscle handle (the selected muscle's, or any muscle's while the
// muscles are shown) drags it along the skin instead of orbiting (HandlePressed/Dragged/
// Released); a left click that does not drag emits VertexClicked with the skin vertex under the
// cursor. Picking casts the cursor's ray against the deformed mesh on the CPU.
//
// It is a native OpenGL window, not a QOpenGLWidget: a QOpenGLWidget makes Qt compose the whole
// main window through OpenGL on every repaint of any widget, which on a software rasteriser
// (Mesa's llvmpipe) cost most of the CPU and held the live view to ~20 frames/s. Embed it with
// QWidget::createWindowContainer (MainWindow does). Grab() renders a frame offscreen for
// screenshots, since widget grabs do not see a native child window's pixels. On a software
// rasteriser a dense skin is drawn through a reduced mesh (MeshDetail, muscle/simplify.h),
// which halved the live frame's draw for the default head.
//
// It knows faces (muscle module), not the pipeline: callers hand it a face and deformed
// positions; it copies what it draws, so the caller's data may change afterwards. After editing
// the face's muscles or markers in place, call RigChanged().
#pragma once

#include <Eigen/Geometry>
#include <QImage>
#include <QMatrix4x4>
#include <QOpenGLBuffer>
#include <QOpenGLExtraFunctions>
#include <QOpenGLShaderProgram>
#include <QOpenGLVertexArrayObject>
#include <QOpenGLWindow>
#include <QTimer>
#include <QVector3D>
#include <atomic>
#include <memory>
#include <vector>

#include "muscle/deformer.h"
#include "muscle/eyes.h"
#include "muscle/face_model.h"
#include "muscle/mesh_edit.h"
#include "muscle/simplify.h"

namespace facecap {

class FaceViewport : public QOpenGLWindow, protected QOpenGLExtraFunctions {
  Q_OBJECT

 public:
  enum class View { kFront, kThreeQuarter, kSide };
  // From this many skin vertices on, the skin is lit per vertex (see kSkinVertex); coarser meshes
  // are lit per fragment.
  static constexpr int kDenseSkinVertices = 5000;
  // Skins with more triangles than this are drawn through a reduced mesh of about this many
  // when the detail asks for it (muscle/simplify.h).
  static constexpr int kReducedSkinTriangles = 7000;
  // kAutomatic: reduced when OpenGL runs in software (IsSoftwareRenderer), full on a GPU.
  // The wireframe always shows the full mesh; picking and the overlays always use it.
  enum class MeshDetail { kAutomatic, kFull, kReduced };

  explicit FaceViewport(QWindow* parent = nullptr);
  ~FaceViewport() override;

  // Shows `face` (not owned; it must outlive its use here or be replaced). Resets the camera.
  void SetFace(const FaceModel* face);
  // New deformed skin positions (3 × V) and eye poses (one per eye); repaints. `paint_now`:
  // inside this call rather than in an UpdateRequest queued behind whatever the event loop holds
  // (a repaint of the camera views or the chart), for a live frame.
  void SetDeformation(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Isometry3d>& eye_poses,
                      bool paint_now = false);
  void SetView(View view);

  void SetWireframe(bool on);
  void SetMeshDetail(MeshDetail detail);
  MeshDetail mesh_detail() const { return mesh_detail_; }
  // Whether the last frame drew the reduced skin, and its triangle count (0 when it drew none).
  bool drawing_reduced_skin() const { return skin_reduced_; }
  int skin_triangles_drawn() const { return skin_.index_count / 3; }
  // The reduced mesh being drawn, or null (for tests).
  const DisplayMesh* reduced_skin() const { return skin_reduced_ && reduced_build_ ? &reduced_build_->mesh : nullptr; }
  // GL_RENDERER of the window's context (empty before it is up).
  const QString& renderer() const { return renderer_; }
  // Whether an OpenGL renderer string names a software rasteriser (Mesa's llvmpipe, softpipe or
  // swrast, SwiftShader, Windows' basic renderers).
  static bool IsSoftwareRenderer(const QString& renderer);
  void SetShowMarkers(bool on);
  void SetShowMuscles(bool on);
  // Highlights one muscle (−1 for none): zone colour map, handles.
  void SetSelectedMuscle(int muscle);
  int selected_muscle() const { return selected_muscle_; }
  // Motion vectors from the neutral face to the deformed one.
  void SetShowMotion(bool on);
  // Marker goals (model units, one column per face marker; NaN columns are not drawn), joined
  // to their bound vertices; an empty matrix hides them.
  void SetMarkerGoals(const Eigen::Matrix3Xd& goals);
  const Eigen::Matrix3Xd& marker_goals() const { return goals_model_; }
  // Rings one marker (−1 for none), e.g. the one being bound.
  void SetHighlightedMarker(int marker);
  // The face's muscles or markers were edited in place: redraw the zone map, muscles, markers.
  void RigChanged();

  // Picking, in widget coordinates (logical pixels).
  QPointF Project(const Eigen::Vector3d& point) const;
  void Ray(const QPointF& pixel, Eigen::Vector3d* origin, Eigen::Vector3d* direction) const;
  // The deformed-skin vertex under `pixel`, or −1.
  int PickVertex(const QPointF& pixel, Eigen::Vector3d* hit = nullptr) const;
  // {muscle, handle} under `pixel` (within 12 px), or {−1, −1}.
  std::pair<int, int> PickHandle(const QPointF& pixel) const;
  const Eigen::Matrix3Xd& positions() const { return positions_; }

  bool wireframe() const { return wireframe_; }
  // The current view rendered offscreen at the window's size (device pixels), whatever has been
  // swapped to the screen; a null image before the window's OpenGL is up.
  QImage Grab();
  // Number of frames drawn so far (for tests and the status bar).
  int frames_drawn() const { return frames_drawn_; }

 protected:
  void initializeGL() override;
  void resizeGL(int w, int h) override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 signals:
  void HandlePressed(int muscle, int handle);
  void HandleDragged(int muscle, int handle, const Eigen::Vector3d& position);
  void HandleReleased(int muscle, int handle);
  void VertexClicked(int vertex, const Eigen::Vector3d& point);
  // A frame starts drawing (frameSwapped follows when it is on the screen).
  void PaintStarted();

 private:
  struct Vertex {
    float position[3];
    float normal[3];
    float colour[3];
  };
  struct DrawBuffer {
    QOpenGLVertexArrayObject vao;
    QOpenGLBuffer vbo{QOpenGLBuffer::VertexBuffer};
    QOpenGLBuffer ibo{QOpenGLBuffer::IndexBuffer};
    int index_count = 0;
    int vertex_count = 0;
  };
  bool skin_topology_dirty_ = true;  // the skin's index buffer must be (re)built

  void Draw();  // one frame into the bound framebuffer
  void UploadSkin();
  bool UseReducedSkin();  // decides, and starts building the reduced mesh on first use
  void PollReducedSkin();
  void OverlayNormals();  // the full mesh's normals where the overlays need them
  void UploadEyes();
  void UploadOverlays();
  // The overlays' parts (UploadOverlays): marker dots with their goals and the highlighted marker,
  // lifted `lift` off the skin; `goals`: goals_model_ has one column per marker.
  void UploadMarkerPoints(double lift, bool goals);
  // Depth-tested lines: motion vectors and goal → bound-vertex connectors.
  void UploadSurfaceLines(double lift, bool goals);
  void UploadMuscleLines();    // linear muscles as arrows, ellipsoids as three axis ellipses
  void UploadMuscleHandles();  // the shown muscles' handles as small lit spheres
  // A line segment a → b coloured ca → cb, appended to a vertex and an index list.
  static void AddSegment(std::vector<Vertex>* out, std::vector<unsigned>* idx, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b, const Eigen::Vector3f& ca, const Eigen::Vector3f& cb);
  void Upload(DrawBuffer* buffer, const std::vector<Vertex>& vertices, const std::vector<unsigned>& indices);
  QMatrix4x4 ViewMatrix() const;
  QMatrix4x4 ProjectionMatrix() const;

  const FaceModel* face_ = nullptr;
  Eigen::Matrix3Xd positions_;
  Eigen::Matrix3Xd normals_;
  std::vector<Vertex> skin_vertices_;  // kept between frames (half a megabyte for the default head)
  std::vector<EyeMesh> eye_meshes_;
  std::vector<Eigen::Isometry3d> eye_poses_;

  std::unique_ptr<QOpenGLShaderProgram> lit_;
  std::unique_ptr<QOpenGLShaderProgram> flat_;
  std::unique_ptr<QOpenGLShaderProgram> skin_program_;
  bool cull_skin_ = false;  // the skin is closed and wound outward (IsClosedOutward)
  bool cull_eyes_ = false;  // every eyeball mesh is closed and wound outward
  MeshDetail mesh_detail_ = MeshDetail::kAutomatic;
  QString renderer_;
  bool software_renderer_ = false;
  // The reduced skin of the current face, built on Qt's thread pool on first use (the worker
  // owns a share, so a face switched away from mid-build costs nothing but the CPU).
  struct ReducedBuild {
    std::vector<int> markers;  // the marker vertices it keeps (set before it starts)
    std::atomic<bool> done{false};
    DisplayMesh mesh;     // empty when the face could not be reduced: then it is drawn whole
    bool closed = false;  // IsClosedOutward, so back faces may be culled
  };
  std::shared_ptr<ReducedBuild> reduced_build_;
  QTimer reduced_poll_;        // while a build runs: redraw with it once done
  bool skin_reduced_ = false;  // the skin buffers hold the reduced mesh
  // normals_ holds every vertex's normal for positions_ (else only those of the reduced skin and
  // the overlays).
  bool full_normals_ = false;
  VertexTriangles around_;  // the skin's triangles around each vertex
  std::vector<int> overlay_vertices_;
  DrawBuffer skin_, eyes_, markers_, muscles_, handles_, goals_;
  bool gl_ready_ = false;
  bool skin_dirty_ = true, eyes_dirty_ = true, overlays_dirty_ = true;

  bool wireframe_ = false;
  bool show_markers_ = true;
  bool show_muscles_ = false;
  int selected_muscle_ = -1;
  bool show_motion_ = false;
  Eigen::Matrix3Xd goals_model_;
  int highlighted_marker_ = -1;

  // Mouse: a press on a handle drags it; otherwise a drag orbits/pans and a still click picks.
  struct Drag {
    int muscle = -1, handle = -1;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // handle − skin hit under it at the press
    bool on_skin = false;
    Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();  // fallback: screen-parallel plane
  } drag_;
  QPoint press_mouse_;
  bool moved_since_press_ = false;

  // Camera: orbit about `target_` at `distance_`, yaw/pitch in degrees.
  QVector3D target_;
  float radius_ = 1.0f;
  float distance_ = 3.0f;
  float yaw_ = 0.0f;
  float pitch_ = 0.0f;
  QPoint last_mouse_;
  int frames_drawn_ = 0;
};

}  // namespace facecap
