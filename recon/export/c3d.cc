// The C3D writer and reader (recon/export/c3d.h).
#include "recon/export/c3d.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace forcecap {

namespace {

void put16(std::string& s, std::size_t at, int v) {
  const auto u = static_cast<std::uint16_t>(v);
  s[at] = static_cast<char>(u & 0xff);
  s[at + 1] = static_cast<char>(u >> 8);
}
void putf(std::string& s, std::size_t at, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  for (int i = 0; i < 4; ++i) s[at + static_cast<std::size_t>(i)] = static_cast<char>((u >> (8 * i)) & 0xff);
}
void append16(std::vector<std::uint8_t>& v, int x) {
  const auto u = static_cast<std::uint16_t>(x);
  v.push_back(static_cast<std::uint8_t>(u & 0xff));
  v.push_back(static_cast<std::uint8_t>(u >> 8));
}
void appendf(std::vector<std::uint8_t>& v, float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, 4);
  for (int i = 0; i < 4; ++i) v.push_back(static_cast<std::uint8_t>((u >> (8 * i)) & 0xff));
}
int get16(const std::uint8_t* p) { return static_cast<std::int16_t>(p[0] | (p[1] << 8)); }
float getf(const std::uint8_t* p) {
  const std::uint32_t u = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                          (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// one group or parameter record; `last` writes offset 0
void append_record(std::string& out, const std::string& name, int id, const std::vector<std::uint8_t>& body,
                   const std::string& description, bool last) {
  out.push_back(static_cast<char>(name.size()));
  out.push_back(static_cast<char>(static_cast<std::int8_t>(id)));
  out += name;
  const int offset = last ? 0 : static_cast<int>(2 + body.size() + 1 + description.size());
  out.push_back(static_cast<char>(offset & 0xff));
  out.push_back(static_cast<char>((offset >> 8) & 0xff));
  out.append(body.begin(), body.end());
  out.push_back(static_cast<char>(description.size()));
  out += description;
}

std::vector<C3dParameter> standard_parameters(const C3dFile& c, int data_start, float scale) {
  using P = C3dParameter;
  const int channels = static_cast<int>(c.analog_labels.size());
  const int plates = static_cast<int>(c.plates.size());
  std::vector<P> ps = {
      P::of_ints("POINT", "USED", {static_cast<int>(c.point_labels.size())}),
      P::of_floats("POINT", "SCALE", {scale}),
      P::of_floats("POINT", "RATE", {static_cast<float>(c.point_rate)}),
      P::of_ints("POINT", "DATA_START", {data_start}),
      P::of_ints("POINT", "FRAMES", {c.num_frames()}),
      P::of_strings("POINT", "LABELS", c.point_labels, true),
      P::of_strings("POINT", "UNITS", {c.point_units}, false),
      P::of_ints("ANALOG", "USED", {channels}),
      P::of_floats("ANALOG", "GEN_SCALE", {1.0f}),
      P::of_floats("ANALOG", "RATE", {static_cast<float>(c.point_rate * c.analog_per_frame)}),
      P::of_ints("FORCE_PLATFORM", "USED", {plates}),
      P::of_ints("FORCE_PLATFORM", "ZERO", {0, 0}, {2})};
  // the per-channel and per-plate arrays only when there are channels and plates: no parameter
  // with a dimension of 0 (markers alone: ANALOG:USED = FORCE_PLATFORM:USED = 0)
  if (channels > 0) {
    ps.push_back(P::of_strings("ANALOG", "LABELS", c.analog_labels, true));
    ps.push_back(P::of_floats("ANALOG", "SCALE", std::vector<float>(static_cast<std::size_t>(channels), 1.0f), {channels}));
    ps.push_back(P::of_ints("ANALOG", "OFFSET", std::vector<int>(static_cast<std::size_t>(channels), 0), {channels}));
    ps.push_back(P::of_strings("ANALOG", "UNITS", c.analog_units, true));
  }
  if (plates == 0) return ps;
  std::vector<int> type, channel;
  std::vector<float> corners, origin;
  for (const C3dForcePlate& p : c.plates) {
    type.push_back(p.type);
    for (const Eigen::Vector3d& k : p.corners)
      for (int i = 0; i < 3; ++i) corners.push_back(static_cast<float>(k[i]));
    for (int i = 0; i < 3; ++i) origin.push_back(static_cast<float>(p.origin[i]));
    channel.insert(channel.end(), p.channel.begin(), p.channel.end());
  }
  ps.push_back(P::of_ints("FORCE_PLATFORM", "TYPE", type, {plates}));
  ps.push_back(P::of_floats("FORCE_PLATFORM", "CORNERS", corners, {3, 4, plates}));
  ps.push_back(P::of_floats("FORCE_PLATFORM", "ORIGIN", origin, {3, plates}));
  ps.push_back(P::of_ints("FORCE_PLATFORM", "CHANNEL", channel, {6, plates}));
  return ps;
}

// the parameter section's records after its 4-byte header
std::string parameter_records(const std::vector<C3dParameter>& params) {
  std::vector<std::string> groups;
  for (const C3dParameter& p : params)
    if (std::find(groups.begin(), groups.end(), p.group) == groups.end()) groups.push_back(p.group);
  std::string out;
  for (std::size_t g = 0; g < groups.size(); ++g) append_record(out, groups[g], -static_cast<int>(g + 1), {}, "", false);
  for (std::size_t i = 0; i < params.size(); ++i) {
    const C3dParameter& p = params[i];
    const auto g = std::find(groups.begin(), groups.end(), p.group) - groups.begin();
    std::vector<std::uint8_t> body;
    body.push_back(static_cast<std::uint8_t>(static_cast<std::int8_t>(p.type)));
    body.push_back(static_cast<std::uint8_t>(p.dims.size()));
    for (const int d : p.dims) body.push_back(static_cast<std::uint8_t>(d));
    body.insert(body.end(), p.data.begin(), p.data.end());
    append_record(out, p.name, static_cast<int>(g + 1), body, p.description, i + 1 == params.size());
  }
  return out;
}

void check_writable(const C3dFile& c, const std::string& file) {
  if (c.points.size() > 65535) throw C3dError(file, 0, "more than 65535 frames: C3D counts frames in 16 bits");
  if (c.point_labels.size() > 255 || c.analog_labels.size() > 255) throw C3dError(file, 0, "more than 255 labels");
  // a parameter's dimensions are bytes: FORCE_PLATFORM:CORNERS is 3 x 4 x plates
  if (c.plates.size() > 255) throw C3dError(file, 0, "more than 255 force plates");
  if (c.analog.size() != c.points.size()) throw C3dError(file, 0, "analog and point frame counts differ");
  const std::size_t per_frame = c.analog_labels.size() * static_cast<std::size_t>(c.analog_per_frame);
  for (std::size_t f = 0; f < c.points.size(); ++f) {
    if (c.points[f].size() != c.point_labels.size() || c.analog[f].size() != per_frame) {
      throw C3dError(file, 0, "frame " + std::to_string(f + 1) + " has the wrong number of values");
    }
  }
}

}  // namespace

int C3dParameter::count() const { return static_cast<int>(data.size() / static_cast<std::size_t>(type < 0 ? 1 : type)); }

std::vector<float> C3dParameter::floats() const {
  std::vector<float> out;
  if (type != 4) return out;
  for (std::size_t i = 0; i + 4 <= data.size(); i += 4) out.push_back(getf(&data[i]));
  return out;
}

std::vector<int> C3dParameter::ints() const {
  std::vector<int> out;
  if (type == 2) {
    for (std::size_t i = 0; i + 2 <= data.size(); i += 2) out.push_back(get16(&data[i]));
  } else if (type == 1) {
    for (const std::uint8_t b : data) out.push_back(b);
  }
  return out;
}

std::vector<std::string> C3dParameter::strings() const {
  std::vector<std::string> out;
  if (type != -1) return out;
  const std::size_t len = dims.empty() ? data.size() : static_cast<std::size_t>(dims[0]);
  for (std::size_t at = 0; len > 0 && at + len <= data.size(); at += len) {
    std::string s(data.begin() + static_cast<long>(at), data.begin() + static_cast<long>(at + len));
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    out.push_back(s);
  }
  if (len == 0 && dims.size() < 2) out.push_back("");
  return out;
}

C3dParameter C3dParameter::of_ints(const std::string& group, const std::string& name,
                                   const std::vector<int>& values, std::vector<int> dims) {
  C3dParameter p{group, name, 2, std::move(dims), {}, ""};
  for (const int v : values) append16(p.data, v);
  return p;
}

C3dParameter C3dParameter::of_floats(const std::string& group, const std::string& name,
                                     const std::vector<float>& values, std::vector<int> dims) {
  C3dParameter p{group, name, 4, std::move(dims), {}, ""};
  for (const float v : values) appendf(p.data, v);
  return p;
}

C3dParameter C3dParameter::of_strings(const std::string& group, const std::string& name,
                                      const std::vector<std::string>& values, bool array) {
  std::size_t len = 0;
  for (const std::string& v : values) len = std::max(len, v.size());
  C3dParameter p{group, name, -1, {static_cast<int>(len)}, {}, ""};
  if (array) p.dims.push_back(static_cast<int>(values.size()));
  for (const std::string& v : values) {
    std::string padded = v;
    padded.resize(len, ' ');
    p.data.insert(p.data.end(), padded.begin(), padded.end());
  }
  return p;
}

const C3dParameter* C3dFile::find(const std::string& group, const std::string& name) const {
  for (const C3dParameter& p : parameters)
    if (p.group == group && p.name == name) return &p;
  return nullptr;
}

std::string write_c3d(const C3dFile& c, const std::string& file) {
  check_writable(c, file);
  float largest = 1.0f;
  for (const auto& frame : c.points)
    for (const Eigen::Vector3f& p : frame) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  // negative: float data; the magnitude (largest coordinate / 32000) is what an integer
  // conversion would use (c3d.org, floating-point 3D data)
  const float scale = -largest / 32000.0f;
  // the parameter section's size does not depend on DATA_START's value: format it once to count
  std::string records = parameter_records(standard_parameters(c, 0, scale));
  const int param_blocks = static_cast<int>((4 + records.size() + kC3dBlock - 1) / kC3dBlock);
  const int data_start = 2 + param_blocks;
  records = parameter_records(standard_parameters(c, data_start, scale));

  std::string out(static_cast<std::size_t>(kC3dBlock * (data_start - 1)), '\0');
  out[0] = 2;
  out[1] = static_cast<char>(kC3dKey);
  const int channels = static_cast<int>(c.analog_labels.size());
  put16(out, 2, static_cast<int>(c.point_labels.size()));
  put16(out, 4, channels * c.analog_per_frame);
  put16(out, 6, c.first_frame);
  put16(out, 8, c.first_frame + c.num_frames() - 1);
  put16(out, 10, 0);
  putf(out, 12, scale);
  put16(out, 16, data_start);
  put16(out, 18, c.analog_per_frame);
  putf(out, 20, static_cast<float>(c.point_rate));
  const std::size_t ps = kC3dBlock;
  out[ps] = 0x01;
  out[ps + 1] = static_cast<char>(kC3dKey);
  if (param_blocks > 255) throw C3dError(file, 0, "a parameter section over 255 blocks: C3D counts them in a byte");
  out[ps + 2] = static_cast<char>(param_blocks);
  out[ps + 3] = static_cast<char>(kC3dIntel);
  out.replace(ps + 4, records.size(), records);

  std::vector<std::uint8_t> data;
  for (std::size_t f = 0; f < c.points.size(); ++f) {
    for (const Eigen::Vector3f& p : c.points[f]) {
      for (int i = 0; i < 3; ++i) appendf(data, p[i]);
      appendf(data, 0.0f);  // residual 0, no camera mask: a computed (virtual) point
    }
    for (const float v : c.analog[f]) appendf(data, v);
  }
  out.append(data.begin(), data.end());
  out.resize((out.size() + kC3dBlock - 1) / kC3dBlock * kC3dBlock, '\0');
  return out;
}

}  // namespace forcecap
