/* sfcnet::DetectorOptions: the detection setters and getters that every sfcnet PCL filter has,
 * with the library's defaults (every interface's: the learned method, the embedded model). */
#pragma once

#include <string>

#include "sfcnet/sfcnet.hpp"

namespace sfcnet {

/// Detection options of a PCL filter, kept as the C++ API's `rs::Config`.
class DetectorOptions {
 public:
  DetectorOptions() : config_(defaultConfig()) { config_.skip_non_finite = true; }

  /// Detection method (default Method::Learned, as every interface).
  void setMethod(Method m) { config_.method = static_cast<std::uint32_t>(m); }
  Method getMethod() const { return static_cast<Method>(config_.method); }
  /// Learned: a model file (default empty: the model embedded in the library).
  void setModelFile(const std::string& path) { config_.model = rust::String(path); }
  std::string getModelFile() const { return std::string(config_.model); }
  /// Classic: neighbours per point (≥ 3, default 24).
  void setKSearch(int k) { config_.k = static_cast<std::uint32_t>(k); }
  int getKSearch() const { return static_cast<int>(config_.k); }
  /// A fixed threshold (learned: probability in (0,1); classic: score in [0,1]); negative, the
  /// default, selects the model's own (classic: the adaptive rule).
  void setThreshold(float t) { config_.threshold = t; }
  float getThreshold() const { return config_.threshold; }
  /// Classic, adaptive rule: the lowest threshold and the spread in robust deviations.
  void setAdaptiveThreshold(float floor, float spread) {
    config_.adaptive_floor = floor;
    config_.adaptive_spread = spread;
  }
  float getAdaptiveFloor() const { return config_.adaptive_floor; }
  float getAdaptiveSpread() const { return config_.adaptive_spread; }
  /// Learned: test-time passes (1 to 16, default 2; 1 is the plain network; N passes, up to N
  /// times the time).
  void setPasses(int n) { config_.passes = static_cast<std::uint32_t>(n); }
  int getPasses() const { return static_cast<int>(config_.passes); }
  /// Learned: clouds of more points are subsampled for the network as if only `n` had been
  /// drawn, its training density (-1, the default: the model's mean training cloud size; 0:
  /// every occupied voxel). Every point is still labelled.
  void setThin(long long n) { config_.thin = static_cast<std::int64_t>(n); }
  long long getThin() const { return static_cast<long long>(config_.thin); }
  /// Learned: re-decide each label as the distance test it is defined by, against the crease
  /// lines of the consolidated points (default true; false: the network's probability).
  void setRefine(bool on) { config_.refine = on; }
  bool getRefine() const { return config_.refine; }
  /// All options at once (`skip_non_finite` is always on inside a filter: NaN points of
  /// organised clouds are smooth and stay where they are).
  void setConfig(const rs::Config& c) {
    config_ = c;
    config_.skip_non_finite = true;
  }
  const rs::Config& getConfig() const { return config_; }

 protected:
  rs::Config config_;
};

}  // namespace sfcnet
