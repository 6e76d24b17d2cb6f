// The codec of a video file read from its container, independently of OpenCV: an MP4's first
// sample entry (the stsd box: "avc1", "mp4v", "vp09", ...) or a WebM's (Matroska) first CodecID
// element ("V_VP8", "V_VP9"). Empty when neither is found.
#pragma once

#include <string>

namespace forcecap::testing {

inline std::string container_codec(const std::string& bytes) {
  // MP4: boxes of [size 4][type 4]; stsd holds [version+flags 4][count 4], then the first
  // entry [size 4][format 4]
  if (bytes.size() > 8 && bytes.compare(4, 4, "ftyp") == 0) {
    const std::size_t stsd = bytes.find("stsd");
    if (stsd == std::string::npos || stsd + 20 > bytes.size()) return "";
    return bytes.substr(stsd + 16, 4);
  }
  // WebM: the EBML magic 1A 45 DF A3, then elements; CodecID is ID 0x86 with a one-byte size
  // (0x80 | n) and the n characters
  if (bytes.size() > 4 && bytes.compare(0, 4, "\x1a\x45\xdf\xa3") == 0) {
    for (std::size_t i = bytes.find('\x86'); i != std::string::npos && i + 2 < bytes.size();
         i = bytes.find('\x86', i + 1)) {
      const auto size = static_cast<unsigned char>(bytes[i + 1]);
      if ((size & 0x80) == 0) continue;
      const std::size_t n = size & 0x7f;
      if (i + 2 + n <= bytes.size() && bytes.compare(i + 2, 2, "V_") == 0) return bytes.substr(i + 2, n);
    }
  }
  return "";
}

}  // namespace forcecap::testing
