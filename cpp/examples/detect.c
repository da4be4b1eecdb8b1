/* Minimal C use of sfcnet: detect the sharp points of a cloud read from an XYZ text file.
 * Usage: detect_c POINTS.xyz   (prints the number of sharp points) */
#include <stdio.h>
#include <stdlib.h>

#include <sfcnet/sfcnet.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s POINTS.xyz\n", argv[0]);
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
  sfcnet_result_free(result);
  free(xyz);
  return 0;
}
