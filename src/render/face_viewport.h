// The 3-D viewport (QOpenGLWidget, OpenGL 3.3 core profile): the deformed face lit and
// smooth-shaded with its eyeballs, optional wireframe, marker vertices and muscles, with
// orbit (left drag), pan (right or middle drag), zoom (wheel) and front/side/three-quarter views.
//
// It knows faces (muscle module), not the pipeline: callers hand it a face and deformed
// positions; it copies what it draws, so the caller's data may change afterwards.
#pragma once

#include <QMatrix4x4>
#include <QOpenGLBuffer>
#include <QOpenGLShaderProgram>
#include <QOpenGLVertexArrayObject>
#include <QOpenGLWidget>
#include <QOpenGLExtraFunctions>
#include <QVector3D>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "muscle/eyes.h"
#include "muscle/face_model.h"

namespace facecap {

class FaceViewport : public QOpenGLWidget, protected QOpenGLExtraFunctions {
  Q_OBJECT

 public:
  enum class View { kFront, kThreeQuarter, kSide };

  explicit FaceViewport(QWidget* parent = nullptr);
  ~FaceViewport() override;

  // Shows `face` (not owned; it must outlive its use here or be replaced). Resets the camera.
  void SetFace(const FaceModel* face);
  // New deformed skin positions (3 × V) and eye poses (one per eye); repaints.
  void SetDeformation(const Eigen::Matrix3Xd& positions,
                      const std::vector<Eigen::Isometry3d>& eye_poses);
  void SetView(View view);

  void SetWireframe(bool on);
  void SetShowMarkers(bool on);
  void SetShowMuscles(bool on);
  // Highlights one muscle (−1 for none).
  void SetSelectedMuscle(int muscle);

  bool wireframe() const { return wireframe_; }
  // Number of frames drawn so far (for tests and the status bar).
  int frames_drawn() const { return frames_drawn_; }

 protected:
  void initializeGL() override;
  void resizeGL(int w, int h) override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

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

  void UploadSkin();
  void UploadEyes();
  void UploadOverlays();
  void Upload(DrawBuffer* buffer, const std::vector<Vertex>& vertices,
              const std::vector<unsigned>& indices);
  QMatrix4x4 ViewMatrix() const;
  QMatrix4x4 ProjectionMatrix() const;

  const FaceModel* face_ = nullptr;
  Eigen::Matrix3Xd positions_;
  Eigen::Matrix3Xd normals_;
  std::vector<EyeMesh> eye_meshes_;
  std::vector<Eigen::Isometry3d> eye_poses_;

  std::unique_ptr<QOpenGLShaderProgram> lit_;
  std::unique_ptr<QOpenGLShaderProgram> flat_;
  DrawBuffer skin_, eyes_, markers_, muscles_;
  bool gl_ready_ = false;
  bool skin_dirty_ = true, eyes_dirty_ = true, overlays_dirty_ = true;

  bool wireframe_ = false;
  bool show_markers_ = true;
  bool show_muscles_ = false;
  int selected_muscle_ = -1;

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
