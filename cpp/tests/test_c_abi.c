/* C ABI tests: correct use on a cube whose sharp set is known by hand, and every documented
 * misuse returning its status. Plain C99; exits non-zero on the first failure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sfcnet/sfcnet.h"

static int failures = 0;
#define CHECK(cond)                                                       \
  do {                                                                    \
    if (!(cond)) {                                                        \
      fprintf(stderr, "%s:%d: CHECK failed: %s (last error: %s)\n", __FILE__, __LINE__, #cond, \
              sfcnet_last_error());                                       \
      failures++;                                                         \
    }                                                                     \
  } while (0)

/* A PCL-like point: x y z and one padding float (stride 16, as pcl::PointXYZ). */
typedef struct { float x, y, z, pad; } point4;

/* 6 faces of the cube [-1,1]^3, a 40×40 grid on each, cell centres. */
#define G 40
#define N (6 * G * G)

static void cube(float *xyz) {
  size_t i = 0;
  for (int axis = 0; axis < 3; axis++)
    for (int side = 0; side < 2; side++)
      for (int a = 0; a < G; a++)
        for (int b = 0; b < G; b++) {
          float u = -1.0f + (2.0f * a + 1.0f) / G, v = -1.0f + (2.0f * b + 1.0f) / G;
          float p[3];
          p[axis] = side ? 1.0f : -1.0f;
          p[(axis + 1) % 3] = u;
          p[(axis + 2) % 3] = v;
          memcpy(xyz + 3 * i, p, sizeof p);
          i++;
        }
}

/* Distance to the nearest cube edge for a point on a face: 1 - second largest |coordinate|. */
static float edge_distance(const float *p) {
  float a[3] = {fabsf(p[0]), fabsf(p[1]), fabsf(p[2])};
  float hi = fmaxf(a[0], fmaxf(a[1], a[2]));
  float lo = fminf(a[0], fminf(a[1], a[2]));
  float mid = a[0] + a[1] + a[2] - hi - lo;
  return 1.0f - mid;
}

int main(void) {
  static float xyz[3 * N];
  static point4 pcl[N];
  cube(xyz);
  for (size_t i = 0; i < N; i++) pcl[i] = (point4){xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], 7.0f};

  CHECK(strcmp(sfcnet_version(), "0.2.0") == 0);
  CHECK(sfcnet_version_number() == 200);
  CHECK(sfcnet_abi_version() == SFCNET_ABI_VERSION);

  sfcnet_params params;
  CHECK(sfcnet_params_default(&params) == SFCNET_OK);
  CHECK(params.k == 24 && params.threshold < 0.0f && params.skip_non_finite == 1);
  /* Every interface's default is the learned method with the embedded model; the checks on the
     noise-free cube below are the classic detector's. */
  CHECK(params.method == SFCNET_METHOD_LEARNED && params.passes == 2 && params.thin == -1 && params.refine == 1);
  params.method = SFCNET_METHOD_CLASSIC;

  /* Correct use: edges found, face centres smooth. */
  sfcnet_result *r = NULL;
  CHECK(sfcnet_detect(&params, xyz, N, 12, &r) == SFCNET_OK);
  CHECK(r != NULL);
  CHECK(sfcnet_result_size(r) == N);
  const uint8_t *labels = sfcnet_result_labels(r);
  const float *scores = sfcnet_result_scores(r);
  const float *disp = sfcnet_result_displacements(r);
  const float *cons = sfcnet_result_consolidated(r);
  size_t near = 0, near_hit = 0, far_hit = 0, sharp = 0;
  for (size_t i = 0; i < N; i++) {
    float d = edge_distance(xyz + 3 * i);
    if (d < 0.03f) { near++; near_hit += labels[i]; }
    if (d > 0.3f) far_hit += labels[i];
    sharp += labels[i];
    CHECK(scores[i] >= 0.0f && scores[i] <= 1.0f);
    CHECK(disp[3 * i] == 0.0f && cons[3 * i + 1] == xyz[3 * i + 1]); /* classic: no displacement */
  }
  CHECK(sharp == sfcnet_result_sharp_count(r));
  CHECK(near > 0 && near_hit == near);
  CHECK(far_hit == 0);

  /* A PCL PointXYZ cloud (stride 16) gives the same labels without a copy on the caller side. */
  sfcnet_result *r16 = NULL;
  CHECK(sfcnet_detect(&params, &pcl[0].x, N, sizeof(point4), &r16) == SFCNET_OK);
  CHECK(memcmp(sfcnet_result_labels(r16), labels, N) == 0);
  sfcnet_result_free(r16);

  /* NaN points: skipped and labelled smooth by default, an error when asked. */
  xyz[3 * 5 + 1] = NAN;
  sfcnet_result *rn = NULL;
  CHECK(sfcnet_detect(&params, xyz, N, 12, &rn) == SFCNET_OK);
  CHECK(sfcnet_result_labels(rn)[5] == 0);
  CHECK(isnan(sfcnet_result_consolidated(rn)[3 * 5 + 1]));
  sfcnet_result_free(rn);
  params.skip_non_finite = 0;
  CHECK(sfcnet_detect(&params, xyz, N, 12, &rn) == SFCNET_ERROR_NON_FINITE);
  CHECK(rn == NULL);
  CHECK(strstr(sfcnet_last_error(), "point 5") != NULL);
  params.skip_non_finite = 1;

  /* Misuse. */
  CHECK(sfcnet_detect(&params, xyz, N, 12, NULL) == SFCNET_ERROR_NULL_POINTER);
  CHECK(sfcnet_detect(&params, NULL, N, 12, &rn) == SFCNET_ERROR_NULL_POINTER && rn == NULL);
  CHECK(sfcnet_detect(&params, xyz, 0, 12, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(sfcnet_last_error(), "n is 0") != NULL);
  CHECK(sfcnet_detect(&params, xyz, N, 8, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(sfcnet_detect(&params, xyz, N, 13, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(sfcnet_detect(&params, xyz, 2, 12, &rn) == SFCNET_ERROR_DETECTION);
  sfcnet_params bad = params;
  bad.k = 1;
  CHECK(sfcnet_detect(&bad, xyz, N, 12, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(sfcnet_last_error(), "k") != NULL);
  bad = params;
  bad.method = 42;
  CHECK(sfcnet_detect(&bad, xyz, N, 12, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(sfcnet_params_default(NULL) == SFCNET_ERROR_NULL_POINTER);
  /* A configuration of another layout is refused before anything past its size is read: a
     wrong size, NULL, and the 0.1 layout (no size field; its first fields read as a size). */
  bad = params;
  bad.struct_size = sizeof(sfcnet_params) - 8;
  CHECK(sfcnet_detect(&bad, xyz, N, 12, &rn) == SFCNET_ERROR_INVALID_ARGUMENT && rn == NULL);
  CHECK(strstr(sfcnet_last_error(), "struct_size") != NULL);
  CHECK(sfcnet_detect(NULL, xyz, N, 12, &rn) == SFCNET_ERROR_NULL_POINTER && rn == NULL);
  CHECK(strstr(sfcnet_last_error(), "sfcnet_params_default") != NULL);
  {
    struct v01_params {
      uint32_t method, k;
      float threshold, adaptive_floor, adaptive_spread;
      int32_t skip_non_finite;
      uint32_t passes;
      int64_t thin;
      int32_t refine;
    } *old = malloc(sizeof(struct v01_params)); /* on the heap, so ASan sees any read past it */
    old->method = 1, old->k = 24, old->threshold = -1, old->adaptive_floor = 0.15f;
    old->adaptive_spread = 1, old->skip_non_finite = 1, old->passes = 2, old->thin = -1, old->refine = 1;
    CHECK(sfcnet_detect((const sfcnet_params *)old, xyz, N, 12, &rn) == SFCNET_ERROR_INVALID_ARGUMENT);
    free(old);
  }
  CHECK(sfcnet_result_size(NULL) == 0 && sfcnet_result_labels(NULL) == NULL);
  sfcnet_result_free(NULL);

  /* Extraction: the 12 cube edges as segments (the grid spacing leaves corners out). */
  sfcnet_primitives *prims = NULL;
  CHECK(sfcnet_extract(&params, xyz, N, 12, &prims) == SFCNET_OK);
  size_t segments = 0;
  for (size_t i = 0; i < sfcnet_primitives_count(prims); i++) {
    sfcnet_primitive q;
    CHECK(sfcnet_primitives_get(prims, i, &q) == SFCNET_OK);
    if (q.kind == SFCNET_PRIMITIVE_SEGMENT) {
      segments++;
      /* An edge of the cube: two of its coordinates are ±1 (up to the grid offset). */
      int on = 0;
      for (int k = 0; k < 3; k++) on += fabs(fabs(q.start[k]) - 1.0) < 0.1 && fabs(fabs(q.end[k]) - 1.0) < 0.1;
      CHECK(on >= 2);
    }
  }
  CHECK(segments >= 12);
  CHECK(sfcnet_primitives_assignment(prims) != NULL);
  sfcnet_primitive dummy;
  CHECK(sfcnet_primitives_get(prims, 100000, &dummy) == SFCNET_ERROR_INVALID_ARGUMENT);
  CHECK(sfcnet_primitives_get(NULL, 0, &dummy) == SFCNET_ERROR_NULL_POINTER);
  sfcnet_primitives_free(prims);
  CHECK(sfcnet_extract(NULL, xyz, N, 12, NULL) == SFCNET_ERROR_NULL_POINTER);

  /* Hand-off: subsampled, unit normals pointing out of the cube (the NaN point is dropped). */
  sfcnet_cloud *cloud = NULL;
  CHECK(sfcnet_handoff(&params, xyz, N, 12, 2000, &cloud) == SFCNET_OK);
  CHECK(sfcnet_cloud_size(cloud) == 2000);
  const float *pos = sfcnet_cloud_positions(cloud), *nrm = sfcnet_cloud_normals(cloud);
  size_t outward = 0;
  for (size_t i = 0; i < 2000; i++) {
    float d = pos[3 * i] * nrm[3 * i] + pos[3 * i + 1] * nrm[3 * i + 1] + pos[3 * i + 2] * nrm[3 * i + 2];
    float l = sqrtf(nrm[3 * i] * nrm[3 * i] + nrm[3 * i + 1] * nrm[3 * i + 1] + nrm[3 * i + 2] * nrm[3 * i + 2]);
    outward += d > 0.0f;
    CHECK(fabsf(l - 1.0f) < 1e-4f);
  }
  CHECK(outward == 2000);
  CHECK(sfcnet_cloud_sharp(cloud) != NULL);
  sfcnet_cloud_free(cloud);
  sfcnet_cloud_free(NULL);
  CHECK(sfcnet_handoff(NULL, xyz, 0, 12, 0, &cloud) == SFCNET_ERROR_INVALID_ARGUMENT && cloud == NULL);

  /* The learned method (embedded model) on a noisy box: points on its edges are found, face
   * centres are not, and the consolidated sharp points lie closer to the edges than the raw
   * ones (the displacement consolidates). The box is [-1,1]x[-0.8,0.8]x[-0.6,0.6], 12000
   * points, noise U(+-0.01) in its normalised frame; distances to its edges by hand. */
  {
    enum { M = 12000 };
    static float box[3 * M];
    const float half[3] = {1.0f, 0.8f, 0.6f};
    unsigned s = 12345u;
#define RND() ((s = s * 1664525u + 1013904223u), (float)(s >> 8) / 16777216.0f)
    for (size_t i = 0; i < M; i++) {
      int face = (int)(RND() * 6.0f) % 6, axis = face / 2;
      for (int a = 0; a < 3; a++) box[3 * i + a] = (2.0f * RND() - 1.0f) * half[a];
      box[3 * i + axis] = (face % 2 ? 1.0f : -1.0f) * half[axis];
      for (int a = 0; a < 3; a++) box[3 * i + a] += 0.01f * (2.0f * RND() - 1.0f);
    }
#undef RND
    sfcnet_params lp;
    CHECK(sfcnet_params_default(&lp) == SFCNET_OK);
    lp.method = SFCNET_METHOD_LEARNED;
    sfcnet_result *lr = NULL;
    CHECK(sfcnet_detect(&lp, box, M, 12, &lr) == SFCNET_OK && lr != NULL);
    if (lr) {
      const uint8_t *lab = sfcnet_result_labels(lr);
      const float *lc = sfcnet_result_consolidated(lr);
      size_t near_n = 0, near_s = 0, far_n = 0, far_s = 0, ns = 0;
      double before = 0.0, after = 0.0;
      for (size_t i = 0; i < M; i++) {
        /* distance to the nearest box edge: the two largest normalised overshoots */
        float e[3], e2[3];
        for (int a = 0; a < 3; a++) {
          e[a] = half[a] - fabsf(box[3 * i + a]);
          e2[a] = half[a] - fabsf(lc[3 * i + a]);
        }
        /* sort ascending: the smallest is the face offset, the middle one the edge distance */
        float lo = fminf(fabsf(e[0]), fminf(fabsf(e[1]), fabsf(e[2])));
        float hi = fmaxf(fabsf(e[0]), fmaxf(fabsf(e[1]), fabsf(e[2])));
        float mid = fabsf(e[0]) + fabsf(e[1]) + fabsf(e[2]) - lo - hi;
        float d = sqrtf(lo * lo + mid * mid);
        float lo2 = fminf(fabsf(e2[0]), fminf(fabsf(e2[1]), fabsf(e2[2])));
        float hi2 = fmaxf(fabsf(e2[0]), fmaxf(fabsf(e2[1]), fabsf(e2[2])));
        float mid2 = fabsf(e2[0]) + fabsf(e2[1]) + fabsf(e2[2]) - lo2 - hi2;
        if (mid < 0.02f) { near_n++; near_s += lab[i]; }
        if (mid > 0.3f) { far_n++; far_s += lab[i]; }
        if (lab[i]) { ns++; before += d; after += sqrtf(lo2 * lo2 + mid2 * mid2); }
      }
      CHECK(near_n > 0 && near_s * 10 >= near_n * 8); /* at least 80 % of edge points found */
      CHECK(far_s * 100 <= far_n * 2);               /* at most 2 % of face points marked */
      CHECK(ns > 0 && after < 0.8 * before);          /* moved towards the edges */
      printf("test_c_abi: learned on a box: %zu/%zu edge points sharp, %zu/%zu face points; mean edge distance %.4f -> %.4f\n",
             near_s, near_n, far_s, far_n, ns ? before / ns : 0.0, ns ? after / ns : 0.0);
      /* The default is two test-time passes; one (the plain network) gives the same answer
         but for a few uncertain points. */
      CHECK(lp.passes == 2);
      lp.passes = 1;
      sfcnet_result *l2 = NULL;
      CHECK(sfcnet_detect(&lp, box, M, 12, &l2) == SFCNET_OK && l2 != NULL);
      if (l2) {
        const uint8_t *lab2 = sfcnet_result_labels(l2);
        size_t differ = 0;
        for (size_t i = 0; i < M; i++) differ += lab[i] != lab2[i];
        CHECK(differ * 20 < M);
        sfcnet_result_free(l2);
      }
      lp.passes = 0;
      CHECK(sfcnet_detect(&lp, box, M, 12, &l2) == SFCNET_ERROR_INVALID_ARGUMENT && l2 == NULL);
      CHECK(strstr(sfcnet_last_error(), "params.passes") != NULL);
      lp.passes = 2;
      /* Thinning: the box is smaller than the model's training clouds (15000 points on
         average), so the default (-1) and 0 (every voxel) agree exactly; thinning it to 3000
         points changes the subsample, hence some labels. */
      CHECK(lp.thin == -1);
      for (int t = 0; t < 2; t++) {
        lp.thin = t == 0 ? 0 : 3000;
        CHECK(sfcnet_detect(&lp, box, M, 12, &l2) == SFCNET_OK && l2 != NULL);
        if (l2) {
          const uint8_t *lab2 = sfcnet_result_labels(l2);
          size_t differ = 0;
          for (size_t i = 0; i < M; i++) differ += lab[i] != lab2[i];
          CHECK(t == 0 ? differ == 0 : (differ > 0 && differ * 5 < M));
          sfcnet_result_free(l2);
        }
      }
      lp.thin = -1;
      /* Refinement off: the labels are the network's probabilities above one threshold (every
         sharp point scores above every smooth one); on (the default), a few labels differ. */
      CHECK(lp.refine == 1);
      lp.refine = 0;
      CHECK(sfcnet_detect(&lp, box, M, 12, &l2) == SFCNET_OK && l2 != NULL);
      if (l2) {
        const uint8_t *lab2 = sfcnet_result_labels(l2);
        const float *sc2 = sfcnet_result_scores(l2);
        float min_sharp = 2.0f, max_smooth = -1.0f;
        size_t differ = 0;
        for (size_t i = 0; i < M; i++) {
          differ += lab[i] != lab2[i];
          if (lab2[i]) min_sharp = fminf(min_sharp, sc2[i]);
          else max_smooth = fmaxf(max_smooth, sc2[i]);
        }
        CHECK(min_sharp > max_smooth);
        CHECK(differ > 0 && differ * 10 < M);
        sfcnet_result_free(l2);
      }
      lp.refine = 1;
      /* The crease graph of the same box: its twelve edges as segments meeting three by
         three at its eight corners (within 0.03 of (+-1, +-0.8, +-0.6)); a segment ends at its
         corners' positions exactly; the per-point indices agree with the inlier counts. */
      {
        sfcnet_graph *g = NULL;
        CHECK(sfcnet_crease_graph(&lp, box, M, 12, &g) == SFCNET_OK && g != NULL);
        CHECK(sfcnet_graph_curve_count(g) == 12);
        CHECK(sfcnet_graph_corner_count(g) == 8);
        size_t inl = 0;
        for (size_t c = 0; c < sfcnet_graph_curve_count(g); c++) {
          sfcnet_graph_curve gc;
          CHECK(sfcnet_graph_curve_get(g, c, &gc) == SFCNET_OK);
          CHECK(gc.kind == SFCNET_CURVE_SEGMENT);
          CHECK(gc.start_corner >= 0 && gc.end_corner >= 0);
          if (gc.start_corner >= 0 && gc.end_corner >= 0) {
            double p0[3], p1[3];
            CHECK(sfcnet_graph_corner_position(g, (size_t)gc.start_corner, p0) == SFCNET_OK);
            CHECK(sfcnet_graph_corner_position(g, (size_t)gc.end_corner, p1) == SFCNET_OK);
            CHECK(memcmp(p0, gc.start, sizeof p0) == 0 && memcmp(p1, gc.end, sizeof p1) == 0);
          }
          inl += gc.inliers;
        }
        for (size_t k = 0; k < sfcnet_graph_corner_count(g); k++) {
          double p[3];
          CHECK(sfcnet_graph_corner_position(g, k, p) == SFCNET_OK);
          for (int a = 0; a < 3; a++) CHECK(fabs(fabs(p[a]) - half[a]) < 0.03);
        }
        const int64_t *as = sfcnet_graph_assignment(g);
        size_t assigned = 0;
        for (size_t i = 0; as && i < M; i++) assigned += as[i] >= 0;
        CHECK(as != NULL && assigned == inl && assigned > 0);
        const char *json = sfcnet_graph_json(g);
        CHECK(json != NULL && strstr(json, "\"format\":\"sfcnet-crease-graph\"") != NULL);
        sfcnet_graph_curve gc;
        CHECK(sfcnet_graph_curve_get(g, 12, &gc) == SFCNET_ERROR_INVALID_ARGUMENT);
        CHECK(sfcnet_graph_curve_get(NULL, 0, &gc) == SFCNET_ERROR_NULL_POINTER);
        CHECK(sfcnet_graph_corner_position(g, 0, NULL) == SFCNET_ERROR_NULL_POINTER);
        CHECK(sfcnet_graph_curve_count(NULL) == 0 && sfcnet_graph_json(NULL) == NULL);
        sfcnet_graph_free(g);
        sfcnet_graph_free(NULL);
        sfcnet_graph *bad = NULL;
        CHECK(sfcnet_crease_graph(&lp, box, 0, 12, &bad) == SFCNET_ERROR_INVALID_ARGUMENT && bad == NULL);
      }
      /* The same box through files: written as XYZ text (%.9g names every float exactly),
         detected to LAS by sfcnet_detect_file; the same sharp count as from the array. */
      FILE *fx = fopen("test_c_abi_box.xyz", "w");
      CHECK(fx != NULL);
      if (fx) {
        for (size_t i = 0; i < M; i++) fprintf(fx, "%.9g %.9g %.9g\n", box[3 * i], box[3 * i + 1], box[3 * i + 2]);
        fclose(fx);
        size_t count = 0;
        CHECK(sfcnet_detect_file(&lp, "test_c_abi_box.xyz", "test_c_abi_box.las", &count) == SFCNET_OK);
        CHECK(count == sfcnet_result_sharp_count(lr));
        FILE *fl = fopen("test_c_abi_box.las", "rb");
        char sig[4] = {0};
        CHECK(fl != NULL && fread(sig, 1, 4, fl) == 4 && memcmp(sig, "LASF", 4) == 0);
        if (fl) fclose(fl);
        CHECK(sfcnet_detect_file(&lp, "test_c_abi_box.xyz", "test_c_abi_box.ply", NULL) == SFCNET_OK);
      }
      CHECK(sfcnet_detect_file(&lp, "no_such_cloud.las", "x.ply", NULL) == SFCNET_ERROR_IO);
      CHECK(strstr(sfcnet_last_error(), "no_such_cloud.las") != NULL);
      CHECK(sfcnet_detect_file(&lp, NULL, "x.ply", NULL) == SFCNET_ERROR_NULL_POINTER);
      CHECK(sfcnet_detect_file(NULL, "test_c_abi_box.xyz", "x.ply", NULL) == SFCNET_ERROR_NULL_POINTER);
      /* OBJ is read, not written. */
      CHECK(sfcnet_detect_file(&lp, "test_c_abi_box.xyz", "x.obj", NULL) == SFCNET_ERROR_IO);
      CHECK(sfcnet_detect_file(&lp, "test_c_abi_box.xyz", "test_c_abi_box.e57", NULL) == SFCNET_OK);
      {
        FILE *fe = fopen("test_c_abi_box.e57", "rb");
        char sig[8] = {0};
        CHECK(fe != NULL && fread(sig, 1, 8, fe) == 8 && memcmp(sig, "ASTM-E57", 8) == 0);
        if (fe) fclose(fe);
      }
      remove("test_c_abi_box.e57");
      remove("test_c_abi_box.xyz");
      remove("test_c_abi_box.las");
      remove("test_c_abi_box.ply");
      sfcnet_result_free(lr);
    }
    lp.threshold = 1.5f;
    CHECK(sfcnet_detect(&lp, box, M, 12, &lr) == SFCNET_ERROR_INVALID_ARGUMENT && lr == NULL);
    lp.method = 7;
    lp.threshold = -1.0f;
    CHECK(sfcnet_detect(&lp, box, M, 12, &lr) == SFCNET_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(sfcnet_last_error(), "1 = learned") != NULL);
  }

  /* Misuse of every entry point: each NULL pointer argument, zero points, short strides, and
   * data that is not 4-byte aligned (the library reads unaligned). */
  {
    sfcnet_params cp;
    CHECK(sfcnet_params_default(&cp) == SFCNET_OK);
    cp.method = SFCNET_METHOD_CLASSIC;
    sfcnet_primitives *pr = NULL;
    sfcnet_cloud *cl = NULL;
    sfcnet_result *rr = NULL;
    CHECK(sfcnet_extract(&cp, NULL, N, 12, &pr) == SFCNET_ERROR_NULL_POINTER && pr == NULL);
    CHECK(sfcnet_extract(NULL, xyz, N, 12, &pr) == SFCNET_ERROR_NULL_POINTER && pr == NULL);
    CHECK(sfcnet_extract(&cp, xyz, N, 12, NULL) == SFCNET_ERROR_NULL_POINTER);
    CHECK(sfcnet_extract(&cp, xyz, 0, 12, &pr) == SFCNET_ERROR_INVALID_ARGUMENT && pr == NULL);
    CHECK(sfcnet_extract(&cp, xyz, N, 4, &pr) == SFCNET_ERROR_INVALID_ARGUMENT && pr == NULL);
    CHECK(sfcnet_handoff(&cp, NULL, N, 12, 0, &cl) == SFCNET_ERROR_NULL_POINTER && cl == NULL);
    CHECK(sfcnet_handoff(NULL, xyz, N, 12, 0, &cl) == SFCNET_ERROR_NULL_POINTER && cl == NULL);
    CHECK(sfcnet_handoff(&cp, xyz, N, 12, 0, NULL) == SFCNET_ERROR_NULL_POINTER);
    CHECK(sfcnet_handoff(&cp, xyz, N, 0, 0, &cl) == SFCNET_ERROR_INVALID_ARGUMENT && cl == NULL);
    CHECK(sfcnet_detect(&cp, xyz, N, 0, &rr) == SFCNET_ERROR_INVALID_ARGUMENT && rr == NULL);
    CHECK(sfcnet_detect(&cp, xyz, N, 11, &rr) == SFCNET_ERROR_INVALID_ARGUMENT && rr == NULL);
    CHECK(strstr(sfcnet_last_error(), "stride_bytes 11") != NULL);
    /* The accessors and frees of every handle take NULL. */
    CHECK(sfcnet_result_scores(NULL) == NULL && sfcnet_result_displacements(NULL) == NULL);
    CHECK(sfcnet_result_consolidated(NULL) == NULL && sfcnet_result_sharp_count(NULL) == 0);
    CHECK(sfcnet_primitives_count(NULL) == 0 && sfcnet_primitives_assignment(NULL) == NULL);
    CHECK(sfcnet_cloud_size(NULL) == 0 && sfcnet_cloud_positions(NULL) == NULL);
    CHECK(sfcnet_cloud_normals(NULL) == NULL && sfcnet_cloud_sharp(NULL) == NULL);
    sfcnet_result_free(NULL);
    sfcnet_primitives_free(NULL);
    sfcnet_cloud_free(NULL);
    /* Misaligned: the same cloud one byte into a buffer gives the same labels. */
    unsigned char *raw = malloc(sizeof xyz + 1);
    CHECK(raw != NULL);
    if (raw) {
      memcpy(raw + 1, xyz, sizeof xyz);
      sfcnet_result *ra = NULL, *rb = NULL;
      CHECK(sfcnet_detect(&cp, xyz, N, 12, &ra) == SFCNET_OK);
      CHECK(sfcnet_detect(&cp, (const float *)(const void *)(raw + 1), N, 12, &rb) == SFCNET_OK);
      CHECK(ra && rb && memcmp(sfcnet_result_labels(ra), sfcnet_result_labels(rb), N) == 0);
      sfcnet_result_free(ra);
      sfcnet_result_free(rb);
      free(raw);
    }
  }

  /* A success clears the message. */
  CHECK(sfcnet_params_default(&params) == SFCNET_OK && sfcnet_last_error()[0] == '\0');

  sfcnet_result_free(r);
  if (failures) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("test_c_abi: all checks passed\n");
  return 0;
}
