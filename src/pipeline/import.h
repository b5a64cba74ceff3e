// Driving the face from external 3-D marker trajectories (`facecap-cli import`, and the GUI):
// a C3D / TRC / CSV file from another motion-capture system, a marker map saying which external
// marker plays which facecap marker (docs/formats.md "Marker map"), then the pipeline's stages
// after triangulation (Pipeline::ProcessMarkers): head frame → filter → RBF → IK → DOFs →
// expression, written as the camera pipeline writes them (pipeline/performance_writer.h).
//
// The neutral reference comes from the first still `neutral_seconds` of the file (as the camera
// pipeline captures it) or from a given frame range; every frame is then solved against it. A
// sample missing from the file keeps the marker's last position, is flagged lost in markers.csv
// and is left out of the IK; the head frame is fitted to the anchors present.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "interchange/marker_trajectories.h"
#include "pipeline/pipeline.h"
#include "util/json_util.h"

namespace facecap {

// MAP.json: {"format": "facecap.marker_map", "version": 1,
//            "markers": {"forehead": "EXT_NAME", ...}}  (facecap marker → external marker)
struct MarkerMap {
  std::vector<std::pair<std::string, std::string>> facecap_to_external;  // in the file's order
  static MarkerMap FromJson(const std::string& text, const std::string& source);
  static MarkerMap Load(const std::filesystem::path& path);
  std::string ToJson() const;
};

struct ImportOptions {
  std::string face = "default";
  int neutral_first = -1;  // frame range (0-based, inclusive) of a neutral face; −1: the first
  int neutral_last = -1;   // still `pipeline.neutral_seconds` of the file
  PipelineOptions pipeline;
  // The performer (ik/performer.h): a file made by `calibrate-performer`, or else, with
  // `calibrate`, fitted from this take itself (written to OUT/performer.json).
  std::filesystem::path performer_file;
  bool calibrate = true;
  PerformerFitOptions performer_fit;
};

struct ImportSummary {
  int frames = 0;        // frames solved (every frame of the file)
  int markers_used = 0;  // facecap markers driven by the file
  double rate_hz = 0.0;
  int neutral_first = 0, neutral_last = 0;  // frames the neutral came from
  double ik_residual_mm_median = 0.0;
  double ik_residual_mm_p95 = 0.0;
  long gaps_filled = 0;     // marker samples missing from the file, held at their last position
  int head_frame_lost = 0;  // frames with fewer than 3 anchors: DOFs held
  // Where the performer model came from: "fitted from the take", the file, or "none".
  std::string performer = "none";
  PerformerModel performer_model;  // empty for "none"
  PinnedReport pinned;             // frames with a DOF on a bound other than its rest value
  // Per driven marker (the face's order): the median and 95th percentile over the solved frames
  // of its distance (mm) from where the solved face puts it: a sticker the face cannot follow
  // (misplaced, or moving in a way no DOF makes) stands out here.
  struct MarkerResidual {
    std::string marker;
    double median_mm = 0.0, p95_mm = 0.0;
  };
  std::vector<MarkerResidual> marker_residuals;
  Json ToJson() const;
};

// Solves `trajectories` and writes markers.csv, dofs.csv, script.fcs, expression.csv,
// template.json, rbf.json, summary.json and (when fitted here) performer.json into `out_dir`. Throws InputError for a
// map that names markers the face or the file lacks, fewer than 3 anchors mapped, a marker the file never measures, a
// neutral range outside the file, or a range (or a file) with no still neutral face.
ImportSummary ImportTrajectories(const MarkerTrajectories& trajectories, const std::string& source,
                                 const MarkerMap& map, const std::filesystem::path& out_dir,
                                 const ImportOptions& options);

// Fits the performer model of `trajectories` (its neutral found as ImportTrajectories finds it)
// without writing a performance: `facecap-cli calibrate-performer`.
PerformerModel CalibratePerformer(const MarkerTrajectories& trajectories, const std::string& source,
                                  const MarkerMap& map, const ImportOptions& options, ImportSummary* summary = nullptr);

// The tracked markers of a processed session: DIR/markers.csv of a `process` (or `import`)
// output folder, or of a session folder processed into itself. Lost samples are gaps.
MarkerTrajectories LoadProcessedMarkers(const std::filesystem::path& dir);

}  // namespace facecap
