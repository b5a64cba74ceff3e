// `facecap-cli demo`, the built-in default job where there is no display: a synthetic performer
// plays the six expressions, facecap tracks and solves the recording, and the demo writes what a
// user would look at in the GUI — per expression apex the camera image beside the solved face
// and the true face, and the solved face's distance to every preset over the take — as PNGs.
// The pictures are drawn with OpenCV's drawing functions: the CLI has no Qt, and OpenCV's plot
// module draws one curve per image without axes or a legend, so the chart is drawn here.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_commands.h"
#include "gltf/gltf_export.h"
#include "muscle/face_io.h"
#include "muscle/presets.h"
#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "util/csv.h"
#include "util/error.h"

namespace facecap::cli {
namespace {

namespace fs = std::filesystem;

const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kPaper(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Mat ToMat(const Image& bgr) {
  return cv::Mat(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()),
                 static_cast<size_t>(bgr.stride))
      .clone();
}

// As WritePng (synth/synth_session.h) does for an Image; the pictures here are OpenCV matrices.
void WritePicture(const cv::Mat& image, const fs::path& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception& e) {
    throw InputError(path.string() + ": cannot write PNG (" + e.what() + ")");
  }
  if (!ok) throw InputError(path.string() + ": cannot write PNG (is the folder writable, the disk full?)");
}

// The face in the left view: the stickers' bounding box, widened to take in the forehead, the
// ears' side of the cheeks and the chin, at a 3:4 aspect, inside the image.
cv::Rect FaceBox(const FrameTruth& truth, cv::Size image) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const MarkerTruth& m : truth.markers) {
    const Eigen::Vector2d& uv = m.views[0].uv;
    x0 = std::min(x0, uv.x()), x1 = std::max(x1, uv.x());
    y0 = std::min(y0, uv.y()), y1 = std::max(y1, uv.y());
  }
  if (!(x1 > x0 && y1 > y0)) return cv::Rect(0, 0, image.width, image.height);
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1) - 0.1 * (y1 - y0);
  const double h = std::max(1.6 * (y1 - y0), 1.6 * (x1 - x0) * 4.0 / 3.0), w = h * 3.0 / 4.0;
  cv::Rect box(static_cast<int>(std::lround(cx - w / 2)), static_cast<int>(std::lround(cy - h / 2)),
               static_cast<int>(std::lround(w)), static_cast<int>(std::lround(h)));
  return box & cv::Rect(0, 0, image.width, image.height);
}

constexpr int kPanelHeight = 400, kLabelHeight = 30, kGap = 6;

// The crop, scaled to kPanelHeight, under a label.
cv::Mat Panel(const cv::Mat& image, const cv::Rect& box, const std::string& label) {
  cv::Mat scaled;
  const double s = static_cast<double>(kPanelHeight) / box.height;
  cv::resize(image(box), scaled, cv::Size(static_cast<int>(std::lround(box.width * s)), kPanelHeight), 0, 0,
             cv::INTER_AREA);
  cv::Mat panel(kPanelHeight + kLabelHeight, scaled.cols, CV_8UC3, kPaper);
  scaled.copyTo(panel(cv::Rect(0, kLabelHeight, scaled.cols, kPanelHeight)));
  cv::putText(panel, label, cv::Point(8, 21), kFont, 0.6, kInk, 1, cv::LINE_AA);
  return panel;
}

// Side by side with a gap, under a title line.
cv::Mat Row(const std::vector<cv::Mat>& panels, const std::string& title) {
  int width = kGap * static_cast<int>(panels.size() - 1);
  for (const cv::Mat& p : panels) width += p.cols;
  cv::Mat row(panels[0].rows + kLabelHeight, width, CV_8UC3, kPaper);
  int x = 0;
  for (const cv::Mat& p : panels) {
    p.copyTo(row(cv::Rect(x, kLabelHeight, p.cols, p.rows)));
    x += p.cols + kGap;
  }
  cv::putText(row, title, cv::Point(8, 21), kFont, 0.55, kInk, 1, cv::LINE_AA);
  return row;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// One expression of the performance: its name, its apex time (the middle of the held apex) and
// the stretch from leaving the neutral to coming back.
struct PerformedExpression {
  std::string name;
  double apex_s = 0.0, begin_s = 0.0, end_s = 0.0;
};

// The performance's keys matched to the presets: a run of keys equal to one preset other than
// neutral is that expression's apex; it spans from the neutral key before to the one after.
std::vector<PerformedExpression> PerformedExpressions(const Script& performance, const ExpressionPresets& presets,
                                                      const FaceModel& face) {
  const std::vector<int> map = MapScriptDofs(performance, face.DofNames());
  std::vector<int> key_preset;
  for (const Eigen::VectorXd& key : performance.values) {
    Eigen::VectorXd dofs = face.NeutralDofs();
    for (size_t i = 0; i < map.size(); ++i) dofs[map[i]] = key[static_cast<Eigen::Index>(i)];
    int match = -1;
    for (size_t p = 0; p < presets.names.size(); ++p) {
      if ((presets.dofs[p] - dofs).cwiseAbs().maxCoeff() < 1e-9) match = static_cast<int>(p);
    }
    key_preset.push_back(match);
  }
  const int neutral = presets.Index("neutral");
  std::vector<PerformedExpression> out;
  for (size_t k = 0; k < key_preset.size(); ++k) {
    const int p = key_preset[k];
    if (p < 0 || p == neutral || (k > 0 && key_preset[k - 1] == p)) continue;
    size_t last = k;
    while (last + 1 < key_preset.size() && key_preset[last + 1] == p) ++last;
    PerformedExpression e;
    e.name = presets.names[static_cast<size_t>(p)];
    e.apex_s = 0.5 * (performance.times[k] + performance.times[last]);
    e.begin_s = performance.times[k > 0 ? k - 1 : k];
    e.end_s = performance.times[std::min(last + 1, performance.times.size() - 1)];
    out.push_back(e);
  }
  return out;
}

cv::Scalar PresetColour(size_t i) {  // BGR, a qualitative palette
  static const std::array<cv::Scalar, 8> kColours = {
      cv::Scalar(128, 128, 128), cv::Scalar(14, 127, 255), cv::Scalar(180, 119, 31), cv::Scalar(44, 160, 44),
      cv::Scalar(189, 103, 148), cv::Scalar(75, 86, 140),  cv::Scalar(40, 39, 214),  cv::Scalar(194, 119, 227)};
  return kColours[i % kColours.size()];
}

double NiceStep(double range, int ticks) {
  const double raw = range / ticks, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

// The solved face's distance to each preset over the take (expression.csv), one line per preset,
// with the performed expression shaded below the axis.
void WriteExpressionPlot(const CsvTable& table, const std::vector<PerformedExpression>& performed,
                         const fs::path& path) {
  const int time_col = table.RequireColumn("time_s");
  std::vector<std::string> names;
  std::vector<int> cols;
  for (size_t c = 0; c < table.columns.size(); ++c) {
    if (table.columns[c].rfind("d_", 0) == 0) {
      names.push_back(table.columns[c].substr(2));
      cols.push_back(static_cast<int>(c));
    }
  }
  if (names.empty() || table.rows.size() < 2) {
    throw InputError(table.source + ": no preset distances to plot (expected d_<preset> columns and rows)");
  }
  const double t0 = table.Number(0, time_col), t1 = table.Number(table.rows.size() - 1, time_col);
  double d_max = 0.0;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    for (int c : cols) d_max = std::max(d_max, table.Number(r, c));
  }
  const double y_step = NiceStep(std::max(d_max, 0.1), 5), y_max = std::max(y_step, y_step * std::ceil(d_max / y_step));
  const double x_step = NiceStep(std::max(t1 - t0, 0.1), 10);

  const int W = 1100, H = 520, left = 70, right = 150, top = 45, plot_h = 400;
  const int plot_w = W - left - right, band_y = top + plot_h + 8, band_h = 14;
  cv::Mat img(H, W, CV_8UC3, kPaper);
  auto X = [&](double t) { return left + static_cast<int>(std::lround((t - t0) / (t1 - t0) * plot_w)); };
  auto Y = [&](double d) { return top + plot_h - static_cast<int>(std::lround(d / y_max * plot_h)); };
  for (double t = std::ceil(t0 / x_step) * x_step; t <= t1 + 1e-9; t += x_step) {
    cv::line(img, {X(t), top}, {X(t), top + plot_h}, kGrid, 1);
    cv::putText(img, Fixed(t, x_step < 1 ? 1 : 0), {X(t) - 8, band_y + band_h + 20}, kFont, 0.45, kInk, 1, cv::LINE_AA);
  }
  for (double d = 0.0; d <= y_max + 1e-9; d += y_step) {
    cv::line(img, {left, Y(d)}, {left + plot_w, Y(d)}, kGrid, 1);
    cv::putText(img, Fixed(d, y_step < 1 ? 1 : 0), {left - 40, Y(d) + 5}, kFont, 0.45, kInk, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + plot_w, top + plot_h}, kInk, 1);
  for (size_t i = 0; i < names.size(); ++i) {
    std::vector<cv::Point> line;
    for (size_t r = 0; r < table.rows.size(); ++r) {
      line.emplace_back(X(table.Number(r, time_col)), Y(table.Number(r, cols[i])));
    }
    cv::polylines(img, line, false, PresetColour(i), 2, cv::LINE_AA);
    const int ly = top + 10 + 22 * static_cast<int>(i);
    cv::line(img, {left + plot_w + 15, ly}, {left + plot_w + 40, ly}, PresetColour(i), 3, cv::LINE_AA);
    cv::putText(img, names[i], {left + plot_w + 47, ly + 5}, kFont, 0.5, kInk, 1, cv::LINE_AA);
  }
  // What the performer did: each expression's stretch in its preset's colour under the axis.
  for (const PerformedExpression& e : performed) {
    const auto it = std::find(names.begin(), names.end(), e.name);
    if (it == names.end()) continue;
    const cv::Scalar colour = PresetColour(static_cast<size_t>(it - names.begin()));
    cv::rectangle(
        img,
        cv::Rect(X(std::max(e.begin_s, t0)), band_y, X(std::min(e.end_s, t1)) - X(std::max(e.begin_s, t0)), band_h),
        colour, cv::FILLED);
  }
  cv::putText(img, "performed:", {left - 66, band_y + 11}, kFont, 0.35, kInk, 1, cv::LINE_AA);
  cv::putText(img, "Distance of the solved face to each expression preset (lower is nearer)", {left, 28}, kFont, 0.6,
              kInk, 1, cv::LINE_AA);
  cv::putText(img, "time (s)", {left + plot_w / 2 - 30, band_y + band_h + 42}, kFont, 0.5, kInk, 1, cv::LINE_AA);
  cv::Mat label(22, plot_h, CV_8UC3, kPaper);
  cv::putText(label, "RMS marker distance (mm)", {plot_h / 2 - 110, 16}, kFont, 0.5, kInk, 1, cv::LINE_AA);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  label.copyTo(img(cv::Rect(2, top, label.cols, label.rows)));
  WritePicture(img, path);
}

// The row of expression.csv at `frame`, or −1.
int RowOfFrame(const CsvTable& table, std::int64_t frame) {
  const int c = table.RequireColumn("frame");
  for (size_t r = 0; r < table.rows.size(); ++r) {
    if (std::llround(table.Number(r, c)) == frame) return static_cast<int>(r);
  }
  return -1;
}

}  // namespace

void AddDemoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "demo",
      "The built-in default job: a synthetic performer plays all six expressions on the default "
      "head; the recording is tracked and solved, and per expression apex a picture of the camera "
      "image, the solved face and the true face is written, with a plot of the expression distances");
  struct Args {
    std::string out = "facecap-demo", face = "default";
    double noise = 2.0;
    std::uint64_t seed = 1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--face", a->face, kFaceHelp)->capture_default_str();
  cmd->add_option("--noise", a->noise, "Sensor noise, grey levels")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Random seed")->capture_default_str();
  cmd->callback([a]() {
    const LoadedFace loaded = LoadFace(a->face);
    const fs::path dir = a->out;
    SynthOptions o;
    o.noise_sigma = a->noise;
    o.seed = a->seed;
    const Script performance = PerformanceByName(loaded, "all");
    SyntheticPerformer performer(&loaded.face, performance, o);
    SynthSessionOptions so;
    so.face_spec = a->face;
    so.performance_name = "all";
    std::cout << "1/3 synthetic performer: " << WriteSynthSession(performer, so, dir / "session").Report() << "\n";
    ProcessOptions po;
    po.face = a->face;
    const ProcessSummary s = ProcessSession(dir / "session", dir / "results", po);
    std::cout << "2/3 processed: " << s.ToJson().dump() << "\n";

    // The pictures. The solved and the true face are drawn by the synthetic performer's renderer
    // without stickers or noise, both at the true head pose, so that they differ by the
    // expression alone.
    SynthOptions clean = o;
    clean.noise_sigma = 0.0;
    clean.render.draw_stickers = false;
    SyntheticPerformer face_renderer(&loaded.face, performance, clean);
    const Performance solved = LoadDofsCsv(dir / "results" / "dofs.csv", loaded.face);
    const CsvTable expression = ReadCsvTable(dir / "results" / "expression.csv");
    const std::vector<PerformedExpression> performed = PerformedExpressions(performance, loaded.presets, loaded.face);
    SynthFrame camera, face;
    std::vector<std::string> written, unsolved;
    for (const PerformedExpression& e : performed) {
      const auto f = static_cast<std::int64_t>(std::lround(e.apex_s * o.fps));
      const double t = static_cast<double>(f) / o.fps;
      const auto it = std::lower_bound(solved.times.begin(), solved.times.end(), t - 0.25 / o.fps);
      if (it == solved.times.end() || std::abs(*it - t) > 0.25 / o.fps) {
        unsolved.push_back(e.name);
        continue;
      }
      const Eigen::VectorXd& dofs = solved.dofs[static_cast<size_t>(it - solved.times.begin())];
      performer.Render(f, &camera);
      const cv::Mat camera_image = ToMat(camera.bgr[0]);
      const cv::Rect box = FaceBox(camera.truth, camera_image.size());
      std::vector<cv::Mat> panels = {Panel(camera_image, box, "left camera")};
      face_renderer.RenderPose(f, dofs, camera.truth.world_from_head, &face);
      panels.push_back(Panel(ToMat(face.bgr[0]), box, "solved face"));
      face_renderer.RenderPose(f, camera.truth.dofs, camera.truth.world_from_head, &face);
      panels.push_back(Panel(ToMat(face.bgr[0]), box, "true face"));
      std::string title = e.name + " apex, t = " + Fixed(t, 2) + " s";
      const int row = RowOfFrame(expression, f);
      if (row >= 0) {
        const int nearest = expression.RequireColumn("nearest"), margin = expression.RequireColumn("margin");
        title += ": nearest preset " + expression.rows[static_cast<size_t>(row)][static_cast<size_t>(nearest)] +
                 " (by " + Fixed(expression.Number(static_cast<size_t>(row), margin), 2) + " mm)";
      }
      const fs::path path = dir / ("apex_" + e.name + ".png");
      WritePicture(Row(panels, title), path);
      written.push_back(path.string());
    }
    const fs::path plot = dir / "expression_distance.png";
    WriteExpressionPlot(expression, performed, plot);
    std::cout << "3/3 wrote " << written.size() << " apex pictures (left camera | solved face | true face):\n";
    for (const std::string& p : written) std::cout << "  " << p << "\n";
    if (!unsolved.empty()) {
      std::cout << "  (no solved frame at the apex of";
      for (const std::string& n : unsolved) std::cout << " " << n;
      std::cout << ": see summary.json)\n";
    }
    std::cout << "  the expression distances over the take: " << plot.string() << "\n"
              << "  the solved muscle script, curves and summary: " << (dir / "results").string() << "\n";
  });
}

}  // namespace facecap::cli
