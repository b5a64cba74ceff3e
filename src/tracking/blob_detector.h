// Marker candidates in one camera image (method.md §5.2): colour predicate → binary mask → 3×3
// median → connected components → merge nearby components → area limits → sub-pixel centroid.
//
// The hot loop is written by hand (it pays: one pass over YUYV straight into the mask, the
// median as a 3×3 count, a run-based 8-connected labeller with union-find, statistics per run)
// and can be restricted to regions of interest around predicted markers. An OpenCV formulation
// of the same steps (DetectBlobsOpenCv) is the benchmark baseline and a cross-check in tests.
#pragma once

#include <vector>

#include "capture/frame.h"
#include "tracking/colour_predicate.h"

namespace facecap {

// Half-open pixel rectangle [x0, x1) × [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  PixelRect Clipped(int w, int h) const;
};

struct Blob {
  double x = 0.0, y = 0.0;  // sub-pixel centroid, pixel centres at integer + 0.5
  int area = 0;             // pixels in the (filtered) mask
  double weight = 0.0;      // sum of colour weights used for the centroid
  PixelRect bbox;
};

struct BlobDetectorOptions {
  // 3×3 median of the mask (the paper's). Off by default: it erases a sticker seen edge-on, whose
  // blue core is a line a pixel or two thick — a cheek raised in a smile under a head turn was
  // lost for a second (seed 2) — while the area limit already removes isolated noise pixels and
  // the weighted centroid does not need a smooth mask. Measured on five synthetic sessions
  // (noise 2, head motion): tracked 0.996–1.000 → 1.000 every one; with distractors, a hand and
  // a light change 0.979 → 0.989, every marker-frame the hand does not hide.
  bool median = false;
  int min_area = 4;  // pixels
  int max_area = 2500;
  double merge_distance = 4.0;  // px between centroids: pieces of one sticker are merged
  // Centroid weighted by the predicate's soft weight over the component's box grown by 1 px
  // (sub-pixel on anti-aliased edges); false uses the binary mask alone.
  bool weighted_centroid = true;
  void Validate() const;
};

// How an image's chroma was sampled, which decides where the weighted centroid takes each
// pixel's sticker coverage from (blob_detector.cpp, Centroid).
enum class ChromaSampling {
  // 4:2:2, as a camera sends YUYV: the chroma is shared by each horizontal pixel pair and is
  // otherwise sharp. Coverage per pair from its chroma, the split between the two from luma.
  kHalfHorizontal,
  // 4:2:0 and coarsely quantised, as in every frame decoded from JPEG or a video: the chroma of
  // a 6-px sticker is a blur of half the resolution both ways whose shape follows the 8×8
  // blocks. Coverage per pixel from luma, inside the chroma's footprint.
  kHalfBoth,
};

class BlobDetector {
 public:
  // `predicate` is not owned and must outlive the detector.
  explicit BlobDetector(const ColourPredicate* predicate, const BlobDetectorOptions& options = {});

  // Whole image, or only inside `rois` (clipped; overlapping ROIs are searched once each and
  // duplicate blobs dropped). YUYV and UYVY are read natively; BGR and grey are converted.
  std::vector<Blob> Detect(const Image& image, const std::vector<PixelRect>& rois = {},
                           ChromaSampling sampling = ChromaSampling::kHalfHorizontal) const;

  const BlobDetectorOptions& options() const { return options_; }

 private:
  void DetectInRect(const Image& image, const PixelRect& rect, ChromaSampling sampling, std::vector<Blob>* out) const;
  // DetectInRect's steps: the predicate into raw_ (with each row's set span); the 3×3 median into
  // mask_ (or raw_ itself without it; the spans to visit in span_lo_/span_hi_), returned; the
  // mask's runs joined into 8-connected components (runs_, parent_).
  void ThresholdIntoMask(const Image& image, const PixelRect& rect) const;
  const std::vector<std::uint8_t>* FilterMask(int w, int h) const;
  void LabelRuns(const std::vector<std::uint8_t>* mask, int w, int h) const;

  const ColourPredicate* predicate_;
  BlobDetectorOptions options_;
  mutable std::vector<std::uint8_t> raw_, mask_;  // all zero between calls
  mutable ColourPredicate::ChromaBox chroma_box_;
  mutable std::vector<int> parent_;
  mutable std::vector<int> row_lo_, row_hi_, span_lo_, span_hi_;  // set spans per row
  struct Run {
    int x0, x1, y, label;
  };
  mutable std::vector<Run> runs_;
};

// The median U and V over a region of a YUYV/UYVY/BGR image (the background of a search region:
// a sticker covers a small part of it). False for an empty region.
bool MedianChroma(const Image& image, const PixelRect& rect, std::uint8_t* u, std::uint8_t* v);

// A camera image as the tracker reads it (MarkerTracker::Track): a BGR image of even width,
// decoded from JPEG or a video, is converted to the YUYV a camera sends (into `scratch`, which is
// returned) and its stickers are to be placed with `decoded` (its chroma taken to be 4:2:0 by
// default); any other image is returned as it is, with its own sampling. `sampling` says which.
const Image& AsTracked(const Image& image, Image* scratch, ChromaSampling decoded, ChromaSampling* sampling);

// The blobs of one camera image as the tracker finds them (AsTracked). Offline passes over whole
// takes (calibration from the stickers, the offset between two videos) use it so that they see
// the centroids the tracker sees.
std::vector<Blob> DetectAsTracked(const BlobDetector& detector, const Image& image, Image* scratch,
                                  ChromaSampling decoded = ChromaSampling::kHalfBoth);

// Same steps with OpenCV (cvtColor, per-pixel predicate via LUT/inRange, medianBlur,
// connectedComponentsWithStats): the baseline for benchmarks.
std::vector<Blob> DetectBlobsOpenCv(const Image& image, const ColourPredicate& predicate,
                                    const BlobDetectorOptions& options = {});

}  // namespace facecap
