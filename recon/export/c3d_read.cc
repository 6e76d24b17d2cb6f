// The C3D reader (recon/export/c3d.h): header, parameter section, float data.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>

#include "recon/export/c3d.h"

namespace forcecap {

namespace {

struct Reader {
  const std::string& bytes;
  const std::string& file;

  const std::uint8_t* at(std::size_t pos, std::size_t n, const char* what) const {
    if (pos + n > bytes.size() || pos + n < pos) {
      throw C3dError(file, 0, std::string(what) + " runs past the end of the file (byte " + std::to_string(pos) + ")");
    }
    return reinterpret_cast<const std::uint8_t*>(bytes.data()) + pos;
  }
  int i8(std::size_t pos, const char* what) const { return static_cast<std::int8_t>(*at(pos, 1, what)); }
  int u8(std::size_t pos, const char* what) const { return *at(pos, 1, what); }
  int i16(std::size_t pos, const char* what) const {
    const std::uint8_t* p = at(pos, 2, what);
    return static_cast<std::int16_t>(p[0] | (p[1] << 8));
  }
  int u16(std::size_t pos, const char* what) const {
    const std::uint8_t* p = at(pos, 2, what);
    return p[0] | (p[1] << 8);
  }
  float f32(std::size_t pos, const char* what) const {
    const std::uint8_t* p = at(pos, 4, what);
    std::uint32_t u = 0;
    for (int i = 0; i < 4; ++i) u |= static_cast<std::uint32_t>(p[i]) << (8 * i);
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
};

// larger than any parameter section (255 blocks)
constexpr std::size_t bytes_cap = std::size_t{1} << 20;

// the records of the parameter section starting at byte `start`, ending by `end`
std::vector<C3dParameter> read_parameters(const Reader& r, std::size_t start, std::size_t end) {
  std::map<int, std::string> groups;
  std::vector<std::pair<int, C3dParameter>> params;
  std::size_t pos = start;
  while (pos + 2 <= end) {
    const int len = std::abs(r.i8(pos, "a parameter record"));
    if (len == 0) break;
    const int id = r.i8(pos + 1, "a parameter record");
    const std::uint8_t* name = r.at(pos + 2, static_cast<std::size_t>(len), "a record name");
    const std::size_t offset_pos = pos + 2 + static_cast<std::size_t>(len);
    const int offset = r.i16(offset_pos, "a record offset");
    if (id < 0) {
      groups[-id] = std::string(name, name + len);
    } else {
      C3dParameter p;
      p.name = std::string(name, name + len);
      p.type = r.i8(offset_pos + 2, "a parameter type");
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
        throw C3dError(r.file, 0, "parameter " + p.name + ": element type " + std::to_string(p.type) + " is not -1, 1, 2 or 4");
      }
      const int ndims = r.u8(offset_pos + 3, "a parameter's dimension count");
      for (int d = 0; d < ndims; ++d) p.dims.push_back(r.u8(offset_pos + 4 + static_cast<std::size_t>(d), "a dimension"));
      const std::size_t data_pos = offset_pos + 4 + static_cast<std::size_t>(ndims);
      // the size in bytes, capped as it grows: 7 dimensions of 255 would overflow an int
      std::size_t n = static_cast<std::size_t>(p.type < 0 ? 1 : p.type);
      for (const int d : p.dims) n = std::min(n * static_cast<std::size_t>(d), bytes_cap);
      if (data_pos + n > end) throw C3dError(r.file, 0, "parameter " + p.name + " runs past the parameter section");
      const std::uint8_t* d = r.at(data_pos, n, "parameter data");
      p.data.assign(d, d + n);
      const int dlen = r.u8(data_pos + n, "a description length");
      const std::uint8_t* desc = r.at(data_pos + n + 1, static_cast<std::size_t>(dlen), "a description");
      p.description.assign(desc, desc + dlen);
      params.emplace_back(id, std::move(p));
    }
    if (offset == 0) break;
    if (offset < 0) throw C3dError(r.file, 0, "a negative record offset at byte " + std::to_string(offset_pos));
    pos = offset_pos + static_cast<std::size_t>(offset);
  }
  std::vector<C3dParameter> out;
  for (auto& [id, p] : params) {
    const auto g = groups.find(id);
    if (g == groups.end()) throw C3dError(r.file, 0, "parameter " + p.name + " of group id " + std::to_string(id) + ", which no group record has");
    p.group = g->second;
    out.push_back(std::move(p));
  }
  return out;
}

const C3dParameter& required(const C3dFile& c, const std::string& group, const std::string& name,
                             const std::string& file) {
  const C3dParameter* p = c.find(group, name);
  if (p == nullptr) throw C3dError(file, 0, "missing parameter " + group + ":" + name);
  return *p;
}

// the first value of a scalar parameter of the type the guide gives it
double first_float(const C3dFile& c, const std::string& group, const std::string& name, const std::string& file) {
  const std::vector<float> v = required(c, group, name, file).floats();
  if (v.empty()) throw C3dError(file, 0, group + ":" + name + " is not a float");
  return v[0];
}
int first_int(const C3dFile& c, const std::string& group, const std::string& name, const std::string& file) {
  const std::vector<int> v = required(c, group, name, file).ints();
  if (v.empty()) throw C3dError(file, 0, group + ":" + name + " is not an integer");
  return v[0];
}

// the force plates from FORCE_PLATFORM (none when the group is absent or USED is 0)
std::vector<C3dForcePlate> read_plates(const C3dFile& c, const std::string& file) {
  std::vector<C3dForcePlate> out;
  const C3dParameter* used = c.find("FORCE_PLATFORM", "USED");
  if (used == nullptr || used->ints().empty() || used->ints()[0] <= 0) return out;
  const int n = used->ints()[0];
  const std::vector<int> type = required(c, "FORCE_PLATFORM", "TYPE", file).ints();
  const std::vector<float> corners = required(c, "FORCE_PLATFORM", "CORNERS", file).floats();
  const std::vector<float> origin = required(c, "FORCE_PLATFORM", "ORIGIN", file).floats();
  const std::vector<int> channel = required(c, "FORCE_PLATFORM", "CHANNEL", file).ints();
  const auto un = static_cast<std::size_t>(n);
  if (type.size() < un || corners.size() < 12 * un || origin.size() < 3 * un || channel.size() < 6 * un) {
    throw C3dError(file, 0, "FORCE_PLATFORM parameters hold fewer than USED = " + std::to_string(n) + " plates");
  }
  for (std::size_t p = 0; p < un; ++p) {
    C3dForcePlate plate;
    plate.type = type[p];
    for (std::size_t k = 0; k < 4; ++k)
      for (std::size_t i = 0; i < 3; ++i) plate.corners[k][static_cast<long>(i)] = corners[12 * p + 3 * k + i];
    for (std::size_t i = 0; i < 3; ++i) plate.origin[static_cast<long>(i)] = origin[3 * p + i];
    for (std::size_t i = 0; i < 6; ++i) {
      plate.channel[i] = channel[6 * p + i];
      if (plate.channel[i] < 1 || plate.channel[i] > static_cast<int>(c.analog_labels.size())) {
        throw C3dError(file, 0, "FORCE_PLATFORM:CHANNEL " + std::to_string(plate.channel[i]) + " of plate " +
                                    std::to_string(p + 1) + " is not an analog channel (1.." +
                                    std::to_string(c.analog_labels.size()) + ")");
      }
    }
    out.push_back(plate);
  }
  return out;
}

// the data section: float points and analog samples
void read_data(const Reader& r, std::size_t start, int frames, C3dFile* c) {
  const std::size_t points = c->point_labels.size();
  const std::size_t analog = c->analog_labels.size() * static_cast<std::size_t>(c->analog_per_frame);
  const std::size_t frame_bytes = 4 * (4 * points + analog);
  const std::size_t need = start + frame_bytes * static_cast<std::size_t>(frames);
  if (need > r.bytes.size()) {
    throw C3dError(r.file, 0, "the data section holds " + std::to_string((r.bytes.size() - std::min(r.bytes.size(), start)) / std::max<std::size_t>(frame_bytes, 1)) +
                                 " frames, the header says " + std::to_string(frames));
  }
  c->points.assign(static_cast<std::size_t>(frames), {});
  c->analog.assign(static_cast<std::size_t>(frames), {});
  std::size_t pos = start;
  for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f) {
    for (std::size_t p = 0; p < points; ++p, pos += 16) {
      c->points[f].emplace_back(r.f32(pos, "a point"), r.f32(pos + 4, "a point"), r.f32(pos + 8, "a point"));
    }
    for (std::size_t a = 0; a < analog; ++a, pos += 4) c->analog[f].push_back(r.f32(pos, "an analog sample"));
  }
}

}  // namespace

C3dFile read_c3d(const std::string& bytes, const std::string& file) {
  const Reader r{bytes, file};
  if (bytes.size() < 2 * static_cast<std::size_t>(kC3dBlock)) throw C3dError(file, 0, "shorter than a header and a parameter block");
  if (r.u8(1, "the header") != kC3dKey) throw C3dError(file, 0, "byte 2 is not the C3D key 0x50");
  const int param_block = r.u8(0, "the header");
  if (param_block < 2) throw C3dError(file, 0, "the parameter section's block " + std::to_string(param_block) + " is inside the header");
  const std::size_t ps = static_cast<std::size_t>(kC3dBlock) * static_cast<std::size_t>(param_block - 1);
  const int processor = r.u8(ps + 3, "the parameter section header");
  if (processor != kC3dIntel) {
    throw C3dError(file, 0, "processor type " + std::to_string(processor) + ": only Intel (84) byte order is read");
  }
  const int param_blocks = r.u8(ps + 2, "the parameter section header");
  const std::size_t end = std::min(bytes.size(), ps + static_cast<std::size_t>(kC3dBlock) * static_cast<std::size_t>(param_blocks));
  C3dFile c;
  c.parameters = read_parameters(r, ps + 4, end);
  const float scale = r.f32(12, "the header");
  if (!(scale < 0)) throw C3dError(file, 0, "POINT:SCALE >= 0: integer data, which this reader does not read");
  c.first_frame = r.u16(6, "the header");
  const int frames = r.u16(8, "the header") - c.first_frame + 1;
  if (frames < 0) throw C3dError(file, 0, "the last frame is before the first");
  c.analog_per_frame = r.u16(18, "the header");
  c.point_rate = first_float(c, "POINT", "RATE", file);
  const int points = first_int(c, "POINT", "USED", file);
  if (points < 0) throw C3dError(file, 0, "POINT:USED is negative");
  if (points != r.u16(2, "the header")) throw C3dError(file, 0, "POINT:USED differs from the header's point count");
  if (points > 0) c.point_labels = required(c, "POINT", "LABELS", file).strings();
  c.point_labels.resize(static_cast<std::size_t>(points));
  if (const C3dParameter* u = c.find("POINT", "UNITS")) c.point_units = u->strings().empty() ? "" : u->strings()[0];
  const int channels = first_int(c, "ANALOG", "USED", file);
  if (channels < 0) throw C3dError(file, 0, "ANALOG:USED is negative");
  if (channels * c.analog_per_frame != r.u16(4, "the header")) {
    throw C3dError(file, 0, "ANALOG:USED times the samples per frame differs from the header's analog count");
  }
  if (channels > 0) {
    c.analog_labels = required(c, "ANALOG", "LABELS", file).strings();
    c.analog_units = required(c, "ANALOG", "UNITS", file).strings();
  }
  c.analog_labels.resize(static_cast<std::size_t>(channels));
  c.analog_units.resize(static_cast<std::size_t>(channels));
  c.plates = read_plates(c, file);
  const int data_start = first_int(c, "POINT", "DATA_START", file);
  if (data_start != r.u16(16, "the header")) throw C3dError(file, 0, "POINT:DATA_START differs from the header's");
  if (data_start < param_block + param_blocks) {
    throw C3dError(file, 0, "POINT:DATA_START (block " + std::to_string(data_start) + ") is inside the parameter section (blocks " +
                                std::to_string(param_block) + " to " + std::to_string(param_block + param_blocks - 1) + ")");
  }
  read_data(r, static_cast<std::size_t>(kC3dBlock) * static_cast<std::size_t>(data_start - 1), frames, &c);
  return c;
}

}  // namespace forcecap
