/* sfcnet's C++ API: the cxx bridge (namespace sfcnet::rs, generated from src/frontends/cxx_bridge.rs)
 * and a few conveniences. Every result is owned by a rust::Box (RAII); every failure throws
 * rust::Error (a std::exception) whose what() is the library's message. The PCL layer
 * (sfcnet/pcl/...) is built on it. C programs use sfcnet/sfcnet.h instead. */
#ifndef SFCNET_HPP
#define SFCNET_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "rust/cxx.h"
#include "sfcnet/src/frontends/cxx_bridge.rs.h"

namespace sfcnet {

/// Detection methods, the values of `rs::Config::method`.
enum class Method : std::uint32_t {
  Classic = 0,  ///< the covariance-based detector (no displacement)
  Learned = 1,  ///< the learned detector (the embedded model by default), which consolidates
};

/// Every interface's default detection options (the learned method, the embedded model).
inline rs::Config defaultConfig() { return rs::default_config(); }

/// The default options with another method.
inline rs::Config configFor(Method m) {
  rs::Config c = rs::default_config();
  c.method = static_cast<std::uint32_t>(m);
  return c;
}

/// Packed `x y z` floats as the slice the API reads (no copy).
inline rust::Slice<const float> xyzSlice(const std::vector<float>& xyz) {
  return rust::Slice<const float>(xyz.data(), xyz.size());
}

/// Detection (labels, scores, displacements, consolidated positions) of packed points.
inline rust::Box<rs::Detection> detect(const std::vector<float>& xyz, const rs::Config& c = defaultConfig()) {
  return rs::detect(xyzSlice(xyz), c);
}

/// Segments and circles/arcs fitted to the consolidated sharp points of packed points.
inline rust::Box<rs::Primitives> extract(const std::vector<float>& xyz, const rs::Config& c = defaultConfig(),
                                         const rs::ExtractConfig& e = rs::default_extract_config()) {
  return rs::extract(xyzSlice(xyz), c, e);
}

/// The crease graph (curves meeting at shared corners) of packed points, as `sfcnet graph`.
inline rust::Box<rs::CreaseGraph> creaseGraph(const std::vector<float>& xyz, const rs::Config& c = defaultConfig()) {
  return rs::crease_graph(xyzSlice(xyz), c);
}

/// The reconstruction hand-off of packed points, subsampled to `n_points` (0: all).
inline rust::Box<rs::Handoff> handoff(const std::vector<float>& xyz, std::size_t n_points = 0,
                                      const rs::Config& c = defaultConfig()) {
  return rs::handoff(xyzSlice(xyz), c, n_points);
}

}  // namespace sfcnet

#endif
