// The synthetic sources as paced, seekable live sources (capture/indexed_source.h): the
// synthetic performer (for the GUI's demo and tests) and a chessboard for the calibration
// wizard. Each frame is stamped when rendering finished, the analogue of a driver's
// end-of-frame timestamp.
#pragma once

#include <cstdint>
#include <memory>

#include "capture/indexed_source.h"
#include "capture/stereo_source.h"
#include "synth/performer.h"

namespace facecap {

struct SynthSourceOptions {
  IndexedStereoSource::Options pacing;  // fps is taken from the performer's options
  std::int64_t frames = -1;             // < 0: the performance's natural length
};

// The synthetic performer as a live source. Takes ownership of the performer.
std::unique_ptr<IndexedStereoSource> MakeSynthStereoSource(std::unique_ptr<SyntheticPerformer> performer,
                                                           const SynthSourceOptions& options = {});

}  // namespace facecap

namespace facecap {

// A printed chessboard (`columns` × `rows` inner corners, `square_mm` squares, a white margin of
// one square) held in `poses` different positions in front of the virtual rig, one pose a frame,
// rendered into both cameras (OpenCV warpPerspective of the board through each camera's plane
// homography), grey background: a calibration target for the calibration wizard and its tests.
// Poses are deterministic: 650–950 mm away, ±120 mm off centre, tilted up to ±25°.
struct ChessboardSourceOptions {
  StereoRigOptions rig;
  int columns = 9;
  int rows = 6;
  double square_mm = 25.0;
  int poses = 12;
  IndexedStereoSource::Options pacing;  // fps: poses a second
  void Check() const;                   // throws InputError naming the field
};

std::unique_ptr<IndexedStereoSource> MakeChessboardSource(const ChessboardSourceOptions& options);

}  // namespace facecap
