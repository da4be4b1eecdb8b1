// CGAL's Voronoi covariance measure feature-edge estimation (Mérigot, Ovsjanikov, Guibas 2011),
// as an outside peer for `sfcnet eval --method vcm`. Reads an ASCII cloud (x y z per line),
// computes the (R, r)-VCM of every point with CGAL::compute_vcm and writes one label per line
// (1 when CGAL::vcm_is_on_feature_edge holds at `threshold`, else 0).
//
// Usage: sfcnet_vcm INPUT.xyz OUTPUT.txt R r threshold
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/vcm_estimate_edges.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Covariance = std::array<double, 6>;

static bool parse(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(out);
}

int main(int argc, char** argv) {
  if (argc != 6) {
    std::cerr << "usage: " << argv[0] << " INPUT.xyz OUTPUT.txt R r threshold\n";
    return 2;
  }
  double R = 0, r = 0, threshold = 0;
  if (!parse(argv[3], R) || !parse(argv[4], r) || !parse(argv[5], threshold) || R <= 0 || r <= 0) {
    std::cerr << "R and r must be positive numbers, threshold a number\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::cerr << argv[1] << ": cannot open\n";
    return 1;
  }
  std::vector<Point> points;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double x, y, z;
    if (!(ls >> x >> y >> z)) {
      std::cerr << argv[1] << ":" << lineno << ": expected three numbers\n";
      return 1;
    }
    points.emplace_back(x, y, z);
  }
  if (points.empty()) {
    std::cerr << argv[1] << ": no point\n";
    return 1;
  }
  std::vector<Covariance> cov;
  CGAL::compute_vcm(points, cov, R, r, CGAL::parameters::geom_traits(Kernel()));
  std::ofstream out(argv[2]);
  for (Covariance& c : cov) out << (CGAL::vcm_is_on_feature_edge(c, threshold) ? 1 : 0) << '\n';
  return out ? 0 : 1;
}
