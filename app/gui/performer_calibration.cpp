#include "performer_calibration.h"

#include <QFont>
#include <QHBoxLayout>
#include <QVBoxLayout>
#include <cmath>

namespace facecap {

const std::vector<PerformerCalibration::Pose>& PerformerCalibration::Poses() {
  static const std::vector<Pose> poses = {
      {"neutral", QObject::tr("Relax: a neutral face, eyes open, lips together")},
      {"happiness", QObject::tr("Happiness: a broad smile")},
      {"sadness", QObject::tr("Sadness: inner brows up, mouth corners down")},
      {"surprise", QObject::tr("Surprise: brows high, jaw dropped")},
      {"fear", QObject::tr("Fear: brows up and together, lips stretched")},
      {"disgust", QObject::tr("Disgust: nose wrinkled, upper lip raised")},
      {"anger", QObject::tr("Anger: brows down and together, lips pressed")},
      {"jaw open", QObject::tr("Open the jaw as wide as is comfortable")},
      {"brows up", QObject::tr("Raise both brows as high as they go")},
      {"smile", QObject::tr("Smile with closed lips, as wide as you can")},
      {"pucker", QObject::tr("Pucker: lips pushed forward, as for a kiss")},
      {"sneer", QObject::tr("Sneer: raise the upper lip on both sides")},
  };
  return poses;
}

PerformerCalibration::PerformerCalibration(QWidget* parent, double ready_s, double hold_s)
    : QDialog(parent), ready_s_(ready_s), hold_s_(hold_s) {
  setWindowTitle(tr("Calibrate performer"));
  auto* layout = new QVBoxLayout(this);
  auto* intro =
      new QLabel(tr("A short range-of-motion take: hold each pose while its time runs out. "
                    "facecap then fits how this performer's face moves (gains and skin motion the "
                    "face model lacks) and solves with it from then on."));
  intro->setWordWrap(true);
  layout->addWidget(intro);
  prompt_ = new QLabel(tr("Capture the neutral face first, then press Start."));
  QFont big = prompt_->font();
  big.setPointSizeF(big.pointSizeF() * 1.6);
  big.setBold(true);
  prompt_->setFont(big);
  prompt_->setWordWrap(true);
  prompt_->setMinimumHeight(70);
  layout->addWidget(prompt_);
  countdown_ = new QLabel;
  QFont mid = countdown_->font();
  mid.setPointSizeF(mid.pointSizeF() * 1.3);
  countdown_->setFont(mid);
  layout->addWidget(countdown_);
  progress_ = new QProgressBar;
  progress_->setRange(0, static_cast<int>(Poses().size()));
  progress_->setFormat(tr("%v of %m poses"));
  layout->addWidget(progress_);
  list_ = new QListWidget;
  for (const Pose& p : Poses()) list_->addItem("   " + p.name);
  list_->setMinimumHeight(200);
  layout->addWidget(list_);
  result_ = new QLabel;
  result_->setObjectName("performer_result");
  result_->setWordWrap(true);
  layout->addWidget(result_);
  auto* buttons = new QHBoxLayout;
  start_ = new QPushButton(tr("&Start"));
  auto* close = new QPushButton(tr("&Close"));
  buttons->addStretch();
  buttons->addWidget(start_);
  buttons->addWidget(close);
  layout->addLayout(buttons);
  connect(start_, &QPushButton::clicked, this, &PerformerCalibration::Start);
  connect(close, &QPushButton::clicked, this, &QDialog::close);
  resize(520, 470);
}

void PerformerCalibration::Start() {
  state_ = State::kReady;
  pose_ = 0;
  frames_in_state_ = 0;
  take_ = TakeGoals{};
  solved_per_pose_.assign(Poses().size(), 0);
  for (int i = 0; i < list_->count(); ++i) list_->item(i)->setText("   " + Poses()[static_cast<std::size_t>(i)].name);
  result_->clear();
  result_->setStyleSheet(QString());
  start_->setText(tr("&Restart"));
  Refresh(30.0);
}

void PerformerCalibration::SetFrame(std::shared_ptr<const facecap::LiveFrame> frame) {
  if (!frame || !running()) return;
  const FrameRecord& r = frame->record;
  // Every solved frame of the take counts, the moves between poses too: the fit wants the
  // range of motion, not only the apexes.
  if (r.goals.cols() > 0) {
    take_.goals.push_back(r.goals);
    take_.valid.push_back(r.Found());
    if (state_ == State::kHold) ++solved_per_pose_[static_cast<std::size_t>(pose_)];
  }
  Advance(frame->fps > 0.0 ? frame->fps : 30.0);
}

void PerformerCalibration::Advance(double fps) {
  ++frames_in_state_;
  const int ready = std::max(1, static_cast<int>(std::lround(ready_s_ * fps)));
  const int hold = std::max(1, static_cast<int>(std::lround(hold_s_ * fps)));
  if (state_ == State::kReady && frames_in_state_ >= ready) {
    state_ = State::kHold;
    frames_in_state_ = 0;
  } else if (state_ == State::kHold && frames_in_state_ >= hold) {
    list_->item(pose_)->setText(QString::fromUtf8("✓ ") + Poses()[static_cast<std::size_t>(pose_)].name);
    frames_in_state_ = 0;
    if (++pose_ >= static_cast<int>(Poses().size())) {
      state_ = State::kDone;
      pose_ = static_cast<int>(Poses().size()) - 1;
      Refresh(fps);
      emit TakeFinished();
      return;
    }
    state_ = State::kReady;
  }
  Refresh(fps);
}

void PerformerCalibration::Refresh(double fps) {
  const int done = state_ == State::kDone ? static_cast<int>(Poses().size()) : pose_;
  progress_->setValue(done);
  if (state_ == State::kDone) {
    prompt_->setText(tr("Done: fitting the performer…"));
    countdown_->clear();
    return;
  }
  if (state_ == State::kIdle) return;
  const Pose& p = Poses()[static_cast<std::size_t>(pose_)];
  prompt_->setText(p.prompt);
  list_->setCurrentRow(pose_);
  const double total = state_ == State::kReady ? ready_s_ : hold_s_;
  const double left = std::max(0.0, total - frames_in_state_ / fps);
  countdown_->setText(state_ == State::kReady ? tr("Get ready: %1 s").arg(left, 0, 'f', 1)
                                              : tr("Hold it: %1 s").arg(left, 0, 'f', 1));
}

QStringList PerformerCalibration::MissingPoses() const {
  QStringList out;
  for (std::size_t i = 0; i < solved_per_pose_.size(); ++i) {
    if (solved_per_pose_[i] == 0) out << Poses()[i].name;
  }
  return out;
}

void PerformerCalibration::ShowResult(const QString& text, bool ok) {
  result_->setText(text);
  result_->setStyleSheet(ok ? QString() : QStringLiteral("color: #b00020"));
  prompt_->setText(ok ? tr("Calibrated") : tr("Not calibrated"));
}

}  // namespace facecap
