// OSC messages for tests that speak to facecap as a controller would (stream/remote_control.h):
// one message's bytes from its address and arguments, and a reply decoded from its bytes, both
// through liblo.
#pragma once

#include <lo/lo.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace facecap {

// `types` holds 's' (the next of `strings`), 'i' (the next of `ints`) or 'f' (the next of `ints`,
// sent as a float).
inline std::vector<std::uint8_t> EncodeOsc(const std::string& path, const std::string& types = "",
                                           const std::vector<std::string>& strings = {},
                                           const std::vector<int>& ints = {}) {
  lo_message m = lo_message_new();
  size_t s = 0, i = 0;
  for (char t : types) {
    if (t == 's') lo_message_add_string(m, strings.at(s++).c_str());
    if (t == 'i') lo_message_add_int32(m, ints.at(i++));
    if (t == 'f') lo_message_add_float(m, static_cast<float>(ints.at(i++)));
  }
  size_t size = 0;
  void* data = lo_message_serialise(m, path.c_str(), nullptr, &size);
  std::vector<std::uint8_t> out(static_cast<std::uint8_t*>(data), static_cast<std::uint8_t*>(data) + size);
  std::free(data);
  lo_message_free(m);
  return out;
}

struct OscReply {
  std::string path, types;  // both empty for no datagram
  bool valid = false;       // liblo decoded the message
  std::vector<std::string> strings;
  std::vector<float> floats;
  std::vector<std::int32_t> ints;
};

inline OscReply DecodeOsc(std::vector<std::uint8_t> data) {
  OscReply r;
  if (data.empty()) return r;
  r.path = lo_get_path(data.data(), static_cast<ssize_t>(data.size()));
  int result = 0;
  lo_message m = lo_message_deserialise(data.data(), data.size(), &result);
  if (m == nullptr) return r;
  r.valid = true;
  r.types = lo_message_get_types(m);
  lo_arg** argv = lo_message_get_argv(m);
  // OSC arguments are 4-byte aligned, lo_arg is an 8-byte union: numbers are read as bytes.
  for (size_t k = 0; k < r.types.size(); ++k) {
    if (r.types[k] == 's') r.strings.emplace_back(reinterpret_cast<const char*>(argv[k]));
    if (r.types[k] == 'f') {
      float v;
      std::memcpy(&v, argv[k], sizeof v);
      r.floats.push_back(v);
    }
    if (r.types[k] == 'i') {
      std::int32_t v;
      std::memcpy(&v, argv[k], sizeof v);
      r.ints.push_back(v);
    }
  }
  lo_message_free(m);
  return r;
}

}  // namespace facecap
