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
  rust::Box<sfcnet::rs::Detection> d = sfcnet::rs::detect(rust::Slice<const float>(xyz.data(), xyz.size()), 24, -1.0f);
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
  CHECK(std::string(sfcnet::rs::version()) == "0.1.0");
  // Errors become exceptions carrying the library's message.
  bool thrown = false;
  try {
    const float two[6] = {0, 0, 0, 1, 1, 1};
    sfcnet::rs::detect(rust::Slice<const float>(two, 6), 24, -1.0f);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("at least 3") != std::string::npos;
  }
  CHECK(thrown);
  thrown = false;
  try {
    const float bad[4] = {0, 0, 0, 1};
    sfcnet::rs::detect(rust::Slice<const float>(bad, 4), 24, -1.0f);
  } catch (const rust::Error& e) {
    thrown = std::string(e.what()).find("multiple of 3") != std::string::npos;
  }
  CHECK(thrown);
  if (failures) return 1;
  std::printf("test_cxx: all checks passed\n");
  return 0;
}
