/* sfcnet C++ convenience layer over the C ABI (header-only): RAII ownership of results and
 * exceptions instead of status codes. */
#ifndef SFCNET_HPP
#define SFCNET_HPP

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "sfcnet/sfcnet.h"

namespace sfcnet {

/// Thrown when a C call fails; what() is the library's message.
class Error : public std::runtime_error {
 public:
  Error(sfcnet_status status, const std::string& message) : std::runtime_error(message), status_(status) {}
  /// The C status code.
  sfcnet_status status() const noexcept { return status_; }

 private:
  sfcnet_status status_;
};

/// Detection parameters with the library's defaults.
inline sfcnet_params defaultParams() {
  sfcnet_params p;
  sfcnet_params_default(&p);
  return p;
}

/// An owned detection result (moves, does not copy).
class Result {
 public:
  /// Runs detection on `n` points of 3 floats, `stride` bytes apart.
  Result(const sfcnet_params& params, const float* xyz, std::size_t n, std::size_t stride) {
    sfcnet_result* raw = nullptr;
    const sfcnet_status st = sfcnet_detect(&params, xyz, n, stride, &raw);
    if (st != SFCNET_OK) throw Error(st, sfcnet_last_error());
    handle_.reset(raw);
  }
  std::size_t size() const noexcept { return sfcnet_result_size(handle_.get()); }
  std::size_t sharpCount() const noexcept { return sfcnet_result_sharp_count(handle_.get()); }
  /// 1 for sharp points, 0 otherwise; `size()` entries.
  const std::uint8_t* labels() const noexcept { return sfcnet_result_labels(handle_.get()); }
  /// Sharpness scores in [0,1].
  const float* scores() const noexcept { return sfcnet_result_scores(handle_.get()); }
  /// Displacements, 3 floats per point.
  const float* displacements() const noexcept { return sfcnet_result_displacements(handle_.get()); }
  /// Consolidated positions, 3 floats per point.
  const float* consolidated() const noexcept { return sfcnet_result_consolidated(handle_.get()); }

 private:
  struct Free {
    void operator()(sfcnet_result* r) const noexcept { sfcnet_result_free(r); }
  };
  std::unique_ptr<sfcnet_result, Free> handle_;
};

/// Owned extracted primitives (moves, does not copy): `sfcnet_extract`'s result.
class Primitives {
 public:
  /// Detects, consolidates and extracts primitives from `n` points, `stride` bytes apart.
  Primitives(const sfcnet_params& params, const float* xyz, std::size_t n, std::size_t stride) {
    sfcnet_primitives* raw = nullptr;
    const sfcnet_status st = sfcnet_extract(&params, xyz, n, stride, &raw);
    if (st != SFCNET_OK) throw Error(st, sfcnet_last_error());
    handle_.reset(raw);
  }
  std::size_t count() const noexcept { return sfcnet_primitives_count(handle_.get()); }
  /// Primitive `i`.
  sfcnet_primitive get(std::size_t i) const {
    sfcnet_primitive p;
    const sfcnet_status st = sfcnet_primitives_get(handle_.get(), i, &p);
    if (st != SFCNET_OK) throw Error(st, sfcnet_last_error());
    return p;
  }
  /// Per input point, the index of its primitive or -1.
  const std::int64_t* assignment() const noexcept { return sfcnet_primitives_assignment(handle_.get()); }

 private:
  struct Free {
    void operator()(sfcnet_primitives* p) const noexcept { sfcnet_primitives_free(p); }
  };
  std::unique_ptr<sfcnet_primitives, Free> handle_;
};

/// An owned reconstruction hand-off cloud (moves, does not copy): `sfcnet_handoff`'s result.
class HandoffCloud {
 public:
  /// The hand-off of `n` points, `stride` bytes apart, subsampled to `n_points` (0: all).
  HandoffCloud(const sfcnet_params& params, const float* xyz, std::size_t n, std::size_t stride,
               std::size_t n_points) {
    sfcnet_cloud* raw = nullptr;
    const sfcnet_status st = sfcnet_handoff(&params, xyz, n, stride, n_points, &raw);
    if (st != SFCNET_OK) throw Error(st, sfcnet_last_error());
    handle_.reset(raw);
  }
  std::size_t size() const noexcept { return sfcnet_cloud_size(handle_.get()); }
  /// Positions, 3 floats per point.
  const float* positions() const noexcept { return sfcnet_cloud_positions(handle_.get()); }
  /// Unit normals, 3 floats per point.
  const float* normals() const noexcept { return sfcnet_cloud_normals(handle_.get()); }
  /// 1 for sharp points, 0 otherwise.
  const std::uint8_t* sharp() const noexcept { return sfcnet_cloud_sharp(handle_.get()); }

 private:
  struct Free {
    void operator()(sfcnet_cloud* c) const noexcept { sfcnet_cloud_free(c); }
  };
  std::unique_ptr<sfcnet_cloud, Free> handle_;
};

}  // namespace sfcnet

#endif
