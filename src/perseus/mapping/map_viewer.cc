#include "perseus/mapping/map_viewer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "perseus/geometry/principal_axes.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/html.h"

namespace perseus::mapping {

bool MapViewerOptions::Check() const {
  return !three_js_dir.empty() && max_points >= 1000 && !unit.empty();
}

std::vector<ViewerLayer> SegmentedMapLayers(const SegmentedMap& map,
                                            const std::vector<ClassInfo>& classes) {
  const PointCloud& cloud = map.all;
  cloud.CheckConsistent();
  std::array<int, 256> layer_of;
  layer_of.fill(-1);
  std::vector<ViewerLayer> layers(1);
  layers[0].name = "tissue";
  layer_of[0] = 0;
  for (const ClassInfo& k : classes) {
    if (k.label == 0 || layer_of[k.label] >= 0) continue;
    layer_of[k.label] = static_cast<int>(layers.size());
    layers.push_back({k.name, {}, {}, true, k.color});
  }
  for (size_t i = 0; i < cloud.size(); ++i) {
    const uint8_t label = cloud.labels.empty() ? 0 : cloud.labels[i];
    if (layer_of[label] < 0) {  // a label the run has no class for
      layer_of[label] = static_cast<int>(layers.size());
      layers.push_back({fmt::format("label {}", label), {}, {}, true, Color8(255, 0, 0)});
    }
    ViewerLayer& layer = layers[layer_of[label]];
    layer.points.push_back(cloud.points[i]);
    layer.colors.push_back(label > 0              ? layer.swatch
                           : cloud.colors.empty() ? Color8(170, 170, 170)
                                                  : cloud.colors[i]);
  }
  return layers;
}

ViewerLayer CloudLayer(const std::string& name, const PointCloud& cloud, const Color8& color) {
  cloud.CheckConsistent();
  ViewerLayer layer;
  layer.name = name;
  layer.points = cloud.points;
  layer.colors = cloud.colors.empty() ? std::vector<Color8>(cloud.size(), color) : cloud.colors;
  layer.swatch = color;
  if (!cloud.colors.empty() && !cloud.empty()) {  // the legend shows the cloud's mean colour
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Color8& c : cloud.colors) sum += c.cast<double>();
    layer.swatch = (sum / static_cast<double>(cloud.size())).array().round().cast<uint8_t>();
  }
  return layer;
}

std::vector<std::vector<size_t>> SelectViewerPoints(const std::vector<ViewerLayer>& layers,
                                                    int max_points) {
  PERSEUS_REQUIRE(max_points > 0);
  size_t dense = 0, sparse = 0;
  for (const ViewerLayer& layer : layers)
    (layer.keep_dense ? dense : sparse) += layer.points.size();
  const size_t budget = static_cast<size_t>(max_points);
  // Every k-th point of a layer, with k the smallest that brings `total` within `room`.
  auto stride_for = [](size_t total, size_t room) -> size_t {
    if (total <= room) return 1;
    return room == 0 ? 0 : (total + room - 1) / room;
  };
  size_t sparse_stride = 1, dense_stride = 1;
  if (dense + sparse > budget) {
    if (dense < budget) {
      sparse_stride = stride_for(sparse, budget - dense);
    } else {
      sparse_stride = 0;  // no room left: only the dense layers, thinned
      dense_stride = stride_for(dense, budget);
    }
  }
  std::vector<std::vector<size_t>> selected(layers.size());
  for (size_t l = 0; l < layers.size(); ++l) {
    const size_t stride = layers[l].keep_dense ? dense_stride : sparse_stride;
    if (stride == 0) continue;
    for (size_t i = 0; i < layers[l].points.size(); i += stride) selected[l].push_back(i);
  }
  return selected;
}

std::string Base64Encode(const uint8_t* data, size_t size) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < size) {
    const bool two = i + 1 < size;
    const uint32_t v = (uint32_t{data[i]} << 16) | (two ? uint32_t{data[i + 1]} << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

namespace {

std::string HexColour(const Color8& c) {
  return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
}

nlohmann::json Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The page's script: builds the scene from PERSEUS_MAP (the data block before it), or, on a live
// page, from what the running pipeline serves.
const char* const kViewerScript = R"JS(
(function () {
  'use strict';
  const panel = document.getElementById('panel');
  const status = document.getElementById('status');
  const live = document.getElementById('live');
  function decode(text) {
    const bin = atob(text);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
    return bytes;
  }
  function vec(a) { return new THREE.Vector3(a[0], a[1], a[2]); }
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({antialias: true});
  } catch (e) {
    status.textContent = 'This page needs WebGL, which this browser did not give: ' + e.message;
    return;
  }
  renderer.localClippingEnabled = true;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  document.body.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x15171c);
  const camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 1e-3, 1e4);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.screenSpacePanning = true;

  // Cut open: the half nearer than the point the view turns about is hidden, so the inside of
  // the lumen shows from any side.
  const cut = new THREE.Plane(new THREE.Vector3(0, 0, 1), 0);
  const cutBox = document.getElementById('cut');
  function updateCut() {
    const toward = new THREE.Vector3().subVectors(controls.target, camera.position).normalize();
    cut.setFromNormalAndCoplanarPoint(toward, controls.target);
  }

  // What the page shows now (a live page replaces it with each new map).
  let M = null;
  let materials = [], objects = [], groups = [];
  const shown = {};  // a layer's or path's checkbox, kept across live updates, by name
  const size = document.getElementById('size');
  function pointSize() { return M.point_size * Math.pow(2, Number(size.value)); }

  function homeView() {
    if (!M) return;
    const radius = M.view.radius;
    camera.near = radius * 1e-3;
    camera.far = radius * 100;
    camera.updateProjectionMatrix();
    camera.up.copy(vec(M.view.up));
    camera.position.copy(vec(M.view.centre))
        .addScaledVector(vec(M.view.toward_viewer), 2.6 * radius);
    controls.target.copy(vec(M.view.centre));
    controls.update();
    render();
  }

  // A checkbox in the panel's list `list` that shows and hides `object`.
  function addToggle(list, object, name, colour, label) {
    if (name in shown) object.visible = shown[name];
    const row = document.createElement('label');
    row.className = 'row';
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = object.visible;
    box.onchange = function () {
      object.visible = box.checked;
      shown[name] = box.checked;
      render();
    };
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = colour;
    row.appendChild(box);
    row.appendChild(swatch);
    row.appendChild(document.createTextNode(' ' + label));
    document.getElementById(list).appendChild(row);
  }

  function clear() {
    objects.concat(groups).forEach(function (o) {
      scene.remove(o);
      o.traverse(function (c) { if (c.geometry) c.geometry.dispose(); });
    });
    materials.forEach(function (m) { m.dispose(); });
    materials = [], objects = [], groups = [];
    document.getElementById('layers').textContent = '';
    document.getElementById('paths').textContent = '';
  }

  function show(data) {
    clear();
    M = data;
    // The layers: 16-bit coordinates over the bounding box, 8-bit colours.
    const lo = M.lo, step = M.step;
    M.layers.forEach(function (layer) {
      const q = new Uint16Array(decode(layer.positions).buffer);
      const rgb = decode(layer.colors);
      const n = layer.count;
      const xyz = new Float32Array(3 * n), col = new Float32Array(3 * n);
      for (let i = 0; i < 3 * n; ++i) {
        xyz[i] = lo[i % 3] + step[i % 3] * q[i];
        col[i] = rgb[i] / 255;
      }
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
      geometry.setAttribute('color', new THREE.BufferAttribute(col, 3));
      const material = new THREE.PointsMaterial({size: pointSize(),
                                                 vertexColors: THREE.VertexColors,
                                                 sizeAttenuation: true});
      material.clippingPlanes = cutBox.checked ? [cut] : [];
      const points = new THREE.Points(geometry, material);
      points.name = layer.name;
      points.visible = layer.visible;
      scene.add(points);
      materials.push(material);
      objects.push(points);
      addToggle('layers', points, layer.name, layer.swatch, layer.name + ' (' +
          layer.count.toLocaleString('en') + (layer.count < layer.total ? ' of ' +
          layer.total.toLocaleString('en') : '') + ' points)');
    });
    // The paths, each with a dot where it starts.
    M.paths.forEach(function (p) {
      if (p.points.length < 2) return;
      const xyz = new Float32Array(3 * p.points.length);
      p.points.forEach(function (q, i) { xyz.set(q, 3 * i); });
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
      const colour = new THREE.Color(p.color);
      const group = new THREE.Group();
      group.add(new THREE.Line(geometry, new THREE.LineBasicMaterial({color: colour})));
      const start = new THREE.Mesh(new THREE.SphereBufferGeometry(M.point_size * 2.5, 12, 8),
                                   new THREE.MeshBasicMaterial({color: colour}));
      start.position.copy(vec(p.points[0]));
      group.add(start);
      scene.add(group);
      groups.push(group);
      addToggle('paths', group, 'path: ' + p.name, p.color, p.name);
    });
    document.getElementById('unit').textContent = M.unit;
    render();
  }

  size.oninput = function () {
    if (!M) return;
    materials.forEach(function (m) { m.size = pointSize(); });
    render();
  };

  // Measuring: shift+click two points; double-click centres the view on a point.
  const picked = [];
  const markers = new THREE.Group();
  scene.add(markers);
  const raycaster = new THREE.Raycaster();
  function pick(event) {
    if (!M) return null;
    const rect = renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((event.clientX - rect.left) / rect.width) * 2 - 1,
                                  -((event.clientY - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    raycaster.params.Points.threshold = 0.75 * pointSize();
    const hits = raycaster.intersectObjects(objects.filter(function (o) { return o.visible; }))
        .filter(function (h) { return !cutBox.checked || cut.distanceToPoint(h.point) >= 0; });
    return hits.length ? hits[0].point.clone() : null;
  }
  function fmt(x) { return x.toFixed(2); }
  function showMeasure() {
    while (markers.children.length) markers.remove(markers.children[0]);
    // Drawn over the points (no depth test), so that a mark on the wall stays in sight.
    const ball = new THREE.SphereBufferGeometry(M ? M.point_size * 3 : 0.1, 12, 8);
    const red = new THREE.MeshBasicMaterial({color: 0xff3b30, depthTest: false});
    picked.forEach(function (p) {
      const m = new THREE.Mesh(ball, red);
      m.renderOrder = 1;  // after the points
      m.position.copy(p);
      markers.add(m);
    });
    const out = document.getElementById('measure');
    if (picked.length === 2) {
      const g = new THREE.BufferGeometry().setFromPoints(picked);
      const line = new THREE.Line(g, new THREE.LineBasicMaterial({color: 0xff3b30,
                                                                  depthTest: false}));
      line.renderOrder = 1;
      markers.add(line);
      out.textContent = 'distance ' + fmt(picked[0].distanceTo(picked[1])) + ' ' + M.unit;
    } else if (picked.length === 1) {
      const p = picked[0];
      out.textContent = 'point (' + fmt(p.x) + ', ' + fmt(p.y) + ', ' + fmt(p.z) + ') ' +
                        M.unit + '; shift+click a second one';
    } else {
      out.textContent = '';
    }
    render();
  }
  renderer.domElement.addEventListener('click', function (event) {
    if (!event.shiftKey) return;
    const p = pick(event);
    if (!p) return;
    if (picked.length === 2) picked.length = 0;
    picked.push(p);
    showMeasure();
  });
  renderer.domElement.addEventListener('dblclick', function (event) {
    const p = pick(event);
    if (!p) return;
    controls.target.copy(p);
    controls.update();
    render();
  });
  document.getElementById('home').onclick = homeView;
  document.getElementById('clear').onclick = function () { picked.length = 0; showMeasure(); };
  window.addEventListener('keydown', function (event) {
    if (event.key === 'r') homeView();
  });

  cutBox.onchange = function () {
    materials.forEach(function (m) { m.clippingPlanes = cutBox.checked ? [cut] : []; });
    render();
  };
  function render() {
    updateCut();
    renderer.render(scene, camera);
  }
  controls.addEventListener('change', render);
  window.addEventListener('resize', function () {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
    render();
  });
  status.textContent = '';
  panel.style.display = 'block';

  const first = PERSEUS_MAP;
  if (!first.live) {  // a page of its own: its one map
    show(first);
    homeView();
    return;
  }
  // A live page: the running pipeline's map, asked for once a second. The view is set on the
  // first map with points and left to the user after that.
  let version = -1, viewed = false;
  function poll() {
    fetch(first.live + '?seen=' + version, {cache: 'no-store'})
        .then(function (r) { return r.json(); })
        .then(function (reply) {
          live.textContent = reply.status;
          if (reply.version !== version && reply.map) {
            version = reply.version;
            show(reply.map);
            const points = reply.map.layers.reduce(function (n, l) { return n + l.count; }, 0);
            if (!viewed && points > 0) {
              homeView();
              viewed = true;
            }
          }
          setTimeout(poll, 1000);
        })
        .catch(function () {
          live.textContent = 'the run has ended (or its server stopped): its map is in map.html ' +
                             'in the run folder';
        });
  }
  live.textContent = 'waiting for the run\u2026';
  poll();
})();
)JS";

const char* const kViewerPage = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  html, body {{ margin: 0; height: 100%; overflow: hidden; background: #15171c; }}
  body {{ font: 14px system-ui, sans-serif; color: #e8e8e8; }}
  #panel {{ display: none; position: absolute; top: 10px; left: 10px; max-width: 420px;
           padding: 10px 14px; background: rgba(20, 22, 28, 0.85); border-radius: 6px; }}
  #panel h1 {{ font-size: 15px; margin: 0 0 8px; }}
  .row {{ display: block; margin: 3px 0; }}
  .swatch {{ display: inline-block; width: 12px; height: 12px; border-radius: 2px;
            vertical-align: middle; }}
  .help {{ color: #a8a8a8; font-size: 12px; margin-top: 8px; }}
  #measure {{ color: #ff7b72; margin-top: 6px; min-height: 1em; }}
  #live {{ color: #9ecbff; margin-bottom: 6px; }}
  #status {{ position: absolute; top: 45%; width: 100%; text-align: center; }}
  button {{ margin-right: 6px; }}
</style>
</head>
<body>
<div id="status">loading&hellip;</div>
<div id="panel">
  <h1>{title}</h1>
  <div id="live"></div>
  <div id="layers"></div>
  <div id="paths"></div>
  <label class="row"><input type="checkbox" id="cut" checked> cut open (hide the near half)</label>
  <label class="row">point size <input type="range" id="size" min="-2" max="3" step="0.25"
    value="0"></label>
  <button id="home">reset view</button><button id="clear">clear measurement</button>
  <div id="measure"></div>
  <div class="help">drag: turn &middot; right-drag: pan &middot; wheel: zoom &middot;
    double-click: turn about that point &middot; shift+click two points: their distance
    &middot; r: reset view. Coordinates in <span id="unit">{unit}</span>.</div>
</div>
<script>
{three}
</script>
<script>
{controls}
</script>
<script>
const PERSEUS_MAP = {data};
</script>
<script>
{script}
</script>
</body>
</html>
)HTML";

// How the page first looks at the points: from the side, across their principal axis (along the
// lumen, left to right, as map.png's panels do), from far enough to see them and the paths whole;
// the point size about twice the points' spacing on a tube of their length and mean radius.
struct FirstView {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), up = Eigen::Vector3d::UnitY(),
                  toward_viewer = Eigen::Vector3d::UnitZ();
  double radius = 1, point_size = 1e-3;
};

FirstView FitFirstView(const std::vector<Eigen::Vector3f>& points,
                       const std::vector<ViewerPath>& paths) {
  FirstView view;
  Eigen::Vector3d mean;
  const Eigen::Matrix3d axes = PrincipalAxes(points, &mean);
  std::vector<Eigen::Vector3d> path_points;
  for (const ViewerPath& path : paths) {
    path_points.insert(path_points.end(), path.points.begin(), path.points.end());
  }
  if (points.empty() && !path_points.empty()) mean = path_points.front();
  view.centre = mean;
  view.up = axes.col(1);
  view.toward_viewer = axes.col(2);
  double radius = 0;
  for (const Eigen::Vector3f& p : points)
    radius = std::max(radius, (p.cast<double>() - mean).norm());
  for (const Eigen::Vector3d& c : path_points) radius = std::max(radius, (c - mean).norm());
  view.radius = radius > 0 ? radius : 1.0;
  double spacing = 1e-3 * view.radius;
  if (!points.empty()) {
    double min_along = 0, max_along = 0, mean_off_axis = 0;
    for (const Eigen::Vector3f& p : points) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      const double along = axes.col(0).dot(d);
      min_along = std::min(min_along, along), max_along = std::max(max_along, along);
      mean_off_axis += (d - along * axes.col(0)).norm();
    }
    mean_off_axis /= static_cast<double>(points.size());
    const double area =
        2 * M_PI * std::max(mean_off_axis, 1e-9) * std::max(max_along - min_along, 1e-9);
    spacing = std::sqrt(area / static_cast<double>(points.size()));
  }
  view.point_size = std::clamp(2 * spacing, 1e-4 * view.radius, 0.05 * view.radius);
  return view;
}

std::string ReadScript(const std::string& path) {
  CheckFileExists(path, "map viewer: three.js (Debian package libjs-three)");
  std::string text = ReadTextFile(path);
  PERSEUS_CHECK(text.find("</script") == std::string::npos,
                "map viewer: {} holds '</script', which would end the page's script", path);
  return text;
}

}  // namespace

std::string MapViewerData(const std::vector<ViewerLayer>& layers,
                          const std::vector<ViewerPath>& paths, const MapViewerOptions& options) {
  PERSEUS_CHECK(options.Check(), "map viewer: invalid options (max_points {} < 1000?)",
                options.max_points);
  for (const ViewerLayer& layer : layers) {
    PERSEUS_REQUIRE(layer.colors.size() == layer.points.size(), "layer {}", layer.name);
  }
  const std::vector<std::vector<size_t>> selected = SelectViewerPoints(layers, options.max_points);
  // The bounds of the coordinates (every point of the page and the paths), and the points the
  // first view looks at (those of the visible layers; all of them when none is visible).
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool any = false;
  auto grow = [&](const Eigen::Vector3d& p) {
    lo = any ? lo.cwiseMin(p) : p;
    hi = any ? hi.cwiseMax(p) : p;
    any = true;
  };
  std::vector<Eigen::Vector3f> shown, hidden;
  for (size_t l = 0; l < layers.size(); ++l) {
    for (size_t i : selected[l]) {
      grow(layers[l].points[i].cast<double>());
      (layers[l].visible ? shown : hidden).push_back(layers[l].points[i]);
    }
  }
  for (const ViewerPath& path : paths) {
    for (const Eigen::Vector3d& c : path.points) grow(c);
  }
  const Eigen::Vector3d step = ((hi - lo) / 65535.0).cwiseMax(1e-9);
  const FirstView view = FitFirstView(shown.empty() ? hidden : shown, paths);

  nlohmann::json data;
  data["unit"] = options.unit;
  data["lo"] = Json(lo);
  data["step"] = Json(step);
  data["point_size"] = view.point_size;
  data["view"] = {{"centre", Json(view.centre)},
                  {"up", Json(view.up)},
                  {"toward_viewer", Json(view.toward_viewer)},
                  {"radius", view.radius}};
  data["paths"] = nlohmann::json::array();
  for (const ViewerPath& path : paths) {
    nlohmann::json points = nlohmann::json::array();
    for (const Eigen::Vector3d& c : path.points) points.push_back(Json(c));
    data["paths"].push_back(
        {{"name", path.name}, {"color", HexColour(path.color)}, {"points", std::move(points)}});
  }
  data["layers"] = nlohmann::json::array();
  for (size_t l = 0; l < layers.size(); ++l) {
    const ViewerLayer& layer = layers[l];
    std::vector<uint8_t> q, rgb;  // little-endian uint16 xyz; rgb
    q.reserve(6 * selected[l].size());
    rgb.reserve(3 * selected[l].size());
    for (size_t i : selected[l]) {
      for (int a = 0; a < 3; ++a) {
        const double t = std::round((layer.points[i][a] - lo[a]) / step[a]);
        const auto v = static_cast<uint16_t>(std::clamp(t, 0.0, 65535.0));
        q.push_back(static_cast<uint8_t>(v & 0xff));
        q.push_back(static_cast<uint8_t>(v >> 8));
        rgb.push_back(layer.colors[i][a]);
      }
    }
    data["layers"].push_back({{"name", layer.name},
                              {"swatch", HexColour(layer.swatch)},
                              {"visible", layer.visible},
                              {"count", selected[l].size()},
                              {"total", layer.points.size()},
                              {"positions", Base64Encode(q.data(), q.size())},
                              {"colors", Base64Encode(rgb.data(), rgb.size())}});
  }
  std::string text = data.dump();
  // "</" cannot appear inside a <script> element; "<\/" is the same JSON string.
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at)) {
    text.replace(at, 2, "<\\/");
  }
  return text;
}

std::string MapViewerPage(const std::string& data, const std::string& title,
                          const MapViewerOptions& options) {
  PERSEUS_CHECK(options.Check(), "map viewer: invalid options (max_points {} < 1000?)",
                options.max_points);
  const std::string three = ReadScript(options.three_js_dir + "/three.min.js");
  const std::string controls =
      ReadScript(options.three_js_dir + "/examples/js/controls/OrbitControls.js");
  return fmt::format(kViewerPage, fmt::arg("title", HtmlEscape(title)),
                     fmt::arg("unit", HtmlEscape(options.unit)), fmt::arg("three", three),
                     fmt::arg("controls", controls), fmt::arg("data", data),
                     fmt::arg("script", kViewerScript));
}

std::string MapViewerHtml(const std::vector<ViewerLayer>& layers,
                          const std::vector<ViewerPath>& paths, const std::string& title,
                          const MapViewerOptions& options) {
  return MapViewerPage(MapViewerData(layers, paths, options), title, options);
}

void WriteMapViewer(const std::string& path, const std::vector<ViewerLayer>& layers,
                    const std::vector<ViewerPath>& paths, const std::string& title,
                    const MapViewerOptions& options) {
  WriteTextFileAtomically(path, MapViewerHtml(layers, paths, title, options));
}

}  // namespace perseus::mapping
