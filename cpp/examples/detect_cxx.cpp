// Minimal C++ use of sfcnet: detect and consolidate a cloud read from an XYZ text file.
// Usage: detect_cxx POINTS.xyz [CONSOLIDATED.xyz]
// Prints the number of sharp points; writes the consolidated positions when asked.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <vector>

#include <sfcnet/sfcnet.hpp>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: " << argv[0] << " POINTS.xyz [CONSOLIDATED.xyz]\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::cerr << argv[1] << ": cannot open\n";
    return 1;
  }
  std::vector<float> xyz;
  float x, y, z;
  while (in >> x >> y >> z) xyz.insert(xyz.end(), {x, y, z});
  try {
    const rust::Box<sfcnet::rs::Detection> d = sfcnet::detect(xyz);  // every interface's defaults
    std::printf("%zu of %zu points sharp\n", d->sharp_count(), d->size());
    if (argc == 3) {
      std::FILE* out = std::fopen(argv[2], "w");
      if (!out) {
        std::perror(argv[2]);
        return 1;
      }
      const auto c = d->consolidated();
      for (std::size_t i = 0; i < d->size(); ++i) std::fprintf(out, "%.9g %.9g %.9g\n", c[3 * i], c[3 * i + 1], c[3 * i + 2]);
      std::fclose(out);
    }
  } catch (const rust::Error& e) {
    std::cerr << "sfcnet: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
