#include "recon/body/mjcf.h"

#include <array>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace forcecap {

namespace {

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

}  // namespace

mjModel* compile_mjcf(const std::string& xml, const char* name, std::string* error) {
  // the VFS holds thousands of names: keep it off the stack
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error(std::string("MJCF '") + name + "': cannot create the in-memory file");
  }
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  std::array<char, 1024> message{};
  mjModel* m = nullptr;
  {
    const std::lock_guard<std::mutex> lock(load_mutex());
    m = mj_loadXML(name, vfs.get(), message.data(), static_cast<int>(message.size()));
  }
  if (m == nullptr && error != nullptr) *error = message.data();
  return m;
}

}  // namespace forcecap
