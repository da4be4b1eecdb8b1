// Concurrency: 8 threads at once, half through the C ABI and half through the C++ API, each on
// its own cloud, must get exactly (byte for byte) the answers of the same calls made one at a
// time; and the C ABI's last-error message belongs to the thread that failed. Also built with
// ThreadSanitizer by the test script.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "sfcnet/sfcnet.h"
#include "sfcnet/sfcnet.hpp"

namespace {

std::atomic<int> failures{0};
#define CHECK(c)                                                                      \
  do {                                                                                \
    if (!(c)) {                                                                       \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #c);     \
      ++failures;                                                                     \
    }                                                                                 \
  } while (0)

constexpr int kThreads = 8;

/// A box with sides 2 × (1 + t/4) × (1 + t/8), turned by t/5 radians about z, sampled on a
/// grid per face: a different cloud per thread.
std::vector<float> box(int t) {
  const float s[3] = {1.0f, 0.5f + t / 8.0f, 0.5f + t / 16.0f};
  const float c = std::cos(t / 5.0f), sn = std::sin(t / 5.0f);
  std::vector<float> xyz;
  const int g = 24;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < g; ++a)
        for (int b = 0; b < g; ++b) {
          float q[3];
          q[axis] = side ? 1.0f : -1.0f;
          q[(axis + 1) % 3] = -1.0f + (2.0f * a + 1.0f) / g;
          q[(axis + 2) % 3] = -1.0f + (2.0f * b + 1.0f) / g;
          for (int k = 0; k < 3; ++k) q[k] *= s[k];
          xyz.insert(xyz.end(), {c * q[0] - sn * q[1], sn * q[0] + c * q[1], q[2]});
        }
  return xyz;
}

struct Answer {
  std::vector<std::uint8_t> labels;
  std::vector<float> consolidated;
  bool operator==(const Answer& o) const {
    return labels == o.labels && consolidated.size() == o.consolidated.size() &&
           std::memcmp(consolidated.data(), o.consolidated.data(), consolidated.size() * sizeof(float)) == 0;
  }
};

/// Detection with the defaults through the C ABI (even `t`) or the C++ API (odd `t`).
Answer run(int t, const std::vector<float>& xyz) {
  Answer a;
  const std::size_t n = xyz.size() / 3;
  if (t % 2 == 0) {
    sfcnet_params p;
    sfcnet_params_default(&p);
    sfcnet_result* r = nullptr;
    if (sfcnet_detect(&p, xyz.data(), n, 12, &r) != SFCNET_OK) {
      std::fprintf(stderr, "thread %d: %s\n", t, sfcnet_last_error());
      ++failures;
      return a;
    }
    a.labels.assign(sfcnet_result_labels(r), sfcnet_result_labels(r) + n);
    a.consolidated.assign(sfcnet_result_consolidated(r), sfcnet_result_consolidated(r) + 3 * n);
    sfcnet_result_free(r);
  } else {
    const rust::Box<sfcnet::rs::Detection> d = sfcnet::detect(xyz);
    a.labels.assign(d->labels().begin(), d->labels().end());
    a.consolidated.assign(d->consolidated().begin(), d->consolidated().end());
  }
  return a;
}

}  // namespace

int main() {
  std::vector<std::vector<float>> clouds;
  std::vector<Answer> alone;
  for (int t = 0; t < kThreads; ++t) {
    clouds.push_back(box(t));
    alone.push_back(run(t, clouds.back()));
    CHECK(!alone.back().labels.empty());
  }
  // The C ABI and the C++ API answer alike one at a time.
  CHECK(run(0, clouds[1]) == alone[1]);

  std::vector<Answer> together(kThreads);
  std::vector<std::string> errors(kThreads);
  std::atomic<int> ready{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t) {
    pool.emplace_back([&, t] {
      ++ready;
      while (ready < kThreads) std::this_thread::yield();  // start together
      // A failing call of this thread's own (stride 4 + t, too short) leaves this thread's
      // message, whatever the other threads do meanwhile.
      sfcnet_params p;
      sfcnet_params_default(&p);
      sfcnet_result* r = nullptr;
      const std::size_t stride = 4 + static_cast<std::size_t>(t % 2) * 4;
      CHECK(sfcnet_detect(&p, clouds[t].data(), 3, stride, &r) == SFCNET_ERROR_INVALID_ARGUMENT);
      together[t] = run(t, clouds[t]);
      errors[t] = sfcnet_last_error();
      for (int again = 0; again < 2; ++again) CHECK(run(t, clouds[t]) == alone[t]);
    });
  }
  for (auto& th : pool) th.join();
  for (int t = 0; t < kThreads; ++t) {
    CHECK(together[t] == alone[t]);
    if (t % 2 == 0) {
      CHECK(errors[t].empty());  // the successful C call after the failing one cleared it
    } else {                     // the C++ calls leave the C ABI's message alone
      const std::string want = "stride_bytes " + std::to_string(4 + (t % 2) * 4);
      CHECK(errors[t].find(want) != std::string::npos);
    }
  }
  // The message is per thread: set here, untouched by another thread's success.
  sfcnet_params p;
  sfcnet_params_default(&p);
  sfcnet_result* r = nullptr;
  CHECK(sfcnet_detect(&p, clouds[0].data(), 3, 4, &r) == SFCNET_ERROR_INVALID_ARGUMENT);
  std::thread other([&] {
    sfcnet_result* mine = nullptr;
    CHECK(sfcnet_detect(&p, clouds[1].data(), clouds[1].size() / 3, 12, &mine) == SFCNET_OK);
    CHECK(sfcnet_last_error()[0] == '\0');
    sfcnet_result_free(mine);
  });
  other.join();
  CHECK(std::string(sfcnet_last_error()).find("stride_bytes 4") != std::string::npos);
  if (failures) return 1;
  std::printf("test_threads: %d threads agree with one at a time\n", kThreads);
  return 0;
}
