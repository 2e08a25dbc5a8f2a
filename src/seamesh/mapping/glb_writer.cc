// The only file that includes tinygltf. Images are encoded with OpenCV, so
// tinygltf's stb_image is not needed.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <fmt/format.h>

#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/provenance.h"
#include "seamesh/mapping/mesh_writers.h"

namespace seamesh {

namespace {

class GlbBuilder {
 public:
  tinygltf::Model model;
  GlbBuilder() {
    model.buffers.emplace_back();
    model.asset.version = "2.0";
    model.asset.generator = generator_name();
  }
  // Appends bytes to the single buffer (4-byte aligned), returns a bufferView.
  int add_view(const void* data, size_t bytes, int target) {
    auto& buf = model.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = buf.size();
    v.byteLength = bytes;
    if (target) v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size()) - 1;
  }
  int add_vec3(const std::vector<float>& xyz, bool minmax) {
    tinygltf::Accessor a;
    a.bufferView = add_view(xyz.data(), xyz.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC3;
    a.count = xyz.size() / 3;
    if (minmax) {
      std::vector<double> mn(3, std::numeric_limits<double>::infinity()), mx(3, -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < xyz.size(); ++i) {
        mn[i % 3] = std::min<double>(mn[i % 3], xyz[i]);
        mx[i % 3] = std::max<double>(mx[i % 3], xyz[i]);
      }
      a.minValues = mn;
      a.maxValues = mx;
    }
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }
  int add_vec2(const std::vector<float>& uv) {
    tinygltf::Accessor a;
    a.bufferView = add_view(uv.data(), uv.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC2;
    a.count = uv.size() / 2;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }
  int add_indices(const std::vector<uint32_t>& idx) {
    tinygltf::Accessor a;
    a.bufferView = add_view(idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.type = TINYGLTF_TYPE_SCALAR;
    a.count = idx.size();
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }
  int add_unlit_material(const std::string& name, int texture, const std::array<double, 3>& rgb) {
    tinygltf::Material m;
    m.name = name;
    m.pbrMetallicRoughness.baseColorFactor = {rgb[0], rgb[1], rgb[2], 1.0};
    m.pbrMetallicRoughness.metallicFactor = 0.0;
    m.pbrMetallicRoughness.roughnessFactor = 1.0;
    if (texture >= 0) m.pbrMetallicRoughness.baseColorTexture.index = texture;
    m.doubleSided = true;  // mapped surfaces are seen from both sides
    m.extensions["KHR_materials_unlit"] = tinygltf::Value(tinygltf::Value::Object());
    model.materials.push_back(m);
    return static_cast<int>(model.materials.size()) - 1;
  }
};

bool load_image_cv(tinygltf::Image* image, const int, std::string* err, std::string*, int, int,
                   const unsigned char* bytes, int size, void*) {
  cv::Mat img = cv::imdecode(cv::Mat(1, size, CV_8UC1, const_cast<unsigned char*>(bytes)), cv::IMREAD_COLOR);
  if (img.empty()) {
    if (err) *err += "cannot decode an embedded image\n";
    return false;
  }
  image->width = img.cols;
  image->height = img.rows;
  image->component = 3;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(img.data, img.data + img.total() * img.elemSize());
  return true;
}

}  // namespace

void write_glb(const std::string& path, const TexturedMesh& mesh, const GlbOptions& options) {
  const size_t nv = mesh.positions.size();
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<size_t>(f[k]) >= nv)
        throw Error(fmt::format("write_glb {}: face index {} out of range ({} vertices)", path, f[k], nv));
  GlbBuilder b;
  tinygltf::Mesh gmesh;
  gmesh.name = "map";
  if (mesh.has_texture()) {
    tinygltf::Sampler s;
    s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    b.model.samplers.push_back(s);
    for (size_t page = 0; page < mesh.pages.size(); ++page) {
      // Faces of this page, unrolled: glTF has one UV per vertex and ours are per face corner.
      std::vector<float> xyz, uv;
      for (size_t i = 0; i < mesh.faces.size(); ++i) {
        if (mesh.face_page[i] != static_cast<int>(page)) continue;
        for (int k = 0; k < 3; ++k) {
          const auto& p = mesh.positions[mesh.faces[i][k]];
          xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
          uv.insert(uv.end(), {mesh.face_uvs[i][k].x(), mesh.face_uvs[i][k].y()});
        }
      }
      if (xyz.empty()) continue;
      std::vector<uchar> bytes;
      try {
        bytes = page_file_bytes(mesh, page);
      } catch (const Error& e) {
        throw IoError(fmt::format("write_glb {}: atlas page {}: {}", path, page, e.what()));
      }
      tinygltf::Image img;
      img.name = fmt::format("atlas{}", page);
      img.mimeType = mesh.atlas_encoding.mime_type();
      img.bufferView = b.add_view(bytes.data(), bytes.size(), 0);
      b.model.images.push_back(img);
      tinygltf::Texture tex;
      tex.sampler = 0;
      tex.source = static_cast<int>(b.model.images.size()) - 1;
      b.model.textures.push_back(tex);
      tinygltf::Primitive prim;
      prim.mode = TINYGLTF_MODE_TRIANGLES;
      prim.attributes["POSITION"] = b.add_vec3(xyz, true);
      prim.attributes["TEXCOORD_0"] = b.add_vec2(uv);
      prim.material = b.add_unlit_material(img.name, static_cast<int>(b.model.textures.size()) - 1, {1, 1, 1});
      gmesh.primitives.push_back(prim);
    }
  } else if (!mesh.faces.empty()) {
    std::vector<float> xyz, rgb;
    for (size_t i = 0; i < nv; ++i) {
      const auto& p = mesh.positions[i];
      xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
      // glTF vertex colours are linear; ours are sRGB bytes.
      for (int c = 0; c < 3; ++c) {
        const double s = (mesh.colors.size() == nv ? mesh.colors[i][c] : 200) / 255.0;
        rgb.push_back(static_cast<float>(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4)));
      }
    }
    std::vector<uint32_t> idx;
    for (const auto& f : mesh.faces) idx.insert(idx.end(), {uint32_t(f[0]), uint32_t(f[1]), uint32_t(f[2])});
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = b.add_vec3(xyz, true);
    prim.attributes["COLOR_0"] = b.add_vec3(rgb, false);
    prim.indices = b.add_indices(idx);
    prim.material = b.add_unlit_material("vertex_colours", -1, {1, 1, 1});
    gmesh.primitives.push_back(prim);
  }

  tinygltf::Node root;
  root.name = "seamesh_world_to_gltf";
  // diag(1, -1, -1): camera convention (y down, z forward) to glTF (y up, -z forward).
  root.matrix = {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1};
  if (!gmesh.primitives.empty()) {
    b.model.meshes.push_back(gmesh);
    tinygltf::Node n;
    n.name = "map";
    n.mesh = static_cast<int>(b.model.meshes.size()) - 1;
    b.model.nodes.push_back(n);
    root.children.push_back(static_cast<int>(b.model.nodes.size()) - 1);
  }
  if (options.trajectory_world.size() >= 2) {
    std::vector<float> xyz;
    for (const auto& p : options.trajectory_world)
      xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
    tinygltf::Mesh tm;
    tm.name = "trajectory";
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_LINE_STRIP;
    prim.attributes["POSITION"] = b.add_vec3(xyz, true);
    prim.material = b.add_unlit_material("trajectory", -1, options.trajectory_rgb);
    tm.primitives.push_back(prim);
    b.model.meshes.push_back(tm);
    tinygltf::Node n;
    n.name = "trajectory";
    n.mesh = static_cast<int>(b.model.meshes.size()) - 1;
    b.model.nodes.push_back(n);
    root.children.push_back(static_cast<int>(b.model.nodes.size()) - 1);
  }
  b.model.nodes.push_back(root);
  tinygltf::Scene scene;
  scene.name = "seamesh";
  scene.nodes.push_back(static_cast<int>(b.model.nodes.size()) - 1);
  b.model.scenes.push_back(scene);
  b.model.defaultScene = 0;
  if (!b.model.materials.empty()) b.model.extensionsUsed.push_back("KHR_materials_unlit");

  write_atomic_with(path, [&](const std::string& tmp) {
    tinygltf::TinyGLTF gltf;
    if (!gltf.WriteGltfSceneToFile(&b.model, tmp, /*embedImages=*/true, /*embedBuffers=*/true,
                                   /*prettyPrint=*/false, /*writeBinary=*/true))
      throw IoError(fmt::format("write_glb: tinygltf could not write {}", path));
  });
}

GlbInfo read_glb_info(const std::string& path) {
  tinygltf::TinyGLTF gltf;
  gltf.SetImageLoader(load_image_cv, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  if (!gltf.LoadBinaryFromFile(&model, &err, &warn, path))
    throw IoError(fmt::format("{}: not a loadable GLB: {}", path, err));
  GlbInfo info;
  info.meshes = static_cast<int>(model.meshes.size());
  info.images = static_cast<int>(model.images.size());
  info.textures = static_cast<int>(model.textures.size());
  info.materials = static_cast<int>(model.materials.size());
  for (const auto& m : model.meshes)
    for (const auto& p : m.primitives) {
      ++info.primitives;
      const auto it = p.attributes.find("POSITION");
      if (it == p.attributes.end()) continue;
      const size_t n = p.indices >= 0 ? model.accessors[p.indices].count : model.accessors[it->second].count;
      if (p.mode == TINYGLTF_MODE_TRIANGLES) info.triangles += n / 3;
      if (p.mode == TINYGLTF_MODE_LINE_STRIP) info.line_strip_points += n;
    }
  for (const auto& img : model.images) info.image_sizes.push_back({img.width, img.height});
  if (!model.scenes.empty() && !model.scenes[0].nodes.empty()) {
    const auto& root = model.nodes[model.scenes[0].nodes[0]];
    if (root.matrix.size() == 16)
      for (int i = 0; i < 16; ++i) info.root_matrix[i] = root.matrix[i];
  }
  return info;
}

}  // namespace seamesh
