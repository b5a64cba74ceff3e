#include "interchange/c3d.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

constexpr std::size_t kBlock = 512;
constexpr int kIntel = 84;
constexpr int kPointKey = 0x50;

constexpr int kDec = 85;
constexpr int kMips = 86;

// Decoding of the three processor types' numbers (C3D "processor type", parameter header byte 4):
// Intel: little-endian integers, IEEE floats; DEC: little-endian integers, VAX F floats; MIPS
// (SGI): big-endian integers and IEEE floats.
std::uint16_t DecodeU16(const std::uint8_t* b, int processor) {
  return processor == kMips ? static_cast<std::uint16_t>((b[0] << 8) | b[1])
                            : static_cast<std::uint16_t>(b[0] | (b[1] << 8));
}

float DecodeF32(const std::uint8_t* b, int processor) {
  if (processor == kDec) {
    // VAX F: two little-endian 16-bit words, the high one first; sign, 8-bit exponent (bias
    // 128), 23-bit fraction of a mantissa 0.1f in [0.5, 1). Exponent 0 is zero.
    const int sign = b[1] >> 7;
    const int exponent = ((b[1] & 0x7f) << 1) | (b[0] >> 7);
    const std::uint32_t fraction = (static_cast<std::uint32_t>(b[0] & 0x7f) << 16) | (b[3] << 8) | b[2];
    if (exponent == 0) return 0.0f;
    const double v = std::ldexp(1.0 + fraction / 8388608.0, exponent - 129);
    return static_cast<float>(sign ? -v : v);
  }
  std::uint32_t u = 0;
  if (processor == kMips) {
    for (int k = 0; k < 4; ++k) u = (u << 8) | b[k];
  } else {
    for (int k = 3; k >= 0; --k) u = (u << 8) | b[k];
  }
  return std::bit_cast<float>(u);
}

// Reads with bounds checks (every offset comes from the file), in the file's processor format
// once the parameter header has told it (the header words are read after that).
class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : b_(bytes), source_(source) {}
  void SetProcessor(int processor) { processor_ = processor; }
  std::size_t size() const { return b_.size(); }
  void Need(std::size_t at, std::size_t n, const std::string& what) const {
    if (at > b_.size() || n > b_.size() - at) {
      throw InputError(source_ + ": truncated: " + what + " at byte " + std::to_string(at) + " needs " +
                       std::to_string(n) + " bytes but the file has " + std::to_string(b_.size()));
    }
  }
  std::uint8_t U8(std::size_t at) const {
    Need(at, 1, "a byte");
    return static_cast<std::uint8_t>(b_[at]);
  }
  std::uint16_t U16(std::size_t at) const {
    Need(at, 2, "a 16-bit word");
    return DecodeU16(Ptr(at), processor_);
  }
  std::int16_t I16(std::size_t at) const { return static_cast<std::int16_t>(U16(at)); }
  float F32(std::size_t at) const {
    Need(at, 4, "a float");
    return DecodeF32(Ptr(at), processor_);
  }
  std::string Str(std::size_t at, std::size_t n) const {
    Need(at, n, "a string");
    return b_.substr(at, n);
  }
  [[noreturn]] void Bad(const std::string& what) const { throw InputError(source_ + ": bad C3D file: " + what); }

 private:
  const std::uint8_t* Ptr(std::size_t at) const { return reinterpret_cast<const std::uint8_t*>(b_.data()) + at; }
  const std::string& b_;
  const std::string& source_;
  int processor_ = kIntel;
};

std::string Trim(std::string s) {
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\0' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) {
    s.pop_back();
  }
  std::size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

double UnpackNumber(const std::vector<std::uint8_t>& d, int type, std::size_t i, int processor) {
  switch (type) {
    case 1:
      return static_cast<double>(d[i]);
    case 2:
      return static_cast<double>(static_cast<std::int16_t>(DecodeU16(&d[2 * i], processor)));
    case 4:
      return static_cast<double>(DecodeF32(&d[4 * i], processor));
    default:
      return 0.0;
  }
}

// Parses the parameter section starting at `start`; throws on anything that does not fit.
void ParseParameters(Reader& r, std::size_t start, C3dInfo* info) {
  r.Need(start, 4, "the parameter section header");
  const int blocks = r.U8(start + 2);
  const int processor = r.U8(start + 3);
  if (processor != kIntel && processor != kDec && processor != kMips) {
    r.Bad("the parameter section's processor byte is " + std::to_string(processor) +
          " (expected 84 Intel, 85 DEC or 86 MIPS): is the header's parameter pointer right?");
  }
  info->processor = processor;
  r.SetProcessor(processor);
  const std::size_t end = blocks > 0 ? std::min(r.size(), start + static_cast<std::size_t>(blocks) * kBlock) : r.size();
  std::map<int, std::string> groups;
  struct Pending {
    int group;
    std::string name;
    C3dParameter p;
  };
  std::vector<Pending> pending;
  std::size_t pos = start + 4;
  while (pos + 2 <= end) {
    const int name_len = static_cast<std::int8_t>(r.U8(pos));
    const int id = static_cast<std::int8_t>(r.U8(pos + 1));
    if (name_len == 0 || id == 0) break;  // zero padding after the last item
    const std::size_t n = static_cast<std::size_t>(std::abs(name_len));
    const std::size_t ptr_at = pos + 2 + n;
    if (ptr_at + 2 > end)
      r.Bad("the parameter item at byte " + std::to_string(pos) + " runs past the parameter section");
    const std::string name = Upper(Trim(r.Str(pos + 2, n)));
    const std::uint16_t offset = r.U16(ptr_at);
    const std::size_t next = offset == 0 ? end : ptr_at + offset;
    if (offset != 0 && (offset < 2 || next > end)) {
      r.Bad("parameter item '" + name + "' at byte " + std::to_string(pos) + " points to byte " + std::to_string(next) +
            ", outside the parameter section (bytes " + std::to_string(start) + "–" + std::to_string(end) + ")");
    }
    std::size_t p = ptr_at + 2;
    if (id < 0) {
      if (!groups.count(-id)) groups[-id] = name;
    } else {
      if (p + 2 > next) r.Bad("parameter '" + name + "' is cut short (no type and dimensions)");
      Pending item;
      item.group = id;
      item.name = name;
      item.p.type = static_cast<std::int8_t>(r.U8(p));
      item.p.processor = processor;
      const int ndims = r.U8(p + 1);
      if (item.p.type != -1 && item.p.type != 1 && item.p.type != 2 && item.p.type != 4) {
        r.Bad("parameter '" + name + "' has type " + std::to_string(item.p.type) + " (expected -1, 1, 2 or 4)");
      }
      if (ndims > 7) r.Bad("parameter '" + name + "' has " + std::to_string(ndims) + " dimensions (at most 7)");
      p += 2;
      if (p + static_cast<std::size_t>(ndims) > next) r.Bad("parameter '" + name + "' is cut short (dimensions)");
      std::size_t count = 1;
      const std::size_t room = next - p;
      for (int k = 0; k < ndims; ++k) {
        const int d = r.U8(p + static_cast<std::size_t>(k));
        item.p.dims.push_back(d);
        count *= static_cast<std::size_t>(d);
        if (count > room) count = room + 1;  // saturate: too large either way
      }
      p += static_cast<std::size_t>(ndims);
      const std::size_t bytes = count * static_cast<std::size_t>(std::abs(item.p.type));
      if (bytes > next - p) {
        r.Bad("parameter '" + name + "' declares " + std::to_string(bytes) + " bytes of data but its item has " +
              std::to_string(next - p));
      }
      const std::string raw = r.Str(p, bytes);
      item.p.data.assign(raw.begin(), raw.end());
      p += bytes;
      if (p < next) {
        const std::size_t dl = r.U8(p);
        if (p + 1 + dl <= next) item.p.description = r.Str(p + 1, dl);
      }
      pending.push_back(std::move(item));
    }
    if (offset == 0) break;
    pos = next;
  }
  for (Pending& item : pending) {
    const auto g = groups.find(item.group);
    if (g == groups.end()) continue;  // a parameter of no group: nothing can use it
    info->parameters.emplace(g->second + ":" + item.name, std::move(item.p));
  }
}

const C3dParameter* Find(const C3dInfo& info, const std::string& key) {
  const auto it = info.parameters.find(key);
  return it == info.parameters.end() ? nullptr : &it->second;
}

// A scalar count stored as int16 (read as unsigned: counts above 32767 are common) or float.
bool Count(const C3dInfo& info, const std::string& key, double* value, const Reader& r) {
  const C3dParameter* p = Find(info, key);
  if (!p) return false;
  const std::vector<double> v = p->Numbers();
  if (v.empty() || p->type == -1) r.Bad(key + " is not a number");
  double x = v[0];
  if (p->type == 2 && x < 0) x += 65536.0;
  // A count must be a whole number that fits an int (a float parameter can hold anything; found
  // by fuzz_c3d: 2.5e9 converted to int is undefined behaviour).
  if (!std::isfinite(x) || x < 0 || x > 2147483647.0 || x != std::floor(x)) {
    r.Bad(key + " is " + std::to_string(x) + " (expected a whole count ≥ 0)");
  }
  *value = x;
  return true;
}

}  // namespace

std::vector<double> C3dParameter::Numbers() const {
  std::vector<double> out;
  if (type == -1 || type == 0) return out;
  const std::size_t n = data.size() / static_cast<std::size_t>(std::abs(type));
  for (std::size_t i = 0; i < n; ++i) out.push_back(UnpackNumber(data, type, i, processor));
  return out;
}

std::vector<std::string> C3dParameter::Strings() const {
  std::vector<std::string> out;
  if (type != -1) return out;
  const std::string all(data.begin(), data.end());
  if (dims.size() <= 1) {
    out.push_back(Trim(all));
    return out;
  }
  const std::size_t len = static_cast<std::size_t>(dims[0]);
  if (len == 0) return out;
  for (std::size_t at = 0; at + len <= all.size(); at += len) out.push_back(Trim(all.substr(at, len)));
  return out;
}

namespace {

// Checks the header's key and parameter pointer, then parses the parameter section (which must
// hold POINT parameters).
C3dInfo ReadParameterSection(Reader& r, const std::string& source) {
  if (r.size() < kBlock) {
    throw InputError(source + ": truncated: " + std::to_string(r.size()) +
                     " bytes, but a C3D file starts with a 512-byte header");
  }
  if (r.U8(1) != kPointKey) {
    throw InputError(source + ": not a C3D file (byte 2 is " + std::to_string(r.U8(1)) + ", a C3D file has 80 there)");
  }
  const int param_block = r.U8(0);
  if (param_block < 2)
    r.Bad("the header's parameter pointer is block " + std::to_string(param_block) + " (must be ≥ 2)");
  C3dInfo info;
  ParseParameters(r, static_cast<std::size_t>(param_block - 1) * kBlock, &info);
  bool point_group = false;
  for (const auto& [key, p] : info.parameters) point_group |= key.rfind("POINT:", 0) == 0;
  if (!point_group) r.Bad("the parameter section has no POINT parameters");
  return info;
}

// The 3-D data as the header and the POINT, TRIAL and ANALOG parameters describe it (checked).
struct PointLayout {
  int n = 0;                    // points per frame (POINT:USED)
  int h_analog = 0;             // analog values per frame (header)
  double scale = 0.0;           // POINT:SCALE; negative: float storage
  double rate = 0.0;            // Hz
  double data_start = 0.0;      // block
  int first = 0;                // number of the first frame
  double frames = -1;           // how many
  std::size_t frame_bytes = 0;  // set by LocateFrames, as are the two below
  std::size_t data_at = 0;      // byte of the first frame
  int f_count = 0;              // frames read
};

// Frame count: POINT:FRAMES, or TRIAL's 32-bit start/end fields when it is saturated or absent,
// or the header's first/last frame.
void CountFrames(const Reader& r, const C3dInfo& info, int h_first, int h_last, PointLayout* l) {
  l->first = h_first;
  l->frames = -1;
  const bool has_frames = Count(info, "POINT:FRAMES", &l->frames, r);
  const C3dParameter* ts = Find(info, "TRIAL:ACTUAL_START_FIELD");
  const C3dParameter* te = Find(info, "TRIAL:ACTUAL_END_FIELD");
  if ((!has_frames || l->frames >= 65535) && ts && te && ts->type == 2 && te->type == 2 && ts->data.size() >= 4 &&
      te->data.size() >= 4) {
    auto field = [](const C3dParameter* p) {  // two unsigned 16-bit words, low first
      const std::vector<double> w = p->Numbers();
      auto u = [](double x) { return x < 0 ? x + 65536.0 : x; };
      return u(w[0]) + 65536.0 * u(w[1]);
    };
    const double s = field(ts), e = field(te);
    if (e < s) r.Bad("TRIAL:ACTUAL_END_FIELD is before ACTUAL_START_FIELD");
    l->frames = e - s + 1;
    l->first = static_cast<int>(std::min(s, 2e9));
  } else if (!has_frames) {
    l->frames = h_last >= h_first ? h_last - h_first + 1 : 0;
  }
}

// Points, scale, rate, data start and frames: the header's words unless the parameters (or --fps) say otherwise.
PointLayout ReadPointLayout(const Reader& r, const C3dInfo& info, const TrajectoryReadOptions& options) {
  const int h_points = r.U16(2);
  const int h_analog = r.U16(4);
  const int h_first = r.U16(6);
  const int h_last = r.U16(8);
  const double h_scale = r.F32(12);
  const int h_data_start = r.U16(16);
  const double h_rate = r.F32(20);

  PointLayout l;
  l.h_analog = h_analog;
  double used = h_points;
  if (Count(info, "POINT:USED", &used, r) && static_cast<int>(used) != h_points) {
    r.Bad("the header says " + std::to_string(h_points) + " points but POINT:USED says " +
          std::to_string(static_cast<int>(used)));
  }
  l.n = static_cast<int>(used);
  if (l.n == 0) {
    // Say what the file holds instead: analog channels, rotations (ROTATION group).
    std::string holds;
    double analog_channels = 0, rotations = 0;
    if (Count(info, "ANALOG:USED", &analog_channels, r) && analog_channels > 0) {
      holds += std::to_string(static_cast<int>(analog_channels)) + " analog channels";
    }
    if (Count(info, "ROTATION:USED", &rotations, r) && rotations > 0) {
      holds += (holds.empty() ? "" : " and ") + std::to_string(static_cast<int>(rotations)) + " rotations";
    }
    r.Bad("no 3-D points (POINT:USED is 0)" + (holds.empty() ? std::string() : "; it holds " + holds) +
          ": facecap reads marker positions only");
  }
  l.scale = h_scale;
  if (const C3dParameter* p = Find(info, "POINT:SCALE")) {
    const std::vector<double> v = p->Numbers();
    if (v.empty()) r.Bad("POINT:SCALE is not a number");
    l.scale = v[0];
  }
  if (!std::isfinite(l.scale) || l.scale == 0.0)
    r.Bad("POINT:SCALE is " + std::to_string(l.scale) + " (must be non-zero)");
  l.rate = h_rate;
  if (const C3dParameter* p = Find(info, "POINT:RATE")) {
    const std::vector<double> v = p->Numbers();
    if (v.empty()) r.Bad("POINT:RATE is not a number");
    l.rate = v[0];
  }
  if (options.rate_hz > 0.0) l.rate = options.rate_hz;
  if (!std::isfinite(l.rate) || !(l.rate > 0.0))
    r.Bad("POINT:RATE is " + std::to_string(l.rate) + " (must be > 0; give one with --fps)");
  l.data_start = h_data_start;
  Count(info, "POINT:DATA_START", &l.data_start, r);
  if (l.data_start < 2)
    r.Bad("the data section starts at block " + std::to_string(static_cast<int>(l.data_start)) + " (must be ≥ 2)");

  CountFrames(r, info, h_first, h_last, &l);
  return l;
}

// POINT:LABELS (+ LABELS2), one unique non-empty name for each of the n points.
std::vector<std::string> ReadLabels(const Reader& r, const C3dInfo& info, int n) {
  std::vector<std::string> labels;
  for (const char* key : {"POINT:LABELS", "POINT:LABELS2"}) {
    if (const C3dParameter* p = Find(info, key)) {
      if (p->type != -1) r.Bad(std::string(key) + " is not text");
      for (std::string& s : p->Strings()) labels.push_back(std::move(s));
    }
  }
  if (static_cast<int>(labels.size()) < n) {
    r.Bad("POINT:LABELS names " + std::to_string(labels.size()) + " points but POINT:USED is " + std::to_string(n));
  }
  labels.resize(static_cast<std::size_t>(n));
  // Unnamed and repeated labels happen in real files; keep every point under a unique name.
  std::set<std::string> taken;
  for (int j = 0; j < n; ++j) {
    if (labels[j].empty()) labels[j] = "point_" + std::to_string(j + 1);
    while (!taken.insert(labels[j]).second) labels[j] += "_" + std::to_string(j + 1);
  }
  return labels;
}

// Records the storage in `info` and places the frames in the data section (l->frame_bytes,
// data_at, f_count); returns the notice for a file shorter than its header says, or "".
std::string LocateFrames(const Reader& r, const std::string& source, PointLayout* l, C3dInfo* info) {
  info->scale = l->scale;
  info->storage = l->scale < 0 ? C3dStorage::kFloat : C3dStorage::kInt16;
  info->analog_per_frame = l->h_analog;
  info->data_start_block = static_cast<int>(l->data_start);
  double analog_used = 0;
  if (Count(*info, "ANALOG:USED", &analog_used, r) && analog_used > 0 &&
      l->h_analog % static_cast<int>(analog_used) != 0) {
    r.Bad("the header's " + std::to_string(l->h_analog) +
          " analog values per frame are not a multiple of ANALOG:USED = " +
          std::to_string(static_cast<int>(analog_used)));
  }
  const std::size_t value_bytes = info->storage == C3dStorage::kFloat ? 4 : 2;
  l->frame_bytes = (4 * static_cast<std::size_t>(l->n) + static_cast<std::size_t>(l->h_analog)) * value_bytes;
  l->data_at = (static_cast<std::size_t>(l->data_start) - 1) * kBlock;
  const std::size_t available = l->data_at <= r.size() ? (r.size() - l->data_at) / l->frame_bytes : 0;
  // A header that promises more frames than the data holds (a recorder stopped early, a file
  // cut in a copy) is read as far as its frames are whole, as ezc3d reads it, and said.
  std::string short_note;
  if (l->frames > static_cast<double>(available)) {
    const std::string what = std::to_string(static_cast<long long>(l->frames)) + " frames of " +
                             std::to_string(l->frame_bytes) + " bytes from byte " + std::to_string(l->data_at) +
                             " do not fit in the file's " + std::to_string(r.size()) + " bytes (it holds " +
                             std::to_string(available) + " whole frames)";
    if (available == 0) throw InputError(source + ": truncated: " + what);
    short_note = source + ": " + what + "; read those " + std::to_string(available);
    l->frames = static_cast<double>(available);
  }
  l->f_count = static_cast<int>(l->frames);
  return short_note;
}

// Decodes the frames into `t` (positions, validity, residuals) and info->camera_mask.
void ReadFrames(const Reader& r, const PointLayout& l, double mm, MarkerTrajectories* t, C3dInfo* info) {
  const int n = l.n;
  const double abs_scale = std::abs(l.scale);
  Eigen::Matrix3Xd pos(3, n);
  Eigen::VectorXd res(n);
  std::vector<bool> valid(static_cast<std::size_t>(n));
  std::vector<int> mask(static_cast<std::size_t>(n));
  for (int f = 0; f < l.f_count; ++f) {
    std::size_t at = l.data_at + static_cast<std::size_t>(f) * l.frame_bytes;
    for (int j = 0; j < n; ++j) {
      double xyz[3];
      int word;
      if (info->storage == C3dStorage::kFloat) {
        for (double& c : xyz) {
          c = r.F32(at);
          at += 4;
        }
        const float w = r.F32(at);
        at += 4;
        word = std::isfinite(w) ? static_cast<int>(std::clamp(w, -32768.0f, 32767.0f)) : -1;
      } else {
        for (double& c : xyz) {
          c = r.I16(at) * l.scale;
          at += 2;
        }
        word = r.I16(at);
        at += 2;
      }
      const Eigen::Vector3d p(xyz[0] * mm, xyz[1] * mm, xyz[2] * mm);
      valid[j] = word >= 0 && p.allFinite();
      pos.col(j) = valid[j] ? p : Eigen::Vector3d::Constant(std::nan(""));
      res[j] = valid[j] ? (word & 0xff) * abs_scale * mm : std::nan("");
      mask[j] = valid[j] ? (word >> 8) & 0x7f : 0;
    }
    t->AddFrame((static_cast<double>(l.first) - 1.0 + f) / l.rate, pos, valid);
    t->residual_mm.push_back(res);
    info->camera_mask.push_back(mask);
  }
}

}  // namespace

MarkerTrajectories ParseC3d(const std::string& bytes, const std::string& source, const TrajectoryReadOptions& options,
                            C3dInfo* info_out) {
  Reader r(bytes, source);
  C3dInfo info = ReadParameterSection(r, source);
  PointLayout layout = ReadPointLayout(r, info, options);
  info.first_frame = layout.first;
  const std::vector<std::string> labels = ReadLabels(r, info, layout.n);
  std::string units = "mm";
  if (const C3dParameter* p = Find(info, "POINT:UNITS")) {
    const std::vector<std::string> u = p->Strings();
    if (!u.empty() && !u[0].empty()) units = u[0];
  }
  if (!options.units.empty()) units = options.units;
  const double mm = MmPerUnit(units, source + ": POINT:UNITS");
  const std::string short_note = LocateFrames(r, source, &layout, &info);

  MarkerTrajectories t;
  t.names = labels;
  t.rate_hz = layout.rate;
  t.source_units = units;
  if (!short_note.empty()) t.notices.push_back(short_note);
  ReadFrames(r, layout, mm, &t, &info);
  t.Validate(source);
  if (info_out) *info_out = std::move(info);
  return t;
}

MarkerTrajectories ReadC3d(const std::filesystem::path& path, const TrajectoryReadOptions& options, C3dInfo* info) {
  return ParseC3d(ReadTextFile(path), path.string(), options, info);
}

namespace {

// Builds the parameter section: groups and parameters in Intel byte order.
class ParameterWriter {
 public:
  void Group(int id, const std::string& name, const std::string& description) {
    Begin(-id, name, false);
    Byte(static_cast<int>(description.size()));
    Text(description);
    End();
  }
  void Ints(int group, const std::string& name, const std::vector<int>& values, bool locked,
            const std::string& description, bool scalar = true) {
    Begin(group, name, locked);
    Byte(2);
    Dims(values.size(), scalar);
    for (int v : values) Word(static_cast<std::uint16_t>(v));
    Desc(description);
  }
  void Floats(int group, const std::string& name, const std::vector<float>& values, bool locked,
              const std::string& description, bool scalar = true) {
    Begin(group, name, locked);
    Byte(4);
    Dims(values.size(), scalar);
    for (float v : values) {
      const std::uint32_t u = std::bit_cast<std::uint32_t>(v);
      for (int k = 0; k < 4; ++k) Byte(static_cast<int>((u >> (8 * k)) & 0xff));
    }
    Desc(description);
  }
  // One string (dims [len]) or a column of strings padded to a common length (dims [len, n]).
  void Strings(int group, const std::string& name, const std::vector<std::string>& values, bool array,
               const std::string& description) {
    std::size_t len = 1;
    for (const std::string& s : values) len = std::max(len, s.size());
    Begin(group, name, false);
    Byte(-1);
    if (array) {
      Byte(2);
      Byte(static_cast<int>(len));
      Byte(static_cast<int>(values.size()));
    } else {
      Byte(1);
      Byte(static_cast<int>(len));
    }
    for (const std::string& s : values) Text(s + std::string(len - s.size(), ' '));
    Desc(description);
  }
  // Ends the section: the last item's pointer is 0.
  std::string Finish() {
    if (last_ptr_ != std::string::npos) out_[last_ptr_] = out_[last_ptr_ + 1] = 0;
    return out_;
  }

 private:
  void Begin(int id, const std::string& name, bool locked) {
    if (last_ptr_ != std::string::npos) Patch();
    const int len = static_cast<int>(name.size());
    Byte(locked ? -len : len);
    Byte(id);
    Text(name);
    last_ptr_ = out_.size();
    Word(0);
  }
  void End() {}
  void Patch() {
    const std::size_t offset = out_.size() - last_ptr_;
    out_[last_ptr_] = static_cast<char>(offset & 0xff);
    out_[last_ptr_ + 1] = static_cast<char>((offset >> 8) & 0xff);
  }
  void Dims(std::size_t n, bool scalar) {
    if (scalar && n == 1) {
      Byte(0);
    } else {
      Byte(1);
      Byte(static_cast<int>(n));
    }
  }
  void Desc(const std::string& d) {
    Byte(static_cast<int>(d.size()));
    Text(d);
  }
  void Byte(int v) { out_.push_back(static_cast<char>(static_cast<std::uint8_t>(v & 0xff))); }
  void Word(std::uint16_t v) {
    Byte(v & 0xff);
    Byte(v >> 8);
  }
  void Text(const std::string& s) { out_ += s; }
  std::string out_;
  std::size_t last_ptr_ = std::string::npos;
};

void PutU16(std::string* s, std::size_t at, std::uint16_t v) {
  (*s)[at] = static_cast<char>(v & 0xff);
  (*s)[at + 1] = static_cast<char>(v >> 8);
}
void PutF32(std::string* s, std::size_t at, float v) {
  const std::uint32_t u = std::bit_cast<std::uint32_t>(v);
  for (int k = 0; k < 4; ++k) (*s)[at + k] = static_cast<char>((u >> (8 * k)) & 0xff);
}
void AppendF32(std::string* s, float v) {
  s->append(4, '\0');
  PutF32(s, s->size() - 4, v);
}
void AppendI16(std::string* s, int v) {
  s->append(2, '\0');
  PutU16(s, s->size() - 2, static_cast<std::uint16_t>(static_cast<std::int16_t>(v)));
}

}  // namespace

std::string EncodeC3d(const MarkerTrajectories& t, const C3dWriteOptions& options) {
  const std::string where = "C3D writer";
  t.Validate(where);
  const double mm = MmPerUnit(options.units, where);
  const int n = t.markers();
  if (n > 255)
    throw InputError(where + ": " + std::to_string(n) + " markers; facecap writes at most 255 to a C3D file");
  for (const std::string& name : t.names) {
    if (name.size() > 255)
      throw InputError(where + ": marker name '" + name.substr(0, 40) + "…' is longer than 255 characters");
  }
  const long long frames = t.frames();
  const long long first = frames > 0 ? std::max(1LL, std::llround(t.time_s[0] * t.rate_hz) + 1) : 1;
  if (first + frames - 1 > std::numeric_limits<std::int32_t>::max()) throw InputError(where + ": too many frames");
  double max_abs = 0.0, max_res = 0.0;
  for (long long f = 0; f < frames; ++f) {
    for (int j = 0; j < n; ++j) {
      if (!t.valid[f][j]) continue;
      max_abs = std::max(max_abs, t.positions_mm[f].col(j).cwiseAbs().maxCoeff() / mm);
      if (!t.residual_mm.empty() && std::isfinite(t.residual_mm[f][j]))
        max_res = std::max(max_res, t.residual_mm[f][j] / mm);
    }
  }
  // Float storage: |SCALE| only scales the residual byte. Integer storage: SCALE maps ±32000
  // onto the largest coordinate (the residual shares it).
  double scale;
  if (options.storage == C3dStorage::kFloat) {
    scale = -std::max(max_res / 255.0, 0.01 / mm);
  } else {
    scale = std::max(max_abs / 32000.0, 1e-4 / mm);
  }
  const float fscale = static_cast<float>(scale);
  // A value beyond a 32-bit float (a residual or coordinate read from a damaged file, say) has
  // no C3D form (found by fuzz_c3d: the scale was written as -inf and the file did not read back).
  if (!std::isfinite(fscale) || fscale == 0.0f || max_abs > 3.0e38) {
    throw InputError(where + ": coordinates or residuals too large for a C3D file (largest coordinate " +
                     std::to_string(max_abs) + ", residual " + std::to_string(max_res) + ")");
  }
  scale = fscale;  // encode with the scale the file stores, so a reader decodes what was meant
  const float frate = static_cast<float>(t.rate_hz);

  auto params = [&](int data_start) {
    ParameterWriter w;
    w.Group(1, "POINT", "3-D point parameters");
    w.Ints(1, "USED", {n}, true, "Number of 3-D points");
    w.Floats(1, "SCALE", {fscale}, true, "3-D scale factor (negative: float storage)");
    w.Floats(1, "RATE", {frate}, true, "3-D sample rate, Hz");
    w.Ints(1, "DATA_START", {data_start}, true, "Data section start block");
    w.Ints(1, "FRAMES", {static_cast<int>(std::min<long long>(frames, 65535))}, true, "Number of frames");
    w.Strings(1, "LABELS", t.names, true, "Point labels");
    w.Strings(1, "DESCRIPTIONS", std::vector<std::string>(static_cast<std::size_t>(n), "facecap marker"), true,
              "Point descriptions");
    w.Strings(1, "UNITS", {options.units}, false, "Point units");
    w.Group(2, "ANALOG", "Analog parameters");
    w.Ints(2, "USED", {0}, true, "Number of analog channels");
    w.Floats(2, "RATE", {frate}, true, "Analog sample rate, Hz");
    w.Floats(2, "GEN_SCALE", {1.0f}, false, "General analog scale");
    w.Group(3, "TRIAL", "Trial parameters");
    const long long last = first + frames - 1;
    w.Ints(3, "ACTUAL_START_FIELD", {static_cast<int>(first & 0xffff), static_cast<int>(first >> 16)}, true,
           "First frame (low, high word)", false);
    w.Ints(3, "ACTUAL_END_FIELD",
           {static_cast<int>(std::max(last, 0LL) & 0xffff), static_cast<int>(std::max(last, 0LL) >> 16)}, true,
           "Last frame (low, high word)", false);
    w.Floats(3, "CAMERA_RATE", {frate}, false, "Camera rate, Hz");
    w.Group(4, "FORCE_PLATFORM", "Force platforms");
    w.Ints(4, "USED", {0}, false, "Number of force platforms");
    w.Group(5, "MANUFACTURER", "Who wrote the file");
    w.Strings(5, "COMPANY", {"facecap"}, false, "Company");
    w.Strings(5, "SOFTWARE", {"facecap-cli"}, false, "Software");
    w.Strings(5, "VERSION_LABEL", {FACECAP_VERSION}, false, "Version");
    return w.Finish();
  };
  std::string section = params(0);
  const std::size_t blocks = (4 + section.size() + kBlock - 1) / kBlock;
  if (blocks > 255) throw InputError(where + ": the parameter section would exceed 255 blocks");
  const int data_start = static_cast<int>(2 + blocks);
  section = params(data_start);

  std::string out(kBlock, '\0');
  out[0] = 2;
  out[1] = static_cast<char>(kPointKey);
  PutU16(&out, 2, static_cast<std::uint16_t>(n));
  PutU16(&out, 4, 0);
  PutU16(&out, 6, static_cast<std::uint16_t>(std::min<long long>(first, 65535)));
  PutU16(&out, 8, static_cast<std::uint16_t>(std::clamp<long long>(first + frames - 1, 0, 65535)));
  PutU16(&out, 10, 10);  // maximum interpolation gap
  PutF32(&out, 12, fscale);
  PutU16(&out, 16, static_cast<std::uint16_t>(data_start));
  PutU16(&out, 18, 0);
  PutF32(&out, 20, frate);
  std::string par(4, '\0');
  par[0] = 1;
  par[1] = static_cast<char>(kPointKey);
  par[2] = static_cast<char>(blocks);
  par[3] = static_cast<char>(kIntel);
  par += section;
  par.resize(blocks * kBlock, '\0');
  out += par;

  const double abs_scale = std::abs(scale);
  constexpr int kCameras = 0x03;  // the stereo pair
  out.reserve(out.size() + static_cast<std::size_t>(frames) * n * (options.storage == C3dStorage::kFloat ? 16 : 8));
  for (long long f = 0; f < frames; ++f) {
    for (int j = 0; j < n; ++j) {
      const bool ok = t.valid[f][j];
      int word = -1;
      if (ok) {
        const double r = t.residual_mm.empty() ? 0.0 : t.residual_mm[f][j] / mm;
        const int rb =
            std::isfinite(r) ? static_cast<int>(std::clamp<long long>(std::llround(r / abs_scale), 0, 255)) : 0;
        word = (kCameras << 8) | rb;
      }
      const Eigen::Vector3d p = ok ? Eigen::Vector3d(t.positions_mm[f].col(j) / mm) : Eigen::Vector3d::Zero();
      if (options.storage == C3dStorage::kFloat) {
        for (int c = 0; c < 3; ++c) AppendF32(&out, static_cast<float>(p[c]));
        AppendF32(&out, static_cast<float>(word));
      } else {
        for (int c = 0; c < 3; ++c)
          AppendI16(&out, static_cast<int>(std::clamp<long long>(std::llround(p[c] / scale), -32767, 32767)));
        AppendI16(&out, word);
      }
    }
  }
  // The data section ends on a block boundary, as C3D writers traditionally pad it.
  out.resize((out.size() + kBlock - 1) / kBlock * kBlock, '\0');
  return out;
}

void WriteC3d(const MarkerTrajectories& t, const std::filesystem::path& path, const C3dWriteOptions& options) {
  WriteFileAtomic(path, EncodeC3d(t, options));
}

}  // namespace facecap
