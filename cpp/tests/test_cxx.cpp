// The C++ API through cxx: owned results, slices, exceptions from Rust's Result.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sfcnet/sfcnet.hpp"

static int failures = 0;
#define CHECK(c)                                                    \
  do {                                                              \
    if (!(c)) {                                                     \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #c); \
      ++failures;                                                   \
    }                                                               \
  } while (0)

int main() {
  // A cube [-1,1]^3 sampled on a 30×30 grid per face: points next to an edge are sharp.
  std::vector<float> xyz;
  const int g = 30;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < g; ++a)
        for (int b = 0; b < g; ++b) {
          float q[3];
          q[axis] = side ? 1.0f : -1.0f;
          q[(axis + 1) % 3] = -1.0f + (2.0f * a + 1.0f) / g;
          q[(axis + 2) % 3] = -1.0f + (2.0f * b + 1.0f) / g;
          xyz.insert(xyz.end(), q, q + 3);
        }
  // The classic detector on a noise-free cube: every point next to an edge, none far from one.
  sfcnet::rs::Config classic = sfcnet::rs::default_config();
  classic.method = 0;
  const rust::Slice<const float> cube(xyz.data(), xyz.size());
  rust::Box<sfcnet::rs::Detection> d = sfcnet::rs::detect(cube, classic);
  CHECK(d->size() == xyz.size() / 3);
  const auto labels = d->labels();
  std::size_t near = 0, near_hit = 0, far_hit = 0;
  for (std::size_t i = 0; i < d->size(); ++i) {
    float a[3] = {std::fabs(xyz[3 * i]), std::fabs(xyz[3 * i + 1]), std::fabs(xyz[3 * i + 2])};
    const float hi = std::fmax(a[0], std::fmax(a[1], a[2])), lo = std::fmin(a[0], std::fmin(a[1], a[2]));
    const float edge = 1.0f - (a[0] + a[1] + a[2] - hi - lo);
    if (edge < 0.04f) {
      ++near;
      near_hit += labels[i];
    }
    if (edge > 0.3f) far_hit += labels[i];
  }
  CHECK(near > 0 && near_hit == near);
  CHECK(far_hit == 0);
  CHECK(d->consolidated().size() == xyz.size());
  CHECK(d->displacements().size() == xyz.size());
  // The defaults are every interface's: the learned method, which moves sharp points.
  const sfcnet::rs::Config def = sfcnet::rs::default_config();
  CHECK(def.method == 1 && def.passes == 2 && def.thin == -1 && def.refine && def.threshold < 0);
  rust::Box<sfcnet::rs::Detection> l = sfcnet::rs::detect(cube, def);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < l->size(); ++i) {
    const float* dv = &l->displacements()[3 * i];
    if (l->labels()[i] && std::fabs(dv[0]) + std::fabs(dv[1]) + std::fabs(dv[2]) > 0) ++moved;
    if (!l->labels()[i]) CHECK(dv[0] == 0 && dv[1] == 0 && dv[2] == 0);
  }
  CHECK(l->sharp_count() > 0 && moved > l->sharp_count() / 2);
  CHECK(std::string(sfcnet::rs::version()) == "0.2.0");
  // Errors become exceptions carrying the library's message.
  bool thrown = false;
  try {
    const float two[6] = {0, 0, 0, 1, 1, 1};
    sfcnet::rs::detect(rust::Slice<const float>(two, 6), classic);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("at least 3") != std::string::npos;
  }
  CHECK(thrown);
  thrown = false;
  try {
    const float bad[4] = {0, 0, 0, 1};
    sfcnet::rs::detect(rust::Slice<const float>(bad, 4), classic);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("multiple of 3") != std::string::npos;
  }
  CHECK(thrown);
  thrown = false;
  try {
    sfcnet::rs::Config wrong = def;
    wrong.passes = 0;
    sfcnet::rs::detect(cube, wrong);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("passes") != std::string::npos;
  }
  CHECK(thrown);
  // Extraction with the classic detector: the 12 edges of the cube are 12 segments along the
  // axes, each about 2 long (the cube's edges, known by construction).
  const std::vector<float> cubev(xyz.begin(), xyz.end());
  rust::Box<sfcnet::rs::Primitives> prims = sfcnet::extract(cubev, classic);
  std::size_t axis_segments = 0;
  for (const sfcnet::rs::Primitive& p : prims->primitives()) {
    if (p.kind != 0) continue;
    double d[3], len = 0;
    for (int c = 0; c < 3; ++c) d[c] = p.end[c] - p.start[c], len += d[c] * d[c];
    len = std::sqrt(len);
    const double along = std::fmax(std::fabs(d[0]), std::fmax(std::fabs(d[1]), std::fabs(d[2])));
    if (along > 0.99 * len && len > 1.5 && len < 2.2) ++axis_segments;
  }
  CHECK(axis_segments >= 12);
  CHECK(prims->assignment().size() == cubev.size() / 3);
  // The crease graph of the classic detection: the cube's 12 edges as segments meeting three by
  // three at its 8 corners, within 0.05 of (+-1, +-1, +-1) (the unmoved sharp band lies a row
  // inside the edges); a segment's ends are its corners' positions.
  rust::Box<sfcnet::rs::CreaseGraph> graph = sfcnet::creaseGraph(cubev, classic);
  CHECK(graph->curves().size() == 12);
  CHECK(graph->corner_positions().size() == 3 * 8);
  for (std::size_t k = 0; k + 2 < graph->corner_positions().size(); k += 3)
    for (int a = 0; a < 3; ++a) CHECK(std::fabs(std::fabs(graph->corner_positions()[k + a]) - 1.0) < 0.05);
  for (const sfcnet::rs::GraphCurve& c : graph->curves()) {
    CHECK(c.kind == 0 && c.start_corner >= 0 && c.end_corner >= 0);
    if (c.start_corner < 0 || c.end_corner < 0) continue;
    for (int a = 0; a < 3; ++a) {
      CHECK(c.start[a] == graph->corner_positions()[3 * c.start_corner + a]);
      CHECK(c.end[a] == graph->corner_positions()[3 * c.end_corner + a]);
    }
  }
  CHECK(graph->assignment().size() == cubev.size() / 3);
  CHECK(std::string(graph->json()).find("\"format\":\"sfcnet-crease-graph\"") != std::string::npos);
  // The hand-off: every point, unit normals pointing out of the cube (the outward direction of
  // a face point is its axis of largest magnitude).
  rust::Box<sfcnet::rs::Handoff> h = sfcnet::handoff(cubev, 0, classic);
  CHECK(h->size() == cubev.size() / 3 && h->normals().size() == cubev.size() && h->sharp().size() == h->size());
  std::size_t outward = 0;
  for (std::size_t i = 0; i < h->size(); ++i) {
    const float* p = &h->positions()[3 * i];
    const float* q = &h->normals()[3 * i];
    int a = 0;
    for (int c = 1; c < 3; ++c)
      if (std::fabs(p[c]) > std::fabs(p[a])) a = c;
    CHECK(std::fabs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1.0f) < 1e-4f);
    outward += q[a] * p[a] > 0.5f;
  }
  CHECK(outward > 9 * h->size() / 10);
  rust::Box<sfcnet::rs::Handoff> sub = sfcnet::handoff(cubev, 1000, classic);
  CHECK(sub->size() == 1000);
  // Non-finite points: skipped by default (smooth, unmoved), or an error naming the point.
  std::vector<float> holed = cubev;
  holed[3 * 7] = std::nanf("");
  CHECK(classic.skip_non_finite);
  sfcnet::rs::Config strict = classic;
  strict.skip_non_finite = false;
  thrown = false;
  try {
    sfcnet::detect(holed, strict);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("point 7") != std::string::npos;
  }
  CHECK(thrown);
  rust::Box<sfcnet::rs::Detection> hd = sfcnet::detect(holed, classic);
  CHECK(hd->size() == cubev.size() / 3 && hd->labels()[7] == 0 && std::isnan(hd->consolidated()[21]));
  // An unknown method and a missing model file are errors, not silent defaults.
  sfcnet::rs::Config unknown = def;
  unknown.method = 7;
  thrown = false;
  try {
    sfcnet::detect(cubev, unknown);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("config.method") != std::string::npos;
  }
  CHECK(thrown);
  sfcnet::rs::Config missing = def;
  missing.model = "/nonexistent/model.sfm";
  thrown = false;
  try {
    sfcnet::detect(cubev, missing);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("nonexistent") != std::string::npos;
  }
  CHECK(thrown);
  // Files: the cube as XYZ text (%.9g names every float exactly) detected to LAS gives the
  // array's sharp count; a missing file is an error naming it.
  if (std::FILE* f = std::fopen("test_cxx_cube.xyz", "w")) {
    for (std::size_t i = 0; i < xyz.size(); i += 3) std::fprintf(f, "%.9g %.9g %.9g\n", xyz[i], xyz[i + 1], xyz[i + 2]);
    std::fclose(f);
    CHECK(sfcnet::rs::detect_file("test_cxx_cube.xyz", "test_cxx_cube.laz", classic) == d->sharp_count());
    std::remove("test_cxx_cube.xyz");
    std::remove("test_cxx_cube.laz");
  } else {
    CHECK(false);
  }
  thrown = false;
  try {
    sfcnet::rs::detect_file("no_such_cloud.e57", "out.ply", def);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("no_such_cloud.e57") != std::string::npos;
  }
  CHECK(thrown);
  if (failures) return 1;
  std::printf("test_cxx: all checks passed\n");
  return 0;
}
