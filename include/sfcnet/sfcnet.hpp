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

}  // namespace sfcnet

#endif
