// Videos of a session's bodies: MuJoCo's renderer on OSMesa (app/render.h), one frame per output
// time, written through OpenCV's VideoWriter.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "app/render.h"
#include "recon/contract/samples.h"

namespace forcecap::app {

// The codecs tried for a file, by its extension, first the one wanted. Debian's OpenCV 4.6 writes
// through FFmpeg: .mp4 gets H.264 ("avc1", through libx264: what browsers play), else MPEG-4
// part 2 ("mp4v", which most players but no browser play); .webm VP8 ("VP80"); .avi Motion JPEG
// ("MJPG", OpenCV's own writer, no FFmpeg needed). Any other extension has none.
std::vector<std::string> video_codecs(const std::filesystem::path& path);

// A codec that current browsers play in <video> (Chrome, Firefox, Safari, Edge), its container's
// extension and MIME type.
struct BrowserVideoFormat {
  std::string fourcc;
  std::string extension;  // with the dot
  std::string mime;
};
// Every one forcecap writes, in the order it prefers them: H.264 ("avc1") in MP4, VP8 ("VP80")
// and VP9 ("VP90") in WebM. MPEG-4 part 2 ("mp4v") is not one: no browser plays it.
const std::vector<BrowserVideoFormat>& browser_video_formats();
// The browser_video_formats() entry of a fourcc; nullptr for any other (mp4v, MJPG, ...).
const BrowserVideoFormat* browser_video_format(const std::string& fourcc);
// The first of `fourccs` that is a browser format and that OpenCV's writer opens here (probed by
// writing a small file in `dir`, removed again). Throws std::runtime_error naming the codecs
// tried, and which are not browser formats, when none is left.
BrowserVideoFormat first_browser_video_format(const std::filesystem::path& dir, const std::vector<std::string>& fourccs);

// An open video file of a fixed frame size.
class VideoFile {
 public:
  // Opens path with the first of video_codecs(path) that OpenCV's writer accepts (the fourcc
  // argument, when not empty, is the only one tried). Throws std::runtime_error naming the file
  // and the codecs tried when none opens, or the extension has none.
  VideoFile(const std::filesystem::path& path, double fps, cv::Size size, const std::string& fourcc = "");
  // Appends one BGR frame of the file's size. Throws std::invalid_argument otherwise.
  void write(const cv::Mat& frame);
  // Finishes the file (the destructor does it too).
  void close();
  const std::string& fourcc() const { return fourcc_; }
  int frames() const { return frames_; }

 private:
  std::filesystem::path path_;
  cv::VideoWriter writer_;
  cv::Size size_;
  std::string fourcc_;
  int frames_ = 0;
};

// Which span of a session a video covers, and how densely.
struct ClipOptions {
  double start_s = -1e300;  // clipped to the session's first frame
  double end_s = 1e300;     // clipped to its last
  double fps = 25;          // output frames per second of session time
  std::string fourcc;       // the only codec to try; empty: video_codecs(path) in order
};

// Output times t0, t0 + 1/fps, ... up to the end of the span of the given records (poses when
// there are any, else truth) inside [start_s, end_s]. Empty when the span is empty.
std::vector<double> clip_times(const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                               const ClipOptions& options);

// Index of the record nearest in time to t (0 for an empty list). Records are in time order.
template <typename Record>
std::size_t nearest_record(const std::vector<Record>& records, double t) {
  std::size_t lo = 0, hi = records.size();
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (records[mid].t <= t ? lo : hi) = mid;
  }
  if (lo + 1 < records.size() && records[lo + 1].t - t < t - records[lo].t) ++lo;
  return lo;
}

// Renders scene.render's panels (truth and/or reconstruction, nearest in time) at every output
// time into path, with "label  t = ... s" as caption; progress(done, total) is called after each
// frame when given. Returns the codec used and the frame count. Throws std::invalid_argument when
// there are no frames in the span, std::runtime_error as VideoFile does.
struct VideoResult {
  std::string fourcc;
  int frames = 0;
  cv::Size size;
};
VideoResult write_comparison_video(const std::filesystem::path& path, PoseComparisonScene& scene,
                                   OffscreenRenderer& renderer, const std::vector<TruthRecord>& truth,
                                   const std::vector<PoseRecord>& poses, const std::string& label,
                                   const ClipOptions& options,
                                   const std::function<void(int, int)>& progress = nullptr);

}  // namespace forcecap::app
