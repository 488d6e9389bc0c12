/* Shared by the C tests of the C API: a CHECK macro and a small deterministic simulator of a
 * still/turning accelerometer written in C (the C side cannot use the C++ simulator).
 *
 * The simulated sensor is affine: raw = F (g u) + b + noise, with F the forward
 * scale/misalignment matrix, u the unit up direction and noise white Gaussian (xorshift64*
 * + Box-Muller, fixed seed), so that the expected calibration is S = F^-1 and b. */
#ifndef IMUCAL_CAPI_TEST_UTIL_H
#define IMUCAL_CAPI_TEST_UTIL_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "imucal.h"

static int passed = 0, failed = 0;
#define CHECK(cond)                                                          \
  do {                                                                       \
    if (cond) {                                                              \
      ++passed;                                                              \
    } else {                                                                 \
      ++failed;                                                              \
      printf("FAIL %s:%d: %s (last error: %s)\n", __FILE__, __LINE__, #cond, \
             imucal_last_error_message());                                   \
    }                                                                        \
  } while (0)
#define CHECK_NEAR(a, b, tol)                                                           \
  do {                                                                                  \
    double check_a_ = (a), check_b_ = (b);                                              \
    if (fabs(check_a_ - check_b_) <= (tol)) {                                           \
      ++passed;                                                                         \
    } else {                                                                            \
      ++failed;                                                                         \
      printf("FAIL %s:%d: %s = %.12g vs %s = %.12g (tol %g)\n", __FILE__, __LINE__, #a, \
             check_a_, #b, check_b_, (double)(tol));                                    \
    }                                                                                   \
  } while (0)

#define TEST_PI 3.14159265358979323846

#if defined(__GNUC__)
#define TEST_MAYBE_UNUSED __attribute__((unused))
#else
#define TEST_MAYBE_UNUSED
#endif

static uint64_t sim_state = 0x9E3779B97F4A7C15ull;
static double sim_uniform(void) {
  sim_state ^= sim_state >> 12;
  sim_state ^= sim_state << 25;
  sim_state ^= sim_state >> 27;
  return ((double)((sim_state * 0x2545F4914F6CDD1Dull) >> 11) + 0.5) / 9007199254740992.0;
}
static double sim_gauss(void) {
  const double u1 = sim_uniform(), u2 = sim_uniform();
  return sqrt(-2.0 * log(u1)) * cos(2.0 * TEST_PI * u2);
}

static void vec_normalize(double v[3]) {
  const double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  v[0] /= n;
  v[1] /= n;
  v[2] /= n;
}

/* The truth: forward matrix F (row-major), bias b, gravity g, noise sigma (per axis). */
typedef struct sim_sensor {
  double F[9];
  double b[3];
  double g;
  double sigma;
} sim_sensor;

static void sim_default_sensor(sim_sensor* s) {
  const double F[9] = {1.02, 0.01, -0.02, 0.005, 0.98, 0.015, -0.01, 0.02, 1.01};
  const double b[3] = {0.03, -0.02, 0.05};
  memcpy(s->F, F, sizeof F);
  memcpy(s->b, b, sizeof b);
  s->g = 1.0;
  s->sigma = 0.002;
}

/* raw = F (g u) + b (+ noise when noisy). */
static void sim_reading(const sim_sensor* s, const double u[3], int noisy, double out[3]) {
  int i;
  for (i = 0; i < 3; ++i) {
    out[i] = s->g * (s->F[3 * i] * u[0] + s->F[3 * i + 1] * u[1] + s->F[3 * i + 2] * u[2]) + s->b[i];
    if (noisy) out[i] += s->sigma * sim_gauss();
  }
}

/* 3x3 inverse (row-major) by cofactors. */
TEST_MAYBE_UNUSED static void mat_inverse(const double m[9], double inv[9]) {
  const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                     m[2] * (m[3] * m[7] - m[4] * m[6]);
  inv[0] = (m[4] * m[8] - m[5] * m[7]) / det;
  inv[1] = (m[2] * m[7] - m[1] * m[8]) / det;
  inv[2] = (m[1] * m[5] - m[2] * m[4]) / det;
  inv[3] = (m[5] * m[6] - m[3] * m[8]) / det;
  inv[4] = (m[0] * m[8] - m[2] * m[6]) / det;
  inv[5] = (m[2] * m[3] - m[0] * m[5]) / det;
  inv[6] = (m[3] * m[7] - m[4] * m[6]) / det;
  inv[7] = (m[1] * m[6] - m[0] * m[7]) / det;
  inv[8] = (m[0] * m[4] - m[1] * m[3]) / det;
}

/* A recording of poses held still for still_s seconds each, with turns of turn_s seconds
 * between them, at rate_hz. Arrays are malloc'ed; the caller frees t and accel.
 * truth_begin[k], truth_end[k] (may be NULL) receive the sample range of pose k. */
typedef struct sim_recording {
  size_t n;
  double* t;
  double* accel;
} sim_recording;

static void sim_make_recording(const sim_sensor* s, const double (*ups)[3], size_t poses,
                               double still_s, double turn_s, double rate_hz, sim_recording* rec,
                               size_t* truth_begin, size_t* truth_end) {
  const size_t ns = (size_t)(still_s * rate_hz), nt = (size_t)(turn_s * rate_hz);
  size_t k, i, idx = 0;
  rec->n = poses * ns + (poses - 1) * nt;
  rec->t = (double*)malloc(rec->n * sizeof(double));
  rec->accel = (double*)malloc(3 * rec->n * sizeof(double));
  for (k = 0; k < poses; ++k) {
    if (truth_begin) truth_begin[k] = idx;
    for (i = 0; i < ns; ++i, ++idx) {
      rec->t[idx] = (double)idx / rate_hz;
      sim_reading(s, ups[k], 1, rec->accel + 3 * idx);
    }
    if (truth_end) truth_end[k] = idx;
    if (k + 1 == poses) break;
    {
      /* turn: (1-a) u0 + a u1 + sin(pi a) w, w perpendicular to u0, normalised */
      const double* u0 = ups[k];
      const double* u1 = ups[k + 1];
      double w[3] = {0.48, 0.6, 0.64};
      const double d = w[0] * u0[0] + w[1] * u0[1] + w[2] * u0[2];
      int j;
      for (j = 0; j < 3; ++j) w[j] -= d * u0[j];
      vec_normalize(w);
      for (i = 0; i < nt; ++i, ++idx) {
        const double a = (double)(i + 1) / (double)(nt + 1);
        double u[3];
        for (j = 0; j < 3; ++j) u[j] = (1 - a) * u0[j] + a * u1[j] + sin(TEST_PI * a) * w[j];
        vec_normalize(u);
        rec->t[idx] = (double)idx / rate_hz;
        sim_reading(s, u, 1, rec->accel + 3 * idx);
      }
    }
  }
}

static void sim_free_recording(sim_recording* rec) {
  free(rec->t);
  free(rec->accel);
  rec->t = NULL;
  rec->accel = NULL;
}

/* The six canonical poses in the order +X, -X, +Y, -Y, +Z, -Z up. */
static const double kSixUps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

static int finish(void) {
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}

#endif /* IMUCAL_CAPI_TEST_UTIL_H */
