// Image: a linear float image with named channels (see include/radray/image.h).
#include "radray/image.h"

#include <set>

#include "radray/error.h"

namespace radray {

Image::Image(int width, int height, std::vector<std::string> channelNames)
    : mWidth(width), mHeight(height), mNames(std::move(channelNames)) {
  if (width < 0 || height < 0) {
    throw Error("invalid image size " + std::to_string(width) + "x" + std::to_string(height));
  }
  // Names are the keys of channelIndex() and of EXR channels: each must be unique and non-empty.
  std::set<std::string> seen;
  for (const std::string& name : mNames) {
    if (name.empty()) throw Error("invalid image channel name: empty");
    if (!seen.insert(name).second) throw Error("duplicate image channel name '" + name + "'");
  }
  mData.assign(static_cast<size_t>(width) * static_cast<size_t>(height) * mNames.size(), 0.0f);
}

int Image::channelIndex(const std::string& name) const {
  for (size_t i = 0; i < mNames.size(); ++i) {
    if (mNames[i] == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace radray
