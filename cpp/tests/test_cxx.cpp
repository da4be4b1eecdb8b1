// The C++ API through cxx: owned results, slices, exceptions from Rust's Result.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rust/cxx.h"
#include "sfcnet/src/cxx_bridge.rs.h"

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
  CHECK(def.method == 1 && def.passes == 3 && def.thin == -1 && def.refine && def.threshold < 0);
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
  if (failures) return 1;
  std::printf("test_cxx: all checks passed\n");
  return 0;
}
