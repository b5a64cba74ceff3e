// Capture ▸ Calibrate performer: after the neutral capture, a short range-of-motion take that
// prompts each pose in turn (neutral, the six expressions, jaw open, brows up, smile, pucker,
// sneer) with a countdown and the progress over the poses, collecting the IK's goals of every
// solved frame; at the end the take is handed back (take()), and MainWindow fits the performer
// from it on the pipeline's thread (ik/performer.h), applies it and saves it.
//
// The prompts advance by frames of the source, not by the wall clock: `ready_s` and `hold_s`
// are counted in frames at the source's rate, so a slow machine shows each pose for as many
// frames as a fast one (and a test drives it with a fixed number of frames).
#pragma once

#include <QDialog>
#include <QLabel>
#include <QListWidget>
#include <QProgressBar>
#include <QPushButton>
#include <QStringList>
#include <memory>

#include "ik/performer.h"
#include "pipeline_worker.h"

namespace facecap {

class PerformerCalibration : public QDialog {
  Q_OBJECT

 public:
  struct Pose {
    QString name, prompt;
  };
  static const std::vector<Pose>& Poses();

  explicit PerformerCalibration(QWidget* parent = nullptr, double ready_s = 1.5, double hold_s = 2.0);

  // How long each pose is announced and held, in seconds of the source's frames.
  void SetTiming(double ready_s, double hold_s) {
    ready_s_ = ready_s;
    hold_s_ = hold_s;
  }
  // Starts (or restarts) the take at the first pose.
  void Start();
  bool running() const { return state_ == State::kReady || state_ == State::kHold; }
  bool finished() const { return state_ == State::kDone; }
  int pose() const { return pose_; }
  // Each processed frame (connected to MainWindow::FrameShown).
  void SetFrame(std::shared_ptr<const facecap::LiveFrame> frame);

  const TakeGoals& take() const { return take_; }
  // Poses held without a single solved frame (the neutral not yet captured, the markers lost):
  // the take lacks them and is refused.
  QStringList MissingPoses() const;
  // Shows the outcome of the fit (MainWindow calls it).
  void ShowResult(const QString& text, bool ok);

 signals:
  void TakeFinished();

 private:
  enum class State { kIdle, kReady, kHold, kDone };
  void Advance(double fps);
  void Refresh(double fps);

  double ready_s_, hold_s_;
  State state_ = State::kIdle;
  int pose_ = 0;
  int frames_in_state_ = 0;
  std::vector<int> solved_per_pose_;
  TakeGoals take_;
  QLabel* prompt_ = nullptr;
  QLabel* countdown_ = nullptr;
  QLabel* result_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QListWidget* list_ = nullptr;
  QPushButton* start_ = nullptr;
};

}  // namespace facecap
