/* Minimal C use of sfcnet: detect the sharp points of a cloud read from an XYZ text file.
 * Usage: detect_c POINTS.xyz [CONSOLIDATED.xyz]
 * Prints the number of sharp points; writes the consolidated positions when asked. */
#include <stdio.h>
#include <stdlib.h>

#include <sfcnet/sfcnet.h>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    fprintf(stderr, "usage: %s POINTS.xyz [CONSOLIDATED.xyz]\n", argv[0]);
    return 2;
  }
  FILE* f = fopen(argv[1], "r");
  if (!f) {
    perror(argv[1]);
    return 1;
  }
  size_t n = 0, cap = 1024;
  float* xyz = malloc(3 * cap * sizeof(float));
  while (xyz && fscanf(f, "%f %f %f", &xyz[3 * n], &xyz[3 * n + 1], &xyz[3 * n + 2]) == 3) {
    if (++n == cap) {
      cap *= 2;
      float* grown = realloc(xyz, 3 * cap * sizeof(float));
      if (!grown) break;
      xyz = grown;
    }
  }
  fclose(f);
  sfcnet_params params;
  sfcnet_params_default(&params);
  sfcnet_result* result = NULL;
  if (sfcnet_detect(&params, xyz, n, 3 * sizeof(float), &result) != SFCNET_OK) {
    fprintf(stderr, "sfcnet: %s\n", sfcnet_last_error());
    free(xyz);
    return 1;
  }
  printf("%zu of %zu points sharp\n", sfcnet_result_sharp_count(result), sfcnet_result_size(result));
  if (argc == 3) {
    FILE* out = fopen(argv[2], "w");
    if (!out) {
      perror(argv[2]);
      sfcnet_result_free(result);
      free(xyz);
      return 1;
    }
    const float* c = sfcnet_result_consolidated(result);
    for (size_t i = 0; i < n; i++) fprintf(out, "%.9g %.9g %.9g\n", c[3 * i], c[3 * i + 1], c[3 * i + 2]);
    fclose(out);
  }
  sfcnet_result_free(result);
  free(xyz);
  return 0;
}
