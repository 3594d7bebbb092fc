#include "sim/depth_renderer.h"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace trigait::sim {
namespace {

// A triangle mesh for glDrawElements.
struct Mesh {
  std::vector<GLfloat> vertices;  // x, y, z
  std::vector<GLuint> indices;    // triangles, counter-clockwise seen from outside

  GLuint AddVertex(double x, double y, double z) {
    vertices.push_back(static_cast<GLfloat>(x));
    vertices.push_back(static_cast<GLfloat>(y));
    vertices.push_back(static_cast<GLfloat>(z));
    return static_cast<GLuint>(vertices.size() / 3 - 1);
  }
  // Adds triangle (a, b, c), flipped if needed so that it faces away from the origin (all
  // meshes here are convex around their origin).
  void AddOutwardTriangle(GLuint a, GLuint b, GLuint c) {
    auto v = [&](GLuint i, int k) {
      return static_cast<double>(vertices[3 * i + static_cast<GLuint>(k)]);
    };
    const double e1[3] = {v(b, 0) - v(a, 0), v(b, 1) - v(a, 1), v(b, 2) - v(a, 2)};
    const double e2[3] = {v(c, 0) - v(a, 0), v(c, 1) - v(a, 1), v(c, 2) - v(a, 2)};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    const double centre[3] = {v(a, 0) + v(b, 0) + v(c, 0), v(a, 1) + v(b, 1) + v(c, 1),
                              v(a, 2) + v(b, 2) + v(c, 2)};
    const double outward = n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2];
    if (n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 1e-20) return;  // degenerate (at a pole)
    indices.push_back(a);
    indices.push_back(outward >= 0 ? b : c);
    indices.push_back(outward >= 0 ? c : b);
  }
};

Mesh UnitSphere(int slices, int stacks) {
  Mesh mesh;
  const double pi = std::numbers::pi;
  std::vector<GLuint> grid;
  for (int i = 0; i <= stacks; ++i) {
    const double phi = pi * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const double theta = 2.0 * pi * j / slices;
      grid.push_back(mesh.AddVertex(std::sin(phi) * std::cos(theta),
                                    std::sin(phi) * std::sin(theta), std::cos(phi)));
    }
  }
  auto at = [&](int i, int j) { return grid[static_cast<std::size_t>(i * (slices + 1) + j)]; };
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      mesh.AddOutwardTriangle(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.AddOutwardTriangle(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return mesh;
}

// The triangles of `mesh` with a vertex on the side z > 0 (upper) or z < 0 (lower): a
// hemisphere of the unit sphere, with the sphere's own vertices (so that what it draws, it
// draws exactly as the sphere does).
Mesh HalfOf(const Mesh& mesh, bool upper) {
  Mesh half;
  half.vertices = mesh.vertices;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    bool keep = false;
    for (std::size_t corner = 0; corner < 3; ++corner) {
      const GLfloat z = mesh.vertices[3 * mesh.indices[t + corner] + 2];
      keep = keep || (upper ? z > 0.0f : z < 0.0f);
    }
    if (!keep) continue;
    half.indices.insert(half.indices.end(), mesh.indices.begin() + static_cast<std::ptrdiff_t>(t),
                        mesh.indices.begin() + static_cast<std::ptrdiff_t>(t + 3));
  }
  return half;
}

// Radius 1, z in [-1, 1], with end caps (or without: a capsule's tube, whose ends lie inside its
// spheres).
Mesh UnitCylinder(int slices, bool caps = true) {
  Mesh mesh;
  const double pi = std::numbers::pi;
  std::vector<GLuint> bottom, top;
  for (int j = 0; j < slices; ++j) {
    const double theta = 2.0 * pi * j / slices;
    bottom.push_back(mesh.AddVertex(std::cos(theta), std::sin(theta), -1.0));
    top.push_back(mesh.AddVertex(std::cos(theta), std::sin(theta), 1.0));
  }
  const GLuint bottom_centre = mesh.AddVertex(0, 0, -1);
  const GLuint top_centre = mesh.AddVertex(0, 0, 1);
  for (std::size_t j = 0; j < bottom.size(); ++j) {
    const std::size_t k = (j + 1) % bottom.size();
    mesh.AddOutwardTriangle(bottom[j], top[j], top[k]);
    mesh.AddOutwardTriangle(bottom[j], top[k], bottom[k]);
    if (!caps) continue;
    mesh.AddOutwardTriangle(bottom_centre, bottom[k], bottom[j]);
    mesh.AddOutwardTriangle(top_centre, top[j], top[k]);
  }
  return mesh;
}

// Half sizes 1.
Mesh UnitBox() {
  Mesh mesh;
  GLuint corner[8];
  for (int i = 0; i < 8; ++i) {
    corner[i] = mesh.AddVertex((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
  }
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.AddOutwardTriangle(corner[f[0]], corner[f[1]], corner[f[2]]);
    mesh.AddOutwardTriangle(corner[f[0]], corner[f[2]], corner[f[3]]);
  }
  return mesh;
}

// The square [-1, 1]^2 at z = 0, facing +z.
Mesh UnitQuad() {
  Mesh mesh;
  const GLuint a = mesh.AddVertex(-1, -1, 0), b = mesh.AddVertex(1, -1, 0);
  const GLuint c = mesh.AddVertex(1, 1, 0), d = mesh.AddVertex(-1, 1, 0);
  mesh.indices = {a, b, c, a, c, d};
  return mesh;
}

void Draw(const Mesh& mesh) {
  glVertexPointer(3, GL_FLOAT, 0, mesh.vertices.data());
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.indices.size()), GL_UNSIGNED_INT,
                 mesh.indices.data());
}

// Column-major 4x4 (OpenGL).
using Mat4 = std::array<double, 16>;

Mat4 Multiply(const Mat4& a, const Mat4& b) {
  Mat4 c{};
  for (int col = 0; col < 4; ++col) {
    for (int row = 0; row < 4; ++row) {
      double sum = 0.0;
      for (int k = 0; k < 4; ++k)
        sum += a[static_cast<std::size_t>(k * 4 + row)] * b[static_cast<std::size_t>(col * 4 + k)];
      c[static_cast<std::size_t>(col * 4 + row)] = sum;
    }
  }
  return c;
}

// Pose (row-major rotation R, position p) with per-axis scale s: x -> R diag(s) x + p.
Mat4 ModelMatrix(const mjtNum* R, const double p[3], const double s[3]) {
  Mat4 m{};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) {
      m[static_cast<std::size_t>(col * 4 + row)] = R[row * 3 + col] * s[col];
    }
    m[static_cast<std::size_t>(12 + row)] = p[row];
  }
  m[15] = 1.0;
  return m;
}

}  // namespace

struct DepthRenderer::Impl {
  OSMesaContext context = nullptr;
  std::vector<std::uint32_t> colour;  // the colour buffer OSMesa requires (never written)
  Mesh sphere, cylinder, box, quad;
  // A capsule: the tube and, at each end, the outer hemisphere (the inner halves and the
  // tube's caps lie inside the capsule, never seen: drawing them cost half of its triangles).
  Mesh tube, upper_hemisphere, lower_hemisphere;
  // How OSMesaGetDepthBuffer's values read (checked at start-up); else glReadPixels.
  bool direct_depth = false;
  int bytes_per_value = 0;
  double raw_max = 0.0;
  bool rows_top_down = false;
  std::vector<GLfloat> read_back;

  void MakeCurrent(int width, int height) {
    if (OSMesaGetCurrentContext() == context) return;
    if (!OSMesaMakeCurrent(context, colour.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }
  double RawDepth(const void* buffer, std::size_t index) const {
    if (bytes_per_value == 2) return static_cast<const std::uint16_t*>(buffer)[index];
    return static_cast<const std::uint32_t*>(buffer)[index];
  }
};

DepthRenderer::DepthRenderer(const World& world, int width_px, int height_px,
                             DepthRendererConfig config)
    : impl_(std::make_unique<Impl>()), width_px_(width_px), height_px_(height_px), config_(config) {
  if (width_px < 1 || width_px > 4096 || height_px < 1 || height_px > 4096) {
    throw std::invalid_argument("depth image size must be 1..4096 pixels per side");
  }
  if (!(config.near_m > 0.0 && config.far_m > config.near_m && config.far_m < 1e4)) {
    throw std::invalid_argument("depth renderer needs 0 < near < far < 1e4 m");
  }
  if (config.sphere_slices < 4 || config.sphere_slices > 256 || config.sphere_stacks < 2 ||
      config.sphere_stacks > 256) {
    throw std::invalid_argument("sphere tessellation must be 4..256 slices, 2..256 stacks");
  }
  // Only the geom types drawn below.
  const mjModel* model = world.model();
  for (int g = 0; g < model->ngeom; ++g) {
    const int type = model->geom_type[g];
    if (type != mjGEOM_PLANE && type != mjGEOM_SPHERE && type != mjGEOM_CAPSULE &&
        type != mjGEOM_ELLIPSOID && type != mjGEOM_CYLINDER && type != mjGEOM_BOX) {
      throw std::runtime_error("depth renderer cannot draw geom " + std::to_string(g) +
                               " of MuJoCo type " + std::to_string(type));
    }
  }

  // llvmpipe renders in the calling thread (LP_NUM_THREADS=0) unless the user chose otherwise:
  // measured on 2 cores, a render takes the same 1.6 ms with 0, 1 or 2 worker threads, but a
  // whole sensor frame (render + noise) ran at 180/s with 0 threads versus 121/s with 2 (the
  // workers compete with the caller). Read by Mesa when the first context is created.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);

  // The context: RGBA (OSMesa needs a colour buffer), 24-bit depth, no stencil or accum.
  Impl& impl = *impl_;
  impl.context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (impl.context == nullptr) throw std::runtime_error("OSMesaCreateContextExt failed");
  impl.colour.assign(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px), 0);
  impl.MakeCurrent(width_px, height_px);
  impl.sphere = UnitSphere(config.sphere_slices, config.sphere_stacks);
  impl.cylinder = UnitCylinder(config.sphere_slices);
  impl.tube = UnitCylinder(config.sphere_slices, /*caps=*/false);
  impl.upper_hemisphere = HalfOf(impl.sphere, /*upper=*/true);
  impl.lower_hemisphere = HalfOf(impl.sphere, /*upper=*/false);
  impl.box = UnitBox();
  impl.quad = UnitQuad();

  // Depth-only state.
  glViewport(0, 0, width_px, height_px);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDisable(GL_LIGHTING);
  glDisable(GL_DITHER);
  glDisable(GL_BLEND);
  glDisable(GL_TEXTURE_2D);
  glShadeModel(GL_FLAT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  glEnableClientState(GL_VERTEX_ARRAY);
  glClearDepth(1.0);

  // How to read OSMesa's depth buffer directly: clear to 1, then the bottom GL row to 0.5.
  GLint w = 0, h = 0, bytes = 0;
  void* buffer = nullptr;
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 0, width_px, 1);
  glClearDepth(0.5);
  glClear(GL_DEPTH_BUFFER_BIT);
  glDisable(GL_SCISSOR_TEST);
  glClearDepth(1.0);
  glFinish();
  if (OSMesaGetDepthBuffer(impl.context, &w, &h, &bytes, &buffer) && buffer != nullptr &&
      w == width_px && h == height_px && (bytes == 2 || bytes == 4) && height_px >= 2) {
    impl.bytes_per_value = bytes;
    const std::size_t last_row =
        static_cast<std::size_t>(height_px - 1) * static_cast<std::size_t>(width_px);
    const double first = impl.RawDepth(buffer, 0);
    const double last = impl.RawDepth(buffer, last_row);
    const double one = std::max(first, last);
    const double half = std::min(first, last);
    if (one > 0 && std::abs(half / one - 0.5) < 1e-3) {
      impl.direct_depth = true;
      impl.raw_max = one;
      impl.rows_top_down = last < first;  // the bottom GL row is the buffer's last row
    }
  }
  impl.read_back.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px));
  if (glGetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL error while setting up");
}

bool DepthRenderer::reads_depth_directly() const { return impl_->direct_depth; }

DepthRenderer::~DepthRenderer() {
  if (impl_ && impl_->context != nullptr) OSMesaDestroyContext(impl_->context);
}

void DepthRenderer::Render(World& world, const core::SensorPlacement& sensor,
                           std::vector<float>& depth_m) {
  Render(world, sensor, depth_m, core::PixelRect::Whole(width_px_, height_px_));
}

void DepthRenderer::Render(World& world, const core::SensorPlacement& sensor,
                           std::vector<float>& depth_m, const core::PixelRect& requested) {
  const core::CameraIntrinsics& k = sensor.intrinsics;
  if (k.width_px != width_px_ || k.height_px != height_px_) {
    throw std::invalid_argument("sensor " + sensor.name + " has a " + std::to_string(k.width_px) +
                                "x" + std::to_string(k.height_px) + " image; the renderer " +
                                std::to_string(width_px_) + "x" + std::to_string(height_px_));
  }
  if (!(k.fx_px > 0 && k.fy_px > 0) || !sensor.p_WC_m.IsFinite() ||
      !std::isfinite(sensor.yaw_deg) || !std::isfinite(sensor.pitch_deg) ||
      !std::isfinite(sensor.roll_deg)) {
    throw std::invalid_argument("sensor " + sensor.name + " has bad intrinsics or pose");
  }
  Impl& impl = *impl_;
  impl.MakeCurrent(width_px_, height_px_);
  const double n = config_.near_m;
  const double f = config_.far_m;
  const double W = width_px_;
  const double H = height_px_;

  // Exact asymmetric frustum of the pinhole.
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glFrustum(-n * (k.cx_px + 0.5) / k.fx_px, n * (W - 0.5 - k.cx_px) / k.fx_px,
            -n * (H - 0.5 - k.cy_px) / k.fy_px, n * (k.cy_px + 0.5) / k.fy_px, n, f);
  glMatrixMode(GL_MODELVIEW);

  // View: GL eye axes are (x_C, -y_C, -z_C); p_eye = Rv (p_W - p_WC), Rv = diag(1,-1,-1) R_WC^T.
  double R_WC[9];
  core::CameraRotation(sensor, R_WC);
  Mat4 view{};
  const double sign[3] = {1.0, -1.0, -1.0};
  const double c[3] = {sensor.p_WC_m.x, sensor.p_WC_m.y, sensor.p_WC_m.z};
  for (int row = 0; row < 3; ++row) {
    double t = 0.0;
    for (int col = 0; col < 3; ++col) {
      const double rv = sign[row] * R_WC[col * 3 + row];
      view[static_cast<std::size_t>(col * 4 + row)] = rv;
      t -= rv * c[col];
    }
    view[static_cast<std::size_t>(12 + row)] = t;
  }
  view[15] = 1.0;

  // Only the region's pixels: a scissor (GL rows count from the bottom).
  const core::PixelRect region = requested.Grown(0, width_px_, height_px_);
  const std::size_t width = static_cast<std::size_t>(width_px_);
  const std::size_t height = static_cast<std::size_t>(height_px_);
  if (depth_m.size() != width * height) depth_m.assign(width * height, 0.0f);
  if (region.Empty()) return;
  glEnable(GL_SCISSOR_TEST);
  glScissor(region.u0, height_px_ - 1 - region.v1, region.u1 - region.u0 + 1,
            region.v1 - region.v0 + 1);
  glClear(GL_DEPTH_BUFFER_BIT);
  const mjModel* model = world.model();
  const mjData* data = world.data();
  auto draw = [&](const Mesh& mesh, const mjtNum* R, const double p[3], const double s[3]) {
    const Mat4 mv = Multiply(view, ModelMatrix(R, p, s));
    glLoadMatrixd(mv.data());
    Draw(mesh);
  };
  // A geom within the sphere of radius r about p_W is drawn only if the sphere's projection can
  // reach the region (culled geoms have no pixel there, so the region's depth is the same):
  // in the camera frame (x, y, z) = (eye x, -eye y, -eye z), the sphere lies in the box
  // [x +- r] x [y +- r] x [z +- r], whose image spans the extremes of fx x / z + cx (and of
  // fy y / z + cy) over its corners; a box reaching the near plane is always drawn.
  auto outside_region = [&](const mjtNum* p_W, double r) {
    double eye[3];
    for (int row = 0; row < 3; ++row) {
      eye[row] = view[static_cast<std::size_t>(12 + row)];
      for (int col = 0; col < 3; ++col) {
        eye[row] += view[static_cast<std::size_t>(col * 4 + row)] * p_W[col];
      }
    }
    const double x = eye[0], y = -eye[1], z = -eye[2];
    if (z + r < n) return true;  // wholly in front of the near plane: clipped anyway
    if (z - r <= n) return false;
    auto span = [&](double centre, double focal, double principal, double& low, double& high) {
      low = std::numeric_limits<double>::infinity();
      high = -low;
      for (const double along : {centre - r, centre + r}) {
        for (const double depth : {z - r, z + r}) {
          const double pixel = focal * along / depth + principal;
          low = std::min(low, pixel);
          high = std::max(high, pixel);
        }
      }
    };
    double u_low = 0.0, u_high = 0.0, v_low = 0.0, v_high = 0.0;
    span(x, k.fx_px, k.cx_px, u_low, u_high);
    span(y, k.fy_px, k.cy_px, v_low, v_high);
    return u_high < region.u0 - 1.0 || u_low > region.u1 + 1.0 || v_high < region.v0 - 1.0 ||
           v_low > region.v1 + 1.0;
  };
  const bool whole_image =
      region.u0 == 0 && region.v0 == 0 && region.u1 == width_px_ - 1 && region.v1 == height_px_ - 1;
  for (int g = 0; g < model->ngeom; ++g) {
    if (model->geom_rgba[4 * g + 3] <= 0.0f) continue;  // invisible
    if (!whole_image && model->geom_type[g] != mjGEOM_PLANE) {
      const mjtNum* size = model->geom_size + 3 * g;
      double bound_m = size[0];  // sphere
      switch (model->geom_type[g]) {
        case mjGEOM_CAPSULE:
          bound_m = size[0] + size[1];
          break;
        case mjGEOM_CYLINDER:
          bound_m = std::hypot(size[0], size[1]);
          break;
        case mjGEOM_ELLIPSOID:
          bound_m = std::max({size[0], size[1], size[2]});
          break;
        case mjGEOM_BOX:
          bound_m = std::sqrt(size[0] * size[0] + size[1] * size[1] + size[2] * size[2]);
          break;
        default:
          break;
      }
      if (outside_region(data->geom_xpos + 3 * g, bound_m)) continue;
    }
    const mjtNum* R = data->geom_xmat + 9 * g;
    const mjtNum* pos = data->geom_xpos + 3 * g;
    const mjtNum* size = model->geom_size + 3 * g;
    const double p[3] = {pos[0], pos[1], pos[2]};
    switch (model->geom_type[g]) {
      case mjGEOM_PLANE: {
        const double s[3] = {size[0] > 0 ? size[0] : 100.0, size[1] > 0 ? size[1] : 100.0, 1.0};
        draw(impl.quad, R, p, s);
        break;
      }
      case mjGEOM_SPHERE: {
        const double s[3] = {size[0], size[0], size[0]};
        draw(impl.sphere, R, p, s);
        break;
      }
      case mjGEOM_ELLIPSOID: {
        const double s[3] = {size[0], size[1], size[2]};
        draw(impl.sphere, R, p, s);
        break;
      }
      case mjGEOM_CYLINDER: {
        const double s[3] = {size[0], size[0], size[1]};
        draw(impl.cylinder, R, p, s);
        break;
      }
      case mjGEOM_BOX: {
        const double s[3] = {size[0], size[1], size[2]};
        draw(impl.box, R, p, s);
        break;
      }
      case mjGEOM_CAPSULE: {
        // A tube and an outer hemisphere at each end of the axis (local z, half-length size[1]).
        const double r = size[0];
        const double half = size[1];
        const double s_cylinder[3] = {r, r, half};
        draw(impl.tube, R, p, s_cylinder);
        const double s_sphere[3] = {r, r, r};
        for (double end : {-half, half}) {
          const double q[3] = {p[0] + R[2] * end, p[1] + R[5] * end, p[2] + R[8] * end};
          draw(end > 0.0 ? impl.upper_hemisphere : impl.lower_hemisphere, R, q, s_sphere);
        }
        break;
      }
      default:
        break;
    }
  }
  glFinish();
  glDisable(GL_SCISSOR_TEST);

  // Window depth d in [0, 1] to metric z: z = n f / (f - d (f - n)); rows flipped to top-down.
  const void* raw = nullptr;
  double raw_max = 1.0;
  bool top_down = false;
  if (impl.direct_depth) {
    GLint w = 0, h = 0, bytes = 0;
    void* buffer = nullptr;
    if (OSMesaGetDepthBuffer(impl.context, &w, &h, &bytes, &buffer) && buffer != nullptr) {
      raw = buffer;
      raw_max = impl.raw_max;
      top_down = impl.rows_top_down;
    }
  }
  if (raw == nullptr) {
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_px_, height_px_, GL_DEPTH_COMPONENT, GL_FLOAT, impl.read_back.data());
  }
  const double inv_max = 1.0 / raw_max;
  const double a = n * f;
  const double b = f - n;
  const auto u0 = static_cast<std::size_t>(region.u0);
  const auto u1 = static_cast<std::size_t>(region.u1);
  for (auto row = static_cast<std::size_t>(region.v0); row <= static_cast<std::size_t>(region.v1);
       ++row) {
    const std::size_t source_row = top_down ? row : height - 1 - row;
    float* out = depth_m.data() + row * width;
    for (std::size_t u = u0; u <= u1; ++u) {
      const std::size_t index = source_row * width + u;
      const double d = raw != nullptr ? impl.RawDepth(raw, index) * inv_max
                                      : static_cast<double>(impl.read_back[index]);
      out[u] = d >= 1.0 ? 0.0f : static_cast<float>(a / (f - d * b));
    }
  }
  ++renders_;
}

}  // namespace trigait::sim
