// The Python module `radray` (docs/python.md): the stage API (radray/session.h) and the
// scene builder (radray/scene_builder.h) over pybind11. Images are numpy arrays that
// view the rendered buffer (no copy); long calls release the GIL and run on a worker
// thread while the calling thread watches for KeyboardInterrupt.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "radray/radray.h"
#include "radray/scene_builder.h"
#include "radray/session.h"

namespace py = pybind11;
using namespace radray;

namespace {

/// A rendered frame as Python sees it: the image (its buffer is what numpy views),
/// the render's statistics and whether a cancel cut it short.
struct PyImage {
  Image image;
  RunStats stats;
  bool partial = false;
};

template <class E>
E enumArg(const std::string& what, const py::handle& v) {
  return parseName<E>(what, py::cast<std::string>(v));
}

std::array<double, 3> vec3Arg(const char* what, const py::handle& v) {
  const auto a = py::cast<std::vector<double>>(v);
  if (a.size() != 3)
    throw py::value_error(std::string(what) + " must have 3 numbers, got " + std::to_string(a.size()));
  return {a[0], a[1], a[2]};
}

Rgb3 rgbArg(const char* what, const py::handle& v) {
  if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) {
    const float x = py::cast<float>(v);
    return {x, x, x};
  }
  const auto a = py::cast<std::vector<float>>(v);
  if (a.size() != 3)
    throw py::value_error(std::string(what) + " must be a number or 3 numbers, got " +
                          std::to_string(a.size()));
  return {a[0], a[1], a[2]};
}

Matrix4 matrixArg(const char* what, const py::handle& v) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
  if (!a || a.size() != 16)
    throw py::value_error(std::string(what) + " must be a 4x4 matrix (row-major, 16 numbers)");
  Matrix4 m{};
  std::copy(a.data(), a.data() + 16, m.begin());
  return m;
}

/// kwargs -> SessionOptions; an unknown keyword is a TypeError listing the valid ones.
SessionOptions sessionOptions(const py::kwargs& kw) {
  static const std::vector<std::string> kKeys = {"method",
                                                 "width",
                                                 "height",
                                                 "spp",
                                                 "seed",
                                                 "threads",
                                                 "mirror_depth",
                                                 "path_depth",
                                                 "adaptive_error",
                                                 "solver",
                                                 "elements",
                                                 "tolerance",
                                                 "mirror_bounces",
                                                 "shadow_constraints",
                                                 "link_budget",
                                                 "link_epsilon",
                                                 "memory_limit",
                                                 "keep_solver_state",
                                                 "solution",
                                                 "gather",
                                                 "vertex_gather",
                                                 "local_gather",
                                                 "lamp_samples",
                                                 "closed_form_lamps",
                                                 "vertex_gather_file",
                                                 "shading",
                                                 "mesh_lines",
                                                 "mesh_edges"};
  SessionOptions o;
  for (const auto& [k, v] : kw) {
    const std::string key = py::cast<std::string>(k);
    if (v.is_none()) continue;
    if (key == "method")
      o.method = enumArg<RenderMethod>("method", v);
    else if (key == "width")
      o.width = py::cast<int>(v);
    else if (key == "height")
      o.height = py::cast<int>(v);
    else if (key == "spp")
      o.spp = py::cast<int>(v);
    else if (key == "seed")
      o.seed = py::cast<uint64_t>(v);
    else if (key == "threads")
      o.threads = py::cast<int>(v);
    else if (key == "mirror_depth")
      o.mirrorDepth = py::cast<int>(v);
    else if (key == "path_depth") {
      const int d = py::cast<int>(v);
      if (d < 0)
        o.pathUnlimited = true;
      else
        o.pathDepth = d;
    } else if (key == "adaptive_error")
      o.adaptiveError = py::cast<float>(v);
    else if (key == "solver")
      o.radiosity.solver = enumArg<SolverKind>("solver", v);
    else if (key == "elements")
      o.radiosity.elements = py::cast<int>(v);
    else if (key == "tolerance")
      o.radiosity.tolerance = py::cast<double>(v);
    else if (key == "mirror_bounces")
      o.radiosity.mirrorBounces = py::cast<int>(v);
    else if (key == "mirror_passes")
      o.radiosity.mirrorPasses = py::cast<int>(v);
    else if (key == "shadow_constraints")
      o.radiosity.shadowConstraints = py::cast<bool>(v);
    else if (key == "link_budget")
      o.radiosity.linkBudget = py::cast<uint64_t>(v);
    else if (key == "link_epsilon")
      o.radiosity.linkEpsilon = py::cast<double>(v);
    else if (key == "memory_limit")
      o.radiosity.memoryLimit = py::cast<uint64_t>(v);
    else if (key == "keep_solver_state")
      o.radiosity.keepSolverState = py::cast<bool>(v);
    else if (key == "solution")
      o.radiosity.solutionFile = py::cast<std::string>(v);
    else if (key == "gather")
      o.hybrid.gather = py::cast<int>(v);
    else if (key == "vertex_gather")
      o.hybrid.vertexGather = py::cast<int>(v);
    else if (key == "local_gather")
      o.hybrid.localGather = py::cast<int>(v);
    else if (key == "lamp_samples")
      o.hybrid.lampSamples = py::cast<int>(v);
    else if (key == "closed_form_lamps")
      o.hybrid.closedFormLamps = py::cast<bool>(v);
    else if (key == "vertex_gather_file")
      o.hybrid.vertexGatherFile = py::cast<std::string>(v);
    else if (key == "shading")
      o.display.shading = enumArg<ShadingMode>("shading", v);
    else if (key == "mesh_lines")
      o.display.meshLines = py::cast<float>(v);
    else if (key == "mesh_edges")
      o.display.meshEdges = enumArg<MeshEdges>("mesh edges", v);
    else {
      std::string valid;
      for (const auto& k2 : kKeys) valid += (valid.empty() ? "" : ", ") + k2;
      throw py::type_error("unknown option '" + key + "'; valid options: " + valid);
    }
  }
  return o;
}

/// Runs `work` on a worker thread with the GIL released; the calling thread wakes every
/// 50 ms to run Python's signal handlers. A KeyboardInterrupt (or any exception a
/// handler raises) cancels `token`, waits for the worker and is re-raised.
template <class R>
R runInterruptible(const CancelToken& token, const std::function<R()>& work) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  std::optional<R> result;
  std::exception_ptr error;
  std::thread worker([&] {
    try {
      result.emplace(work());
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m);
    done = true;
    cv.notify_all();
  });
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::unique_lock<std::mutex> lock(m);
    while (!done) {
      cv.wait_for(lock, std::chrono::milliseconds(50));
      if (done || interrupted) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) {
          interrupted = true;
          token.cancel();
        }
      }
      lock.lock();
    }
  }
  worker.join();
  if (interrupted) {
    token.reset();  // the interrupt set it, not the caller
    throw py::error_already_set();
  }
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

/// A Session with its token and Python progress callable. The callable runs with the
/// GIL on the thread doing the work; an exception it raises cancels the work and is
/// raised to the caller.
struct PySession {
  std::unique_ptr<Session> session;
  CancelToken token;
  py::object progress = py::none();
  std::mutex callbackMutex;
  std::exception_ptr callbackError;

  explicit PySession(Session s)
      : session(std::make_unique<Session>(std::move(s))), token(session->cancelToken()) {
    session->setProgress([this](const Progress& p) { onProgress(p); });
  }

  void onProgress(const Progress& p) {
    py::gil_scoped_acquire acquire;
    if (progress.is_none() || callbackError) return;
    try {
      progress(p);
    } catch (py::error_already_set&) {
      callbackError = std::current_exception();
      token.cancel();
    }
  }

  /// After a call: the callable's exception, if it raised one (the token it cancelled reset).
  void raiseCallbackError() {
    if (!callbackError) return;
    std::exception_ptr e = callbackError;
    callbackError = nullptr;
    token.reset();
    std::rethrow_exception(e);
  }
};

std::shared_ptr<PyImage> renderFrame(PySession& ps, const py::object& camera, const py::kwargs& kw) {
  FrameOptions f;
  if (!camera.is_none()) f.camera = py::cast<CameraSpec>(camera);
  for (const auto& [k, v] : kw) {
    const std::string key = py::cast<std::string>(k);
    if (v.is_none()) continue;
    if (key == "width")
      f.width = py::cast<int>(v);
    else if (key == "height")
      f.height = py::cast<int>(v);
    else if (key == "spp")
      f.spp = py::cast<int>(v);
    else if (key == "seed")
      f.seed = py::cast<uint64_t>(v);
    else if (key == "time_budget")
      f.timeBudget = py::cast<double>(v);
    else
      throw py::type_error("unknown render option '" + key +
                           "'; valid options: camera, width, height, spp, seed, time_budget");
  }
  Session& s = *ps.session;
  std::shared_ptr<PyImage> out;
  try {
    out = runInterruptible<std::shared_ptr<PyImage>>(ps.token, [&] {
      Frame fr = s.render(f);
      auto img = std::make_shared<PyImage>();
      img->image = std::move(fr.image);
      img->stats = std::move(fr.stats);
      img->partial = fr.partial;
      return img;
    });
  } catch (...) {
    ps.raiseCallbackError();
    throw;
  }
  ps.raiseCallbackError();
  return out;
}

/// A numpy view of channels [c0, c0 + n) of the image: shape (h, w, n), or (h, w) for n
/// = 1, into the image's own buffer (kept alive by `owner`).
py::array channelView(const std::shared_ptr<PyImage>& img, int c0, int n, bool squeeze) {
  const Image& im = img->image;
  const auto C = static_cast<py::ssize_t>(im.channels());
  const py::ssize_t fs = sizeof(float);
  const float* base = im.data().data() + c0;
  py::object owner = py::cast(img);
  if (squeeze && n == 1)
    return py::array(py::dtype::of<float>(), {py::ssize_t(im.height()), py::ssize_t(im.width())},
                     {C * im.width() * fs, C * fs}, base, owner);
  return py::array(py::dtype::of<float>(),
                   {py::ssize_t(im.height()), py::ssize_t(im.width()), py::ssize_t(n)},
                   {C * im.width() * fs, C * fs, fs}, base, owner);
}

/// The channels of a layer: "direct" -> direct.R, direct.G, direct.B (consecutive);
/// "rgb" or "" -> R, G, B; a single channel name ("Z") -> that channel.
std::pair<int, int> layerRange(const Image& im, const std::string& layer) {
  const auto& names = im.channelNames();
  if (layer.empty() || layer == "rgb") return {im.channelIndex("R"), 3};
  const int single = im.channelIndex(layer);
  if (single >= 0) return {single, 1};
  int first = -1, count = 0;
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    if (names[c].rfind(layer + ".", 0) == 0) {
      if (first < 0) first = c;
      if (c != first + count)
        throw py::value_error("layer '" + layer + "' has channels that are not adjacent");
      ++count;
    }
  }
  if (first < 0) {
    std::string valid;
    for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
    throw py::key_error("no layer or channel '" + layer + "'; channels: " + valid);
  }
  return {first, count};
}

py::dict statsDict(const RunStats& s) {
  py::dict d;
  py::dict stages, counters;
  for (const auto& [n, v] : s.stageSeconds) stages[py::str(n)] = v;
  for (const auto& [n, v] : s.counters) counters[py::str(n)] = v;
  d["stages"] = stages;
  d["counters"] = counters;
  d["warnings"] = s.warnings;
  d["decisions"] = s.decisions;
  d["method"] = s.method;
  d["spp"] = s.spp;
  return d;
}

ShapeSpec shapeSpec(const std::string& material, const py::object& toWorld, const py::object& emission,
                    bool emitTwoSided, bool flipNormals, const py::object& shading) {
  ShapeSpec s;
  s.material = material;
  if (!toWorld.is_none()) s.toWorld = matrixArg("to_world", toWorld);
  if (!emission.is_none()) s.emission = rgbArg("emission", emission);
  s.emitTwoSided = emitTwoSided;
  s.flipNormals = flipNormals;
  if (!shading.is_none()) s.shading = enumArg<ShadingMode>("shading", shading);
  return s;
}

TextureSpec textureArg(const py::handle& v) {
  TextureSpec t;
  if (v.is_none()) return t;
  if (py::isinstance<py::str>(v)) {
    t.path = py::cast<std::string>(v);
    return t;
  }
  const auto d = py::cast<py::dict>(v);
  for (const auto& [k, x] : d) {
    const std::string key = py::cast<std::string>(k);
    if (key == "path")
      t.path = py::cast<std::string>(x);
    else if (key == "scale")
      t.scale = rgbArg("scale", x);
    else if (key == "wrap")
      t.wrap = py::cast<std::string>(x) == "clamp" ? TextureWrapMode::Clamp : TextureWrapMode::Repeat;
    else if (key == "v_down")
      t.vDown = py::cast<bool>(x);
    else
      throw py::type_error("unknown texture key '" + key + "'; valid keys: path, scale, wrap, v_down");
  }
  return t;
}

/// Session::load without the GIL (other Python threads run while a big scene loads).
Session loadReleased(const std::string& path, const SessionOptions& o) {
  py::gil_scoped_release release;
  return Session::load(path, o);
}

}  // namespace

PYBIND11_MODULE(radray, m) {
  m.doc() = "radray: hybrid radiosity + ray tracing renderer (docs/python.md)";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<SceneError> sceneError(m, "SceneError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SceneError& e) {
      PyErr_SetString(sceneError.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::class_<Progress>(m, "Progress")
      .def_readonly("stage", &Progress::stage)
      .def_readonly("fraction", &Progress::fraction)
      .def_readonly("elapsed", &Progress::elapsedSeconds)
      .def_readonly("eta", &Progress::etaSeconds)
      .def("__repr__",
           [](const Progress& p) { return "Progress(" + p.stage + ", " + std::to_string(p.fraction) + ")"; });

  py::class_<CameraSpec>(m, "Camera")
      .def(py::init([](py::object eye, py::object target, py::object up, double fov, py::object matrix,
                       const std::string& projection, const std::string& fovAxis, double orthoHeight) {
             CameraSpec c;
             if (!eye.is_none()) c.eye = vec3Arg("eye", eye);
             if (!target.is_none()) c.target = vec3Arg("target", target);
             if (!up.is_none()) c.up = vec3Arg("up", up);
             c.fovDeg = fov;
             if (!matrix.is_none()) c.matrix = matrixArg("matrix", matrix);
             if (projection == "orthographic")
               c.projection = Projection::Orthographic;
             else if (projection != "perspective")
               throw py::value_error("unknown projection '" + projection +
                                     "'; valid values: perspective, orthographic");
             const std::vector<std::pair<std::string, FovSpan>> spans = {{"x", FovSpan::X},
                                                                         {"y", FovSpan::Y},
                                                                         {"diagonal", FovSpan::Diagonal},
                                                                         {"smaller", FovSpan::Smaller},
                                                                         {"larger", FovSpan::Larger}};
             bool found = false;
             for (const auto& [n, e] : spans)
               if (n == fovAxis) c.fovSpan = e, found = true;
             if (!found)
               throw py::value_error("unknown fov_axis '" + fovAxis +
                                     "'; valid values: x, y, diagonal, smaller, larger");
             c.orthoHeight = orthoHeight;
             return c;
           }),
           py::arg("eye") = py::none(), py::arg("target") = py::none(), py::arg("up") = py::none(),
           py::arg("fov") = 39.3077, py::arg("matrix") = py::none(), py::arg("projection") = "perspective",
           py::arg("fov_axis") = "x", py::arg("ortho_height") = 2.0)
      .def_readwrite("eye", &CameraSpec::eye)
      .def_readwrite("target", &CameraSpec::target)
      .def_readwrite("up", &CameraSpec::up)
      .def_readwrite("fov", &CameraSpec::fovDeg)
      .def_property_readonly("matrix", [](const CameraSpec& c) -> py::object {
        if (!c.matrix) return py::none();
        py::array_t<double> a({4, 4});
        std::copy(c.matrix->begin(), c.matrix->end(), a.mutable_data());
        return a;
      });

  py::class_<PyImage, std::shared_ptr<PyImage>>(m, "Image", py::buffer_protocol())
      .def_buffer([](PyImage& img) {
        Image& im = img.image;
        const auto C = static_cast<py::ssize_t>(im.channels());
        return py::buffer_info(im.data().data(), sizeof(float), py::format_descriptor<float>::format(), 3,
                               {py::ssize_t(im.height()), py::ssize_t(im.width()), C},
                               {C * im.width() * py::ssize_t(sizeof(float)), C * py::ssize_t(sizeof(float)),
                                py::ssize_t(sizeof(float))});
      })
      .def_property_readonly("width", [](const PyImage& i) { return i.image.width(); })
      .def_property_readonly("height", [](const PyImage& i) { return i.image.height(); })
      .def_property_readonly("channels", [](const PyImage& i) { return i.image.channelNames(); })
      .def_property_readonly("partial", [](const PyImage& i) { return i.partial; })
      .def_property_readonly("metadata", [](const PyImage& i) { return i.image.metadata(); })
      .def_property_readonly("stats", [](const PyImage& i) { return statsDict(i.stats); })
      .def_property_readonly("rgb",
                             [](const std::shared_ptr<PyImage>& i) {
                               return channelView(i, i->image.channelIndex("R"), 3, false);
                             })
      .def_property_readonly("layers",
                             [](const PyImage& i) {
                               std::vector<std::string> out;
                               for (const auto& n : i.image.channelNames()) {
                                 const auto dot = n.find('.');
                                 const std::string l = dot == std::string::npos ? n : n.substr(0, dot);
                                 if (l == "R" || l == "G" || l == "B") continue;
                                 if (out.empty() || out.back() != l) out.push_back(l);
                               }
                               return out;
                             })
      .def(
          "layer",
          [](const std::shared_ptr<PyImage>& i, const std::string& name) {
            const auto [c0, n] = layerRange(i->image, name);
            return channelView(i, c0, n, true);
          },
          py::arg("name"), "A layer (\"direct\", \"albedo\", \"N\", \"Z\", ...) as a numpy view (no copy)")
      .def(
          "write",
          [](const PyImage& i, const std::string& path, float exposure) {
            ImageWriteOptions o;
            o.exposure = exposure;
            writeImage(i.image, path, o);
          },
          py::arg("path"), py::arg("exposure") = 0.0f);

  py::class_<Plan>(m, "Plan")
      .def_property_readonly("method", [](const Plan& p) { return nameOf(p.method); })
      .def_readonly("radiosity_pass", &Plan::radiosityPass)
      .def_readonly("mirror_rays", &Plan::mirrorRays)
      .def_readonly("glossy_rays", &Plan::glossyRays)
      .def_readonly("lamp_shadow_rays", &Plan::lampShadowRays)
      .def_readonly("solve", &Plan::solve)
      .def_readonly("vertex_gather", &Plan::vertexGather)
      .def_property_readonly("decisions", [](const Plan& p) {
        py::list l;
        for (const Decision& d : p.decisions) l.append(py::make_tuple(d.what, d.modelled, d.reason));
        return l;
      });

  py::class_<PySession>(m, "Session")
      .def_property_readonly("plan", [](PySession& s) { return s.session->plan(); })
      .def_property_readonly("solved", [](PySession& s) { return s.session->solved(); })
      .def_property_readonly("camera", [](PySession& s) { return s.session->camera(); })
      .def_property_readonly("stats", [](PySession& s) { return statsDict(s.session->stats()); })
      .def(
          "solve",
          [](PySession& s) {
            try {
              runInterruptible<bool>(s.token, [&] {
                s.session->solve();
                return true;
              });
            } catch (...) {
              s.raiseCallbackError();
              throw;
            }
            s.raiseCallbackError();
          },
          "Solve once (later calls return at once). Ctrl-C raises KeyboardInterrupt.")
      .def(
          "render", [](PySession& s, py::object camera, py::kwargs kw) { return renderFrame(s, camera, kw); },
          py::arg("camera") = py::none(),
          "Render a view: camera=radray.Camera(...), width, height, spp, seed, time_budget. A cancel returns "
          "the "
          "partial image (image.partial); Ctrl-C raises KeyboardInterrupt.")
      .def(
          "cancel", [](PySession& s) { s.token.cancel(); }, "Stop the current (and later) work; any thread")
      .def("reset_cancel", [](PySession& s) { s.token.reset(); })
      .def_property_readonly("cancelled", [](PySession& s) { return s.token.cancelled(); })
      .def(
          "set_progress", [](PySession& s, py::object f) { s.progress = std::move(f); }, py::arg("callback"),
          "callback(radray.Progress) with stage, fraction, elapsed, eta; raising in it cancels the work")
      .def("save_solution", [](PySession& s, const std::string& path) { s.session->saveSolution(path); })
      .def(
          "save_vertex_gather",
          [](PySession& s, const std::string& path) { s.session->saveVertexGather(path); },
          "Write the hybrid's gather at the vertices (read back with solution=..., vertex_gather_file=...)")
      .def_property_readonly("lamp_count", [](PySession& s) { return s.session->lampCount(); })
      .def(
          "set_lamp_power",
          [](PySession& s, size_t lamp, py::object value) {
            s.session->setLampPower(lamp, rgbArg("value", value));
          },
          py::arg("lamp"), py::arg("value"),
          "A point/spot lamp's intensity (W/sr) or a directional lamp's irradiance (W/m^2); the next solve "
          "re-solves")
      .def(
          "set_emission",
          [](PySession& s, const std::string& id, py::object radiance) {
            s.session->setEmission(id, rgbArg("radiance", radiance));
          },
          py::arg("shape_id"), py::arg("radiance"),
          "An emissive shape's radiance W/(m^2 sr); the next solve re-solves");

  py::class_<SceneBuilder>(m, "SceneBuilder")
      .def(py::init<std::string>(), py::arg("name") = "builder")
      .def(
          "add_material",
          [](SceneBuilder& b, const std::string& name, py::kwargs kw) {
            MaterialSpec mat;
            mat.name = name;
            for (const auto& [k, v] : kw) {
              const std::string key = py::cast<std::string>(k);
              if (key == "kd")
                mat.kd = rgbArg("kd", v);
              else if (key == "nd")
                mat.nd = py::cast<float>(v);
              else if (key == "ks")
                mat.ks = rgbArg("ks", v);
              else if (key == "ns")
                mat.ns = py::cast<float>(v);
              else if (key == "phong")
                mat.phong = py::cast<std::string>(v) == "energy" ? PhongNormalization::Energy
                                                                 : PhongNormalization::Raw;
              else if (key == "kr")
                mat.kr = rgbArg("kr", v);
              else if (key == "metal_tint")
                mat.metalTint = py::cast<float>(v);
              else if (key == "two_sided")
                mat.twoSided = py::cast<bool>(v);
              else if (key == "model") {
                const std::string w = py::cast<std::string>(v);
                mat.model = w == "cook_torrance"      ? SpecularLobe::CookTorrance
                            : w == "torrance_sparrow" ? SpecularLobe::TorranceSparrow
                                                      : SpecularLobe::BlinnPhong;
                if (w != "cook_torrance" && w != "torrance_sparrow" && w != "phong")
                  throw py::value_error("unknown model '" + w +
                                        "'; valid values: phong, cook_torrance, torrance_sparrow");
              } else if (key == "distribution")
                mat.distribution =
                    py::cast<std::string>(v) == "beckmann" ? Microfacet::Beckmann : Microfacet::GGX;
              else if (key == "roughness")
                mat.roughness = py::cast<float>(v);
              else if (key == "fresnel") {
                const std::string w = py::cast<std::string>(v);
                mat.fresnel = w == "schlick"     ? Fresnel::Schlick
                              : w == "conductor" ? Fresnel::Conductor
                                                 : Fresnel::None;
              } else if (key == "metal")
                mat.metal = py::cast<std::string>(v), mat.fresnel = Fresnel::Conductor;
              else if (key == "eta")
                mat.eta = rgbArg("eta", v);
              else if (key == "k")
                mat.k = rgbArg("k", v);
              else if (key == "f0")
                mat.f0 = rgbArg("f0", v);
              else if (key == "kd_map")
                mat.kdMap = textureArg(v);
              else if (key == "ks_map")
                mat.ksMap = textureArg(v);
              else if (key == "bump_map")
                mat.bumpMap = textureArg(v);
              else if (key == "bump_scale")
                mat.bumpScale = py::cast<float>(v);
              else if (key == "glass") {
                const std::string w = py::cast<std::string>(v);
                mat.glass = w == "thin"         ? GlassKind::Thin
                            : w == "dielectric" ? GlassKind::Dielectric
                                                : GlassKind::None;
              } else if (key == "ior")
                mat.ior = py::cast<float>(v);
              else if (key == "reflection_map")
                mat.reflectionMap = py::cast<std::string>(v);
              else
                throw py::type_error(
                    "unknown material key '" + key +
                    "'; valid keys: kd, nd, ks, ns, phong, kr, metal_tint, "
                    "two_sided, model, distribution, roughness, fresnel, metal, eta, k, f0, kd_map, ks_map, "
                    "bump_map, bump_scale, glass, ior, reflection_map");
            }
            b.addMaterial(mat);
            return &b;
          },
          py::arg("name"), py::return_value_policy::reference_internal)
      .def(
          "add_mesh",
          [](SceneBuilder& b, const std::string& id,
             py::array_t<float, py::array::c_style | py::array::forcecast> positions,
             py::array_t<uint32_t, py::array::c_style | py::array::forcecast> indices, py::object normals,
             py::object uvs, const std::string& material, py::object toWorld, py::object emission,
             bool emitTwoSided, bool flipNormals, py::object shading) {
            const std::string who = "shape '" + id + "'";
            if (positions.ndim() != 2 || positions.shape(1) != 3)
              throw py::value_error(who + ": positions must have shape (n, 3)");
            if (indices.ndim() != 2 || indices.shape(1) != 3)
              throw py::value_error(who + ": indices must have shape (m, 3)");
            const size_t n = positions.shape(0);
            py::array_t<float, py::array::c_style | py::array::forcecast> nrm, uv;
            if (!normals.is_none()) {
              nrm = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(normals);
              if (!nrm || nrm.ndim() != 2 || nrm.shape(1) != 3 || size_t(nrm.shape(0)) != n)
                throw py::value_error(who + ": normals must have shape (" + std::to_string(n) +
                                      ", 3), one per vertex");
            }
            if (!uvs.is_none()) {
              uv = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(uvs);
              if (!uv || uv.ndim() != 2 || uv.shape(1) != 2 || size_t(uv.shape(0)) != n)
                throw py::value_error(who + ": uvs must have shape (" + std::to_string(n) +
                                      ", 2), one per vertex");
            }
            b.addMesh(id, positions.data(), n, indices.data(), indices.shape(0),
                      shapeSpec(material, toWorld, emission, emitTwoSided, flipNormals, shading),
                      normals.is_none() ? nullptr : nrm.data(), uvs.is_none() ? nullptr : uv.data());
            return &b;
          },
          py::arg("id"), py::arg("positions"), py::arg("indices"), py::arg("normals") = py::none(),
          py::arg("uvs") = py::none(), py::arg("material") = "", py::arg("to_world") = py::none(),
          py::arg("emission") = py::none(), py::arg("emit_two_sided") = false,
          py::arg("flip_normals") = false, py::arg("shading") = py::none(),
          py::return_value_policy::reference_internal)
      .def(
          "add_shape",
          [](SceneBuilder& b, const std::string& type, const std::string& id, const std::string& material,
             py::object toWorld, py::object emission, bool emitTwoSided, bool flipNormals,
             py::object shading) {
            const ShapeSpec s = shapeSpec(material, toWorld, emission, emitTwoSided, flipNormals, shading);
            if (type == "rectangle")
              b.addRectangle(id, s);
            else if (type == "box")
              b.addBox(id, s);
            else if (type == "disk")
              b.addDisk(id, s);
            else if (type == "sphere")
              b.addSphere(id, s);
            else
              throw py::value_error("unknown shape type '" + type +
                                    "'; valid types: box, disk, rectangle, sphere");
            return &b;
          },
          py::arg("type"), py::arg("id"), py::arg("material") = "", py::arg("to_world") = py::none(),
          py::arg("emission") = py::none(), py::arg("emit_two_sided") = false,
          py::arg("flip_normals") = false, py::arg("shading") = py::none(),
          py::return_value_policy::reference_internal)
      .def(
          "add_lamp",
          [](SceneBuilder& b, const std::string& type, py::object position, py::object direction,
             py::object intensity, py::object irradiance, double cutoff, py::object falloff) {
            LampSpec l;
            if (type == "point")
              l.kind = LampKind::Point;
            else if (type == "directional")
              l.kind = LampKind::Directional;
            else if (type == "spot")
              l.kind = LampKind::Spot;
            else
              throw py::value_error("unknown lamp type '" + type +
                                    "'; valid types: directional, point, spot");
            if (!position.is_none()) l.position = vec3Arg("position", position);
            if (!direction.is_none()) l.direction = vec3Arg("direction", direction);
            if (!intensity.is_none()) l.intensity = rgbArg("intensity", intensity);
            if (!irradiance.is_none()) l.irradiance = rgbArg("irradiance", irradiance);
            l.cutoffDeg = cutoff;
            if (!falloff.is_none()) l.falloffDeg = py::cast<double>(falloff);
            b.addLamp(l);
            return &b;
          },
          py::arg("type"), py::arg("position") = py::none(), py::arg("direction") = py::none(),
          py::arg("intensity") = py::none(), py::arg("irradiance") = py::none(), py::arg("cutoff") = 30.0,
          py::arg("falloff") = py::none(), py::return_value_policy::reference_internal)
      .def(
          "set_camera", [](SceneBuilder& b, const CameraSpec& c) { return &b.setCamera(c); },
          py::arg("camera"), py::return_value_policy::reference_internal)
      .def(
          "set_film",
          [](SceneBuilder& b, int w, int h, const std::string& filter) {
            const PixelFilter f = filter == "box"        ? PixelFilter::Box
                                  : filter == "gaussian" ? PixelFilter::Gaussian
                                                         : PixelFilter::Tent;
            if (filter != "box" && filter != "tent" && filter != "gaussian")
              throw py::value_error("unknown filter '" + filter + "'; valid values: box, gaussian, tent");
            return &b.setFilm(w, h, f);
          },
          py::arg("width"), py::arg("height"), py::arg("filter") = "tent",
          py::return_value_policy::reference_internal)
      .def(
          "set_render",
          [](SceneBuilder& b, py::object spp, py::object seed, py::object mirrorDepth, py::object ambient,
             py::object method, py::object pathDepth, py::object rrDepth) {
            if (!pathDepth.is_none()) {
              const int d = py::cast<int>(pathDepth);
              b.setPathDepth(d < 0 ? std::nullopt : std::optional<int>(d));
            }
            if (!rrDepth.is_none()) b.setRouletteDepth(py::cast<int>(rrDepth));
            if (!spp.is_none()) b.setSpp(py::cast<int>(spp));
            if (!seed.is_none()) b.setSeed(py::cast<uint64_t>(seed));
            if (!mirrorDepth.is_none()) b.setMirrorDepth(py::cast<int>(mirrorDepth));
            if (!ambient.is_none()) b.setAmbient(rgbArg("ambient", ambient));
            if (!method.is_none()) b.setMethod(enumArg<RenderMethod>("method", method));
            return &b;
          },
          py::arg("spp") = py::none(), py::arg("seed") = py::none(), py::arg("mirror_depth") = py::none(),
          py::arg("ambient") = py::none(), py::arg("method") = py::none(), py::arg("path_depth") = py::none(),
          py::arg("rr_depth") = py::none(), py::return_value_policy::reference_internal)
      .def(
          "set_environment",
          [](SceneBuilder& b, const std::string& type, py::object sky, py::object ground, py::object path,
             float scale) {
            EnvironmentSpec e;
            if (type == "gradient") {
              e.kind = EnvironmentKind::Gradient;
              if (!sky.is_none()) e.sky = rgbArg("sky", sky);
              if (!ground.is_none()) e.ground = rgbArg("ground", ground);
            } else if (type == "map") {
              e.kind = EnvironmentKind::Map;
              e.path = py::cast<std::string>(path);
              e.scale = scale;
            } else if (type != "none") {
              throw py::value_error("unknown environment type '" + type +
                                    "'; valid types: gradient, map, none");
            }
            return &b.setEnvironment(e);
          },
          py::arg("type"), py::arg("sky") = py::none(), py::arg("ground") = py::none(),
          py::arg("path") = py::none(), py::arg("scale") = 1.0f, py::return_value_policy::reference_internal)
      .def("validate", &SceneBuilder::validate)
      .def(
          "session",
          [](const SceneBuilder& b, py::kwargs kw) {
            return new PySession(Session::build(b, sessionOptions(kw)));
          },
          "A Session of this scene (options as radray.load's)");

  m.def(
      "load",
      [](const std::string& path, py::object progress, py::kwargs kw) {
        const SessionOptions o = sessionOptions(kw);
        auto* s = new PySession(loadReleased(path, o));
        s->progress = progress;
        return s;
      },
      py::arg("scene_path"), py::arg("progress") = py::none(),
      "Load a scene file into a Session. Options: method, width, height, spp, seed, threads, solver, "
      "elements, vertex_gather, gather, shading, ... (docs/python.md)");

  m.def(
      "render",
      [](const std::string& path, const std::string& method, py::object progress, py::kwargs kw) {
        kw["method"] = method;
        PySession s(loadReleased(path, sessionOptions(kw)));
        s.progress = progress;
        const auto img = renderFrame(s, py::none(), py::kwargs());
        return img->image.channelIndex("R") >= 0 ? channelView(img, img->image.channelIndex("R"), 3, false)
                                                 : py::array();
      },
      py::arg("scene_path"), py::arg("method") = "hybrid", py::arg("progress") = py::none(),
      "Render a scene file; returns a float32 numpy array (height, width, 3) of linear radiance (a view, no "
      "copy)");

  m.def("methods", [] { return availableMethods(); });

  m.def(
      "read_image",
      [](const std::string& path) {
        auto img = std::make_shared<PyImage>();
        {
          py::gil_scoped_release release;
          img->image = readImage(path);
        }
        return img;
      },
      py::arg("path"), "Read an image (EXR with its layers, or any format OIIO reads) as a radray.Image");

  m.def(
      "write_image",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> a, const std::string& path,
         float exposure) {
        if (a.ndim() != 3 || a.shape(2) != 3)
          throw py::value_error("write_image: the array must have shape (h, w, 3)");
        Image img(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), {"R", "G", "B"});
        std::copy(a.data(), a.data() + a.size(), img.data().begin());
        ImageWriteOptions o;
        o.exposure = exposure;
        py::gil_scoped_release release;
        writeImage(img, path, o);
      },
      py::arg("array"), py::arg("path"), py::arg("exposure") = 0.0f,
      "Write a linear (h, w, 3) array: .exr as floats, .png sRGB 8-bit (radray's writer, atomic)");
}
