// The views file of walkthroughs (loadJsonViews, core/scene_desc.h): a list of cameras
// and/or a camera path, in radray's JSON format.
#include <algorithm>
#include <string>
#include <vector>

#include "core/json_camera.h"
#include "core/json_doc.h"

namespace radray {

using namespace json;  // the document, its accessors and the shared schema parts

std::vector<CameraDesc> loadJsonViews(const std::string& path, const CameraDesc& base) {
  SceneDesc desc;
  desc.path = path;
  Doc doc(path, readSceneFile(path), desc);
  const Json root = parseDocument(doc);
  Obj top(doc, root, "views file", "views file", {"views", "path"});
  std::vector<CameraDesc> views;
  if (const Json* v = top.take("views")) {
    if (!v->is_array()) doc.fail(*v, "'views' must be an array, got " + std::string(describeType(*v)));
    for (size_t i = 0; i < v->size(); ++i) {
      CameraDesc cam = base;
      cam.loc = doc.locate((*v)[i]);
      readCamera(doc, (*v)[i], cam);
      views.push_back(cam);
    }
  }
  if (const Json* p = top.take("path")) {
    // A camera path: eyes along a polyline, all looking at one target.
    Obj o(doc, *p, "path", "path", {"eyes", "target", "up", "count"});
    const Json* eyesV = o.take("eyes");
    const Json* targetV = o.take("target");
    const Json* countV = o.take("count");
    if (eyesV == nullptr || targetV == nullptr || countV == nullptr)
      doc.fail(*p, "'path' needs 'eyes', 'target' and 'count'");
    if (!eyesV->is_array() || eyesV->size() < 2)
      doc.fail(*eyesV, "'eyes' must be an array of at least 2 points");
    std::vector<DVec3> eyes;
    for (size_t i = 0; i < eyesV->size(); ++i) eyes.push_back(doc.readVec3((*eyesV)[i], "eyes"));
    const DVec3 target = doc.readVec3(*targetV, "target");
    const Json* upV = o.take("up");
    const DVec3 up = upV != nullptr ? doc.readVec3(*upV, "up") : DVec3(0, 1, 0);
    const int count = static_cast<int>(doc.readInteger(*countV, "count", 1, 100000));
    o.finish();
    for (int k = 0; k < count; ++k) {
      const double t = count == 1 ? 0.0 : double(k) / (count - 1) * (eyes.size() - 1);
      const size_t seg = std::min(static_cast<size_t>(t), eyes.size() - 2);
      const DVec3 eye = glm::mix(eyes[seg], eyes[seg + 1], t - double(seg));
      CameraDesc cam = base;
      cam.loc = doc.locate(*p);
      cam.toWorld = lookAtMatrix(eye, target, up);
      views.push_back(cam);
    }
  }
  top.finish();
  if (views.empty()) throw SceneError(SourceLoc{path}, "the views file names no view ('views' or 'path')");
  return views;
}

}  // namespace radray
