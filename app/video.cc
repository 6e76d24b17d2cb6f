#include "app/video.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace forcecap::app {

std::vector<std::string> video_codecs(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".mp4") return {"avc1", "mp4v"};
  if (ext == ".webm") return {"VP80"};
  if (ext == ".avi") return {"MJPG"};
  return {};
}

const std::vector<BrowserVideoFormat>& browser_video_formats() {
  static const std::vector<BrowserVideoFormat> formats = {
      {"avc1", ".mp4", "video/mp4"}, {"VP80", ".webm", "video/webm"}, {"VP90", ".webm", "video/webm"}};
  return formats;
}

const BrowserVideoFormat* browser_video_format(const std::string& fourcc) {
  for (const BrowserVideoFormat& f : browser_video_formats())
    if (f.fourcc == fourcc) return &f;
  return nullptr;
}

BrowserVideoFormat first_browser_video_format(const std::filesystem::path& dir, const std::vector<std::string>& fourccs) {
  std::string tried, refused;
  for (const std::string& c : fourccs) {
    const BrowserVideoFormat* f = browser_video_format(c);
    if (!f) {
      refused += (refused.empty() ? "" : ", ") + c;
      continue;
    }
    const std::filesystem::path probe = dir / ("codec_probe.tmp" + f->extension);
    bool opens = false;
    try {
      VideoFile file(probe, 10, cv::Size(64, 48), f->fourcc);
      file.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(128, 128, 128)));
      file.close();
      opens = true;
    } catch (const std::runtime_error&) {
    }
    std::error_code ec;
    std::filesystem::remove(probe, ec);
    if (opens) return *f;
    tried += (tried.empty() ? "" : ", ") + c;
  }
  throw std::runtime_error("no video codec a browser plays: OpenCV's writer opened none of " +
                           (tried.empty() ? std::string("(none tried)") : tried) +
                           (refused.empty() ? "" : "; not played by browsers: " + refused));
}

VideoFile::VideoFile(const std::filesystem::path& path, double fps, cv::Size size, const std::string& fourcc)
    : path_(path), size_(size) {
  if (!(fps > 0 && fps <= 240)) {
    throw std::runtime_error(path.string() + ": frame rate " + std::to_string(fps) + " is outside (0, 240]");
  }
  const std::vector<std::string> codecs = fourcc.empty() ? video_codecs(path) : std::vector<std::string>{fourcc};
  if (codecs.empty()) {
    throw std::runtime_error(path.string() + ": no video codec for extension '" + path.extension().string() +
                             "' (use .mp4, .webm or .avi)");
  }
  std::string tried;
  for (const std::string& c : codecs) {
    if (c.size() != 4) throw std::runtime_error(path.string() + ": fourcc '" + c + "' is not four characters");
    if (writer_.open(path.string(), cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps, size) &&
        writer_.isOpened()) {
      fourcc_ = c;
      return;
    }
    tried += (tried.empty() ? "" : ", ") + c;
  }
  throw std::runtime_error(path.string() + ": OpenCV's video writer opened none of the codecs " + tried +
                           " (is OpenCV built with FFmpeg? .avi with MJPG needs no FFmpeg)");
}

void VideoFile::write(const cv::Mat& frame) {
  if (frame.size() != size_ || frame.type() != CV_8UC3) {
    throw std::invalid_argument(path_.string() + ": frame " + std::to_string(frames_) + " is " +
                                std::to_string(frame.cols) + " x " + std::to_string(frame.rows) +
                                " (8-bit BGR expected at " + std::to_string(size_.width) + " x " +
                                std::to_string(size_.height) + ")");
  }
  writer_.write(frame);
  ++frames_;
}

void VideoFile::close() { writer_.release(); }

std::vector<double> clip_times(const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                               const ClipOptions& options) {
  double first = 0, last = 0;
  if (!poses.empty()) {
    first = poses.front().t;
    last = poses.back().t;
  } else if (!truth.empty()) {
    first = truth.front().t;
    last = truth.back().t;
  } else {
    return {};
  }
  const double t0 = std::max(first, options.start_s);
  const double t1 = std::min(last, options.end_s);
  std::vector<double> times;
  if (!(options.fps > 0) || t1 < t0) return times;
  const long n = static_cast<long>(std::floor((t1 - t0) * options.fps + 1e-9)) + 1;
  times.reserve(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) times.push_back(t0 + static_cast<double>(i) / options.fps);
  return times;
}

VideoResult write_comparison_video(const std::filesystem::path& path, PoseComparisonScene& scene,
                                   OffscreenRenderer& renderer, const std::vector<TruthRecord>& truth,
                                   const std::vector<PoseRecord>& poses, const std::string& label,
                                   const ClipOptions& options, const std::function<void(int, int)>& progress) {
  const std::vector<double> times = clip_times(truth, poses, options);
  if (times.empty()) throw std::invalid_argument(path.string() + ": no frames in the requested span");
  // written beside the file under another name (the extension kept: it picks the container) and
  // renamed in at the end, so a failed render leaves no half video and an older one untouched
  const std::filesystem::path partial =
      path.parent_path() / (path.stem().string() + ".partial" + path.extension().string());
  std::unique_ptr<VideoFile> file;
  VideoResult result;
  const int total = static_cast<int>(times.size());
  try {
    for (int i = 0; i < total; ++i) {
      const double t = times[static_cast<std::size_t>(i)];
      const Eigen::VectorXd* q_true = truth.empty() ? nullptr : &truth[nearest_record(truth, t)].qpos;
      const Eigen::VectorXd* q_pose = poses.empty() ? nullptr : &poses[nearest_record(poses, t)].qpos;
      char caption[128];
      std::snprintf(caption, sizeof caption, "%s  t = %.2f s", label.c_str(), t);
      const cv::Mat image = scene.render(renderer, q_true, q_pose, caption);
      if (!file) {
        // H.264 and its 4:2:0 chroma want even sides: pad by a row or column of the image's edge
        result.size = cv::Size(image.cols + image.cols % 2, image.rows + image.rows % 2);
        file = std::make_unique<VideoFile>(partial, options.fps, result.size, options.fourcc);
        result.fourcc = file->fourcc();
      }
      cv::Mat frame = image;
      if (image.size() != result.size) {
        cv::copyMakeBorder(image, frame, 0, result.size.height - image.rows, 0, result.size.width - image.cols,
                           cv::BORDER_REPLICATE);
      }
      file->write(frame);
      if (progress) progress(i + 1, total);
    }
    file->close();
    std::filesystem::rename(partial, path);
  } catch (...) {
    file.reset();
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    throw;
  }
  result.frames = file->frames();
  return result;
}

}  // namespace forcecap::app
