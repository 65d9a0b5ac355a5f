// The glTF 2.0 loader's meshes: accessors read bounds-checked, primitives triangulated,
// a mesh node's primitives as shapes (GltfReader members, core/gltf_reader.h).
#include "core/gltf_reader.h"

namespace radray::gltf {

GltfReader::View GltfReader::accessor(int index, const std::string& refPtr, std::initializer_list<int> types,
                                      const char* what) {
  if (index < 0 || static_cast<size_t>(index) >= mModel.accessors.size())
    fail(refPtr, fmt::format("accessor {} does not exist (the file has {})", index, mModel.accessors.size()));
  const tg::Accessor& a = mModel.accessors[index];
  const std::string ptr = "/accessors/" + std::to_string(index);
  if (std::find(types.begin(), types.end(), a.type) == types.end())
    fail(ptr + "/type", fmt::format("accessor {} has the wrong type for {}", index, what));
  if (a.sparse.isSparse) fail(ptr + "/sparse", "sparse accessors are not supported");
  if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= mModel.bufferViews.size())
    fail(ptr, fmt::format("accessor {} has no valid bufferView", index));
  const tg::BufferView& bv = mModel.bufferViews[a.bufferView];
  const std::string bvPtr = "/bufferViews/" + std::to_string(a.bufferView);
  if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= mModel.buffers.size())
    fail(bvPtr, fmt::format("bufferView {} has no valid buffer", a.bufferView));
  const tg::Buffer& buf = mModel.buffers[bv.buffer];
  const int compSize = tg::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  const int comps = tg::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  if (compSize <= 0 || comps <= 0)
    fail(ptr, fmt::format("accessor {} has an invalid componentType or type", index));
  const uint64_t elem = uint64_t(compSize) * uint64_t(comps);
  const uint64_t stride = bv.byteStride ? bv.byteStride : elem;
  if (stride < elem || stride > 252)
    fail(bvPtr + "/byteStride", "byteStride must be at least the accessor's element size and at most 252");
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)  // no wrap-around
    fail(bvPtr, fmt::format("bufferView {} (offset {}, length {}) runs past its buffer's {} bytes",
                            a.bufferView, bv.byteOffset, bv.byteLength, buf.data.size()));
  if (a.count > 0) {
    const bool tooMany = a.count > (uint64_t(1) << 32) || a.byteOffset > bv.byteLength;
    const uint64_t need = tooMany ? 0 : uint64_t(a.byteOffset) + stride * (uint64_t(a.count) - 1) + elem;
    if (tooMany || need > bv.byteLength)
      fail(ptr, fmt::format("accessor {} needs {} bytes, its bufferView has {}", index,
                            tooMany ? std::string("more") : std::to_string(need), bv.byteLength));
  }
  View v;
  v.data = buf.data.data() + bv.byteOffset + a.byteOffset;
  v.count = a.count;
  v.stride = stride;
  v.components = comps;
  v.componentType = a.componentType;
  v.normalized = a.normalized;
  return v;
}

double GltfReader::component(const View& v, size_t i, int c) {
  const unsigned char* p = v.data + i * v.stride;
  switch (v.componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p + 4 * c, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double x = p[c];
      return v.normalized ? x / 255.0 : x;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double x = static_cast<int8_t>(p[c]);
      return v.normalized ? std::max(x / 127.0, -1.0) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t x;
      std::memcpy(&x, p + 2 * c, 2);
      return v.normalized ? x / 65535.0 : x;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t x;
      std::memcpy(&x, p + 2 * c, 2);
      return v.normalized ? std::max(x / 32767.0, -1.0) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t x;
      std::memcpy(&x, p + 4 * c, 4);
      return x;
    }
    default:
      return 0.0;
  }
}

std::shared_ptr<const TriMesh> GltfReader::primitiveMesh(int meshIndex, size_t primIndex,
                                                         const std::string& ptr) {
  const auto key = std::make_pair(meshIndex, primIndex);
  auto it = mMeshCache.find(key);
  if (it != mMeshCache.end()) return it->second;
  const tg::Primitive& prim = mModel.meshes[meshIndex].primitives[primIndex];
  auto mesh = std::make_shared<TriMesh>();
  auto pos = prim.attributes.find("POSITION");
  if (pos == prim.attributes.end())
    fail(ptr + "/attributes", "a triangle primitive needs a POSITION attribute");
  const View p = accessor(pos->second, ptr + "/attributes/POSITION", {TINYGLTF_TYPE_VEC3}, "POSITION");
  if (p.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
    fail(ptr + "/attributes/POSITION", "POSITION must be float (KHR_mesh_quantization is not read)");
  mesh->positions.resize(p.count);
  for (size_t i = 0; i < p.count; ++i) {
    for (int c = 0; c < 3; ++c) mesh->positions[i][c] = float(component(p, i, c));
    if (!isFinite(mesh->positions[i]))
      fail(ptr + "/attributes/POSITION",
           fmt::format("vertex {} of accessor {} is not finite", i, pos->second));
  }
  if (auto nrm = prim.attributes.find("NORMAL"); nrm != prim.attributes.end()) {
    const View n = accessor(nrm->second, ptr + "/attributes/NORMAL", {TINYGLTF_TYPE_VEC3}, "NORMAL");
    if (n.count != p.count) fail(ptr + "/attributes/NORMAL", "NORMAL and POSITION have different counts");
    mesh->normals.resize(n.count);
    for (size_t i = 0; i < n.count; ++i) {
      Vec3 v(float(component(n, i, 0)), float(component(n, i, 1)), float(component(n, i, 2)));
      const float l = glm::length(v);
      mesh->normals[i] = l > 0.0f && std::isfinite(l) ? v / l : Vec3(0.0f);
    }
  }
  if (auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end()) {
    const View t = accessor(uv->second, ptr + "/attributes/TEXCOORD_0", {TINYGLTF_TYPE_VEC2}, "TEXCOORD_0");
    if (t.count != p.count)
      fail(ptr + "/attributes/TEXCOORD_0", "TEXCOORD_0 and POSITION have different counts");
    mesh->uvs.resize(t.count);
    for (size_t i = 0; i < t.count; ++i) {
      mesh->uvs[i] = Vec2(float(component(t, i, 0)), float(component(t, i, 1)));
      if (!std::isfinite(mesh->uvs[i].x) || !std::isfinite(mesh->uvs[i].y))
        fail(ptr + "/attributes/TEXCOORD_0", fmt::format("texture coordinate {} is not finite", i));
    }
  }
  std::vector<uint32_t> idx;
  if (prim.indices >= 0) {
    const View v = accessor(prim.indices, ptr + "/indices", {TINYGLTF_TYPE_SCALAR}, "indices");
    if (v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      fail(ptr + "/indices", "indices must be unsigned bytes, shorts or ints");
    idx.resize(v.count);
    for (size_t i = 0; i < v.count; ++i) {
      const double x = component(View{v.data, v.count, v.stride, 1, v.componentType, false}, i, 0);
      if (x >= double(p.count))
        fail(ptr + "/indices",
             fmt::format("index {} at position {} is out of range ({} vertices)", x, i, p.count));
      idx[i] = static_cast<uint32_t>(x);
    }
  } else {
    idx.resize(p.count);
    for (size_t i = 0; i < p.count; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (idx.size() % 3 != 0)
      warn(ptr, fmt::format("{} indices are not a multiple of 3: the last {} are ignored", idx.size(),
                            idx.size() % 3));
    for (size_t i = 0; i + 2 < idx.size(); i += 3) mesh->indices.emplace_back(idx[i], idx[i + 1], idx[i + 2]);
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 0; i + 2 < idx.size(); ++i)
      mesh->indices.push_back(i % 2 == 0 ? UVec3(idx[i], idx[i + 1], idx[i + 2])
                                         : UVec3(idx[i + 1], idx[i], idx[i + 2]));
  } else {  // TRIANGLE_FAN
    for (size_t i = 1; i + 1 < idx.size(); ++i) mesh->indices.emplace_back(idx[0], idx[i], idx[i + 1]);
  }
  mMeshCache[key] = mesh;
  return mesh;
}

void GltfReader::readMesh(const tg::Node& node, int meshIndex, const DMat4& world,
                          const std::string& nodePtr) {
  if (static_cast<size_t>(meshIndex) >= mModel.meshes.size())
    fail(nodePtr + "/mesh",
         fmt::format("mesh {} does not exist (the file has {})", meshIndex, mModel.meshes.size()));
  const tg::Mesh& m = mModel.meshes[meshIndex];
  for (size_t j = 0; j < m.primitives.size(); ++j) {
    const tg::Primitive& prim = m.primitives[j];
    const std::string ptr = fmt::format("/meshes/{}/primitives/{}", meshIndex, j);
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      static const char* kModes[] = {"points", "lines", "line loop", "line strip"};
      warn(ptr + "/mode", fmt::format("primitive mode {} ({}) is not a surface: skipped", mode,
                                      mode >= 0 && mode < 4 ? kModes[mode] : "unknown"));
      continue;
    }
    if (!prim.targets.empty())
      warnOnce("morph", ptr + "/targets", "morph targets are not read: meshes keep their base shape");
    ShapeDesc s;
    s.loc = at(ptr);
    s.id = (node.name.empty() ? nodePtr.substr(1) : node.name) +
           (m.primitives.size() > 1 ? std::string("/").append(std::to_string(j)) : std::string());
    s.toWorld = world;
    s.mesh = primitiveMesh(meshIndex, j, ptr);
    if (s.mesh->indices.empty()) {
      warn(ptr, "primitive has no triangles: skipped");
      continue;
    }
    const int mat = material(prim.material, ptr + "/material");
    s.material = mat;
    const Emission& e = mEmission[mat];
    if (e.radiance) {
      s.emission = e.radiance;
      s.emissionMap = e.map;
      s.emitTwoSided = e.twoSided;
      if (e.map.present() && !s.mesh->hasUvs()) {
        warn(ptr, "emissiveTexture needs TEXCOORD_0, which the primitive lacks: the emissive factor is used");
        s.emissionMap = TextureDesc{};
      }
    }
    if (mDesc.materials[mat].hasMaps() && !s.mesh->hasUvs()) {
      warn(ptr, "the material's textures need TEXCOORD_0, which the primitive lacks: they are dropped");
      const int plain = plainCopy(mat);
      s.material = plain;
    }
    mDesc.shapes.push_back(std::move(s));
  }
}

}  // namespace radray::gltf
