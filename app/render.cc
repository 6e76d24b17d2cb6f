#include "app/render.h"

#include <GL/osmesa.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/scene.h"

namespace forcecap::app {

namespace {

// MuJoCo reports renderer failures through a global handler that exits by default; while a call
// into the renderer runs, the handler throws instead
void throw_mujoco_error(const char* message) {
  throw std::runtime_error(std::string("MuJoCo renderer: ") + message);
}

class ScopedErrorHandler {
 public:
  ScopedErrorHandler() : previous_(mju_user_error) { mju_user_error = &throw_mujoco_error; }
  ~ScopedErrorHandler() { mju_user_error = previous_; }
  ScopedErrorHandler(const ScopedErrorHandler&) = delete;
  ScopedErrorHandler& operator=(const ScopedErrorHandler&) = delete;

 private:
  void (*previous_)(const char*);
};

std::string rgba(const std::array<double, 4>& c) {
  std::ostringstream s;
  s << "rgba=\"" << c[0] << ' ' << c[1] << ' ' << c[2] << ' ' << c[3] << '"';
  return s.str();
}

// a copy of the body subtree: names prefixed, every geom tinted, in its own geom group, and
// without collisions
std::string tinted_body(const std::string& body_xml, const std::string& prefix,
                        const std::array<double, 4>& tint, int group) {
  std::string xml = std::regex_replace(body_xml, std::regex("name=\""), "name=\"" + prefix);
  xml = std::regex_replace(xml, std::regex("rgba=\"[^\"]*\""), rgba(tint));
  xml = std::regex_replace(xml, std::regex("contype=\"[0-9]+\""), "contype=\"0\"");
  xml = std::regex_replace(xml, std::regex("conaffinity=\"[0-9]+\""), "conaffinity=\"0\"");
  return std::regex_replace(xml, std::regex("<geom "), "<geom group=\"" + std::to_string(group) + "\" ");
}

bool boards_known(const std::array<BoardPose, kNumBoards>& boards) {
  for (const BoardPose& b : boards) {
    if (b.x != 0 || b.y != 0 || b.yaw != 0) return true;
  }
  return false;
}

}  // namespace

struct OffscreenRenderer::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;  // the context's own colour buffer (RGBA)
  // MuJoCo's GL resources (textures, meshes, shadow map: most of a frame's cost on OSMesa) and
  // scene, kept for the model last rendered
  const mjModel* model = nullptr;
  std::array<int, 6> model_sizes{};
  bool have_context = false;
  mjrContext gl;
  mjvScene scene;

  void release() {
    if (have_context) {
      mjv_freeScene(&scene);
      mjr_freeContext(&gl);
    }
    have_context = false;
    model = nullptr;
  }
};

OffscreenRenderer::OffscreenRenderer(int width, int height)
    : impl_(std::make_unique<Impl>()), width_(width), height_(height) {
  if (width < 16 || height < 16 || width > 4096 || height > 4096) {
    throw std::runtime_error("offscreen renderer: size " + std::to_string(width) + " x " +
                             std::to_string(height) + " is outside 16..4096 px");
  }
  impl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (impl_->context == nullptr) {
    throw std::runtime_error("offscreen renderer: OSMesa could not create a GL context "
                             "(is libosmesa6 installed and working?)");
  }
  impl_->buffer.resize(static_cast<std::size_t>(width) * height * 4);
  if (!OSMesaMakeCurrent(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(impl_->context);
    throw std::runtime_error("offscreen renderer: OSMesa could not make its context current");
  }
}

OffscreenRenderer::~OffscreenRenderer() {
  if (impl_ && impl_->context) {
    if (OSMesaMakeCurrent(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, width_, height_)) {
      impl_->release();
    }
    OSMesaDestroyContext(impl_->context);
  }
}

cv::Mat OffscreenRenderer::render(const mjModel* m, mjData* d, const RenderCamera& camera,
                                  const mjvOption* option) {
  if (!OSMesaMakeCurrent(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, width_, height_)) {
    throw std::runtime_error("offscreen renderer: OSMesa could not make its context current");
  }
  ScopedErrorHandler handler;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);

  // the GL resources of the last model are reused while the model (pointer and sizes) is the same
  const std::array<int, 6> sizes = {m->ngeom, m->nmesh, m->ntex, m->nmat, m->nskin, m->nlight};
  if (impl_->have_context && (impl_->model != m || impl_->model_sizes != sizes)) impl_->release();
  if (!impl_->have_context) {
    // the context's offscreen buffer takes its size from the model: size it to this renderer
    mjModel* sized = mj_copyModel(nullptr, m);
    if (sized == nullptr) throw std::runtime_error("offscreen renderer: could not copy the model");
    sized->vis.global.offwidth = width_;
    sized->vis.global.offheight = height_;
    mjr_defaultContext(&impl_->gl);
    mjv_defaultScene(&impl_->scene);
    try {
      mjr_makeContext(sized, &impl_->gl, mjFONTSCALE_100);
    } catch (...) {
      mj_deleteModel(sized);
      mjr_freeContext(&impl_->gl);
      throw;
    }
    mj_deleteModel(sized);
    impl_->have_context = true;
    impl_->model = m;
    impl_->model_sizes = sizes;
    try {
      mjr_setBuffer(mjFB_OFFSCREEN, &impl_->gl);
      if (impl_->gl.offWidth < width_ || impl_->gl.offHeight < height_) {
        throw std::runtime_error("offscreen renderer: GL offscreen buffer is smaller than requested");
      }
      mjv_makeScene(m, &impl_->scene, 4 * m->ngeom + 100);
    } catch (...) {
      mjr_freeContext(&impl_->gl);
      impl_->have_context = false;
      impl_->model = nullptr;
      throw;
    }
  }
  cv::Mat rgb(height_, width_, CV_8UC3);
  try {
    mjr_setBuffer(mjFB_OFFSCREEN, &impl_->gl);
    mjvOption defaults;
    mjv_defaultOption(&defaults);
    mjvCamera cam;
    mjv_defaultCamera(&cam);
    cam.type = mjCAMERA_FREE;
    for (int i = 0; i < 3; ++i) cam.lookat[i] = camera.lookat[i];
    cam.distance = camera.distance;
    cam.azimuth = camera.azimuth;
    cam.elevation = camera.elevation;
    mjv_updateScene(m, d, option ? option : &defaults, nullptr, &cam, mjCAT_ALL, &impl_->scene);
    impl_->scene.flags[mjRND_SHADOW] = shadows_ ? 1 : 0;
    const mjrRect viewport = {0, 0, width_, height_};
    mjr_render(viewport, &impl_->scene, &impl_->gl);
    mjr_readPixels(rgb.data, nullptr, viewport, &impl_->gl);
  } catch (...) {
    impl_->release();
    throw;
  }

  // GL rows run bottom-up and RGB; images run top-down and BGR
  cv::Mat bgr;
  cv::flip(rgb, rgb, 0);
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

std::vector<unsigned char> encode_png(const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    throw std::runtime_error("encode_png: OpenCV could not encode the image");
  }
  return bytes;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  const std::vector<unsigned char> bytes = encode_png(image);
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path.string() + ": cannot open for writing");
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error(path.string() + ": write failed");
}

std::string comparison_mjcf(const Humanoid& humanoid, const std::array<BoardPose, kNumBoards>& boards,
                            const std::array<double, 4>& truth_tint) {
  std::ostringstream xml;
  xml << "<mujoco model=\"forcecap_comparison\">\n"
      << "  <compiler angle=\"radian\"/>\n"
      << "  <visual>\n"
      << "    <headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.45 0.45 0.45\" specular=\"0.1 0.1 0.1\"/>\n"
      << "    <quality shadowsize=\"2048\"/>\n"
      << "  </visual>\n"
      << "  <asset>\n"
      << "    <texture type=\"skybox\" builtin=\"gradient\" rgb1=\"0.88 0.92 0.96\" rgb2=\"0.62 0.7 0.8\""
         " width=\"64\" height=\"64\"/>\n"
      << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.93 0.93 0.93\""
         " rgb2=\"0.83 0.85 0.88\" width=\"256\" height=\"256\"/>\n"
      << "    <material name=\"grid\" texture=\"grid\" texrepeat=\"10 10\" reflectance=\"0\"/>\n"
      << "  </asset>\n"
      << "  <worldbody>\n"
      << "    <light pos=\"2 -1.5 4\" dir=\"-0.45 0.3 -1\" directional=\"true\" castshadow=\"true\""
         " diffuse=\"0.5 0.5 0.5\"/>\n"
      << "    <geom name=\"floor\" type=\"plane\" size=\"6 6 0.1\" material=\"grid\" contype=\"0\""
         " conaffinity=\"0\"/>\n";
  if (boards_known(boards)) {
    xml << std::regex_replace(boards_mjcf(boards), std::regex("contype=\"1\" conaffinity=\"1\""),
                              "contype=\"0\" conaffinity=\"0\"");
  }
  xml << tinted_body(humanoid.body_xml, "", truth_tint, kTruthGroup)
      << tinted_body(humanoid.body_xml, "recon_", kPoseTint, kPoseGroup) << "  </worldbody>\n"
      << "</mujoco>\n";
  return xml.str();
}

PoseComparisonScene::PoseComparisonScene(const Subject& subject,
                                         const std::vector<std::string>& qpos_names_in,
                                         const std::array<BoardPose, kNumBoards>& boards) {
  const Humanoid humanoid = make_humanoid(subject);
  const std::vector<std::string> expected = qpos_names(humanoid);
  if (qpos_names_in != expected) {
    throw std::invalid_argument("pose columns do not match the humanoid: expected " +
                                std::to_string(expected.size()) + " qpos columns starting root_x, got " +
                                std::to_string(qpos_names_in.size()));
  }
  height_ = subject.height;
  mjcf_ = comparison_mjcf(humanoid, boards, kTruthTint);
  ModelPtr model = compile_mjcf(mjcf_);
  body_nq_ = static_cast<int>(expected.size());
  if (model->nq != 2 * body_nq_) {
    throw std::runtime_error("comparison scene: compiled " + std::to_string(model->nq) +
                             " qpos values, expected " + std::to_string(2 * body_nq_));
  }
  model_ = model.release();
  data_ = mj_makeData(model_);
}

PoseComparisonScene::~PoseComparisonScene() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

cv::Mat PoseComparisonScene::render(OffscreenRenderer& renderer, const Eigen::VectorXd* truth,
                                    const Eigen::VectorXd* pose, const std::string& caption) {
  auto check = [&](const Eigen::VectorXd& q, const char* what) {
    if (q.size() != body_nq_) {
      throw std::invalid_argument(std::string(what) + " qpos has " + std::to_string(q.size()) +
                                  " values, the body has " + std::to_string(body_nq_));
    }
  };
  if (!truth && !pose) throw std::invalid_argument("comparison scene: neither a true nor a reconstructed pose");
  if (truth) check(*truth, "true");
  if (pose) check(*pose, "reconstructed");
  // a body that is not given stays on the other one (and hidden)
  const Eigen::VectorXd& first = truth ? *truth : *pose;
  const Eigen::VectorXd& second = pose ? *pose : *truth;
  for (int i = 0; i < body_nq_; ++i) {
    data_->qpos[i] = first(i);
    data_->qpos[body_nq_ + i] = second(i);
  }
  RenderCamera camera;
  camera.lookat = Eigen::Vector3d(first(0), first(1), 0.5 * height_);
  camera.distance = 1.65 * height_;

  struct Panel {
    const char* name;
    bool truth, pose;
  };
  std::vector<Panel> panels;
  if (truth) panels.push_back({"truth", true, false});
  if (pose) panels.push_back({"reconstructed", false, true});
  if (truth && pose) panels.push_back({"overlay", true, true});
  std::vector<cv::Mat> images;
  for (const Panel& p : panels) {
    mjvOption option;
    mjv_defaultOption(&option);
    for (int g = 0; g < mjNGROUP; ++g) option.sitegroup[g] = 0;
    option.geomgroup[kTruthGroup] = p.truth;
    option.geomgroup[kPoseGroup] = p.pose;
    cv::Mat image = renderer.render(model_, data_, camera, &option);
    cv::putText(image, p.name, cv::Point(8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(40, 40, 40), 1,
                cv::LINE_AA);
    images.push_back(image);
  }
  cv::Mat out;
  cv::hconcat(images, out);
  // across the whole picture, not one panel: a long scenario name cut the time off at the
  // first panel's edge
  cv::putText(out, caption, cv::Point(8, out.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(40, 40, 40), 1,
              cv::LINE_AA);
  return out;
}

}  // namespace forcecap::app
