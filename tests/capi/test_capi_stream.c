/* The stream applier through the C API (imucal_stream_applier_*), compiled as C99.
 *
 * 17 sensors (a full-body suit), each with its own accelerometer and gyroscope calibration,
 * some in g and some in raw counts. Every apply function of every kernel this CPU runs is
 * checked against imucal_calibration_apply_aos_f64() of the same calibration within the bound
 * documented in imucal.h (IMUCAL_STREAM_KAPPA), and every layout (one sample, AoS, SoA,
 * strided, frames) against the AoS result (equal as numbers). Then non-finite samples under both
 * policies, replacing and clearing a calibration between calls, and the errors of an unknown
 * sensor index, triad or missing calibration. Usage: imucal_capi_stream_test [TMP_DIR]. */
#include <float.h>

#include "capi_test_util.h"

#define SENSORS 17
#define N 37  /* samples per sensor: not a multiple of any vector width */
#define REC 5 /* strided records: t, x, y, z, temperature */

static const double kU64 = DBL_EPSILON / 2; /* 2^-53 */
static const double kU32 = FLT_EPSILON / 2; /* 2^-24 */

typedef struct truth {
  double S[9];
  double b[3];
} truth;

/* Sensor j's calibration of a triad: S near the identity (scaled to counts for odd j),
 * b a few percent of full scale. */
static void make_truth(int j, int triad, truth* t) {
  const double scale = (j % 2) ? 1.0 / 16384.0 : 1.0;
  const double full = (j % 2) ? 16384.0 : 1.0;
  int k;
  (void)triad;
  for (k = 0; k < 9; ++k) t->S[k] = scale * ((k % 4 == 0 ? 1.0 : 0.0) + 0.06 * (sim_uniform() - 0.5));
  for (k = 0; k < 3; ++k) t->b[k] = full * 0.1 * (sim_uniform() - 0.5);
}

static double raw_value(int j) {
  const double full = (j % 2) ? 16384.0 : 1.0;
  return full * 2.4 * (sim_uniform() - 0.5);
}

/* The bound of imucal.h for component r of sample x against the reference S (x - b) computed
 * by imucal_calibration_apply_aos_f64 (its own error: u |x - b| from the subtraction plus
 * gamma_3 of the dot product, at most 4 u sum_k |S_rk| (|x_k| + |b_k|)).
 * f32: kappa u_f M + u_f (sum |S x| + |c|) for the float coefficients, + the reference's error. */
static double tolerance(const truth* t, const double x[3], int r, int is_float) {
  double sx = 0, c = 0, ref = 0;
  int k;
  for (k = 0; k < 3; ++k) {
    sx += fabs(t->S[3 * r + k] * x[k]);
    c += fabs(t->S[3 * r + k] * t->b[k]); /* >= |c_r| */
    ref += fabs(t->S[3 * r + k]) * (fabs(x[k]) + fabs(t->b[k]));
  }
  ref *= 4 * kU64;
  if (is_float) return ((IMUCAL_STREAM_KAPPA + 1) * kU32 * (sx + c)) * (1 + 1e-6) + ref;
  return (IMUCAL_STREAM_KAPPA * kU64 * (sx + c) + kU64 * c) * (1 + 1e-9) + ref;
}

/* counts of bound violations and of the worst error relative to the bound */
static double worst_ratio = 0;
static int check_bound(const truth* t, const double x[3], const double ref[3], const double y[3],
                       int is_float) {
  int r, ok = 1;
  for (r = 0; r < 3; ++r) {
    const double tol = tolerance(t, x, r, is_float);
    const double err = fabs(y[r] - ref[r]);
    if (!(err <= tol)) ok = 0;
    if (err / tol > worst_ratio) worst_ratio = err / tol;
  }
  return ok;
}

static truth acc[SENSORS], gyr[SENSORS];
static imucal_calibration* acc_cal[SENSORS];
static imucal_calibration* gyr_cal[SENSORS];
static double raw[SENSORS][N][3]; /* raw[j][i]: sample i of sensor j */
static double ref_acc[SENSORS][N][3];
static double ref_acc_f[SENSORS][N][3]; /* reference of the float inputs */

/* equal as numbers (the contract of stream_applier.hpp) */
static int equal3d(const double* a, const double* b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}
static int equal3f(const float* a, const float* b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}
static int equal_nd(const double* a, const double* b, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i)
    if (!(a[i] == b[i])) return 0;
  return 1;
}
static int equal_nf(const float* a, const float* b, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i)
    if (!(a[i] == b[i])) return 0;
  return 1;
}

/* Every apply function of one kernel on the 17 sensors. */
static void check_kernel(imucal_simd_level level) {
  imucal_stream_applier_options o;
  imucal_stream_applier_options got;
  imucal_stream_applier* a = NULL;
  imucal_simd_level in_use = IMUCAL_SIMD_AUTOMATIC;
  size_t count = 0, j, i;
  int bound_ok = 1, one_ok = 1, soa_ok = 1, strided_ok = 1, frames_ok = 1, inplace_ok = 1;
  int bound_f_ok = 1, one_f_ok = 1, soa_f_ok = 1, strided_f_ok = 1, frames_f_ok = 1,
      inplace_f_ok = 1, untouched_ok = 1, gyro_ok = 1;
  static double aos[SENSORS][N][3], frames_in[N][SENSORS][3], frames_out[N][SENSORS][3];
  static double x[N], y[N], z[N], ox[N], oy[N], oz[N], rec_in[N][REC], rec_out[N][REC + 1];
  static float rawf[SENSORS][N][3], aosf[SENSORS][N][3], framesf_in[N][SENSORS][3],
      framesf_out[N][SENSORS][3];
  static float xf[N], yf[N], zf[N], oxf[N], oyf[N], ozf[N], recf_in[N][REC], recf_out[N][REC];

  printf("kernel %s\n", imucal_simd_level_name(level));
  imucal_stream_applier_options_init(&o);
  o.simd = (int)level;
  CHECK(imucal_stream_applier_create(SENSORS, &o, &a) == IMUCAL_OK);
  if (!a) return;
  CHECK(imucal_stream_applier_sensor_count(a, &count) == IMUCAL_OK && count == SENSORS);
  CHECK(imucal_stream_applier_simd_level(a, &in_use) == IMUCAL_OK && in_use == level);
  got.struct_size = sizeof got;
  CHECK(imucal_stream_applier_get_options(a, &got) == IMUCAL_OK);
  /* automatic streaming stores resolve at create: off but with AVX-512, there at least 8 MiB */
  CHECK(got.simd == (int)level && got.non_finite == IMUCAL_NON_FINITE_PROPAGATE &&
        got.replacement == 0.0 &&
        (level == IMUCAL_SIMD_AVX512 ? got.streaming_store_bytes >= ((size_t)8 << 20) &&
                                           got.streaming_store_bytes != IMUCAL_STREAMING_STORES_AUTOMATIC
                                     : got.streaming_store_bytes == 0));
  for (j = 0; j < SENSORS; ++j) {
    CHECK(imucal_stream_applier_set_calibration(a, j, IMUCAL_TRIAD_ACCELEROMETER, acc_cal[j]) == IMUCAL_OK);
    CHECK(imucal_stream_applier_set_calibration(a, j, IMUCAL_TRIAD_GYROSCOPE, gyr_cal[j]) == IMUCAL_OK);
  }
  /* the calibration comes back as set */
  {
    imucal_calibration* back = NULL;
    double S[9], b[3];
    CHECK(imucal_stream_applier_get_calibration(a, 16, IMUCAL_TRIAD_GYROSCOPE, &back) == IMUCAL_OK);
    CHECK(imucal_calibration_get(back, S, b) == IMUCAL_OK);
    CHECK(memcmp(S, gyr[16].S, sizeof S) == 0 && memcmp(b, gyr[16].b, sizeof b) == 0);
    imucal_calibration_destroy(back);
  }

  /* ---- double: AoS against the reference, every other layout equal to AoS */
  for (j = 0; j < SENSORS; ++j) {
    CHECK(imucal_stream_applier_apply_aos_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, &raw[j][0][0], &aos[j][0][0], N) == IMUCAL_OK);
    for (i = 0; i < N; ++i) {
      double one[3];
      bound_ok &= check_bound(&acc[j], raw[j][i], ref_acc[j][i], aos[j][i], 0);
      CHECK(imucal_stream_applier_apply_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, raw[j][i], one) == IMUCAL_OK);
      one_ok &= equal3d(one, aos[j][i]);
      x[i] = raw[j][i][0];
      y[i] = raw[j][i][1];
      z[i] = raw[j][i][2];
      rec_in[i][0] = (double)i;
      memcpy(&rec_in[i][1], raw[j][i], sizeof raw[j][i]);
      rec_in[i][4] = 25.0;
      memset(rec_out[i], 0, sizeof rec_out[i]);
      rec_out[i][0] = -1;
      rec_out[i][4] = -2;
      rec_out[i][5] = -3;
      memcpy(frames_in[i][j], raw[j][i], sizeof raw[j][i]);
    }
    CHECK(imucal_stream_applier_apply_soa_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, x, y, z, ox, oy, oz, N) == IMUCAL_OK);
    /* strided: input records of 5 doubles, output records of 6 */
    CHECK(imucal_stream_applier_apply_strided_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, &rec_in[0][1], sizeof rec_in[0], &rec_out[0][1], sizeof rec_out[0], N) == IMUCAL_OK);
    for (i = 0; i < N; ++i) {
      const double soa[3] = {ox[i], oy[i], oz[i]};
      soa_ok &= equal3d(soa, aos[j][i]);
      strided_ok &= equal3d(&rec_out[i][1], aos[j][i]);
      untouched_ok &= rec_out[i][0] == -1 && rec_out[i][4] == -2 && rec_out[i][5] == -3 && rec_in[i][4] == 25.0;
    }
    /* in place, SoA in place */
    {
      double buf[N][3];
      memcpy(buf, raw[j], sizeof buf);
      CHECK(imucal_stream_applier_apply_aos_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, &buf[0][0], &buf[0][0], N) == IMUCAL_OK);
      inplace_ok &= equal_nd(&buf[0][0], &aos[j][0][0], 3 * N);
      CHECK(imucal_stream_applier_apply_soa_f64(a, j, IMUCAL_TRIAD_ACCELEROMETER, x, y, z, x, y, z, N) == IMUCAL_OK);
      for (i = 0; i < N; ++i) inplace_ok &= x[i] == ox[i] && y[i] == oy[i] && z[i] == oz[i];
    }
  }
  CHECK(imucal_stream_applier_apply_frames_f64(a, IMUCAL_TRIAD_ACCELEROMETER, &frames_in[0][0][0], &frames_out[0][0][0], N) == IMUCAL_OK);
  for (i = 0; i < N; ++i)
    for (j = 0; j < SENSORS; ++j) frames_ok &= equal3d(frames_out[i][j], aos[j][i]);
  CHECK(imucal_stream_applier_apply_frames_f64(a, IMUCAL_TRIAD_ACCELEROMETER, &frames_in[0][0][0], &frames_in[0][0][0], N) == IMUCAL_OK);
  inplace_ok &= equal_nd(&frames_in[0][0][0], &frames_out[0][0][0], 3 * N * SENSORS);
  /* the gyroscope slot holds its own calibration */
  for (j = 0; j < SENSORS; ++j) {
    double gout[N][3], gref[N][3];
    CHECK(imucal_stream_applier_apply_aos_f64(a, j, IMUCAL_TRIAD_GYROSCOPE, &raw[j][0][0], &gout[0][0], N) == IMUCAL_OK);
    CHECK(imucal_calibration_apply_aos_f64(gyr_cal[j], &raw[j][0][0], &gref[0][0], N) == IMUCAL_OK);
    for (i = 0; i < N; ++i) gyro_ok &= check_bound(&gyr[j], raw[j][i], gref[i], gout[i], 0);
  }
  CHECK(bound_ok);
  CHECK(gyro_ok);
  CHECK(one_ok);
  CHECK(soa_ok);
  CHECK(strided_ok);
  CHECK(untouched_ok);
  CHECK(frames_ok);
  CHECK(inplace_ok);

  /* ---- float */
  for (j = 0; j < SENSORS; ++j)
    for (i = 0; i < N; ++i) {
      int k;
      for (k = 0; k < 3; ++k) rawf[j][i][k] = (float)raw[j][i][k];
    }
  for (j = 0; j < SENSORS; ++j) {
    CHECK(imucal_stream_applier_apply_aos_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, &rawf[j][0][0], &aosf[j][0][0], N) == IMUCAL_OK);
    for (i = 0; i < N; ++i) {
      float one[3];
      const double xd[3] = {rawf[j][i][0], rawf[j][i][1], rawf[j][i][2]};
      const double yd[3] = {aosf[j][i][0], aosf[j][i][1], aosf[j][i][2]};
      bound_f_ok &= check_bound(&acc[j], xd, ref_acc_f[j][i], yd, 1);
      CHECK(imucal_stream_applier_apply_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, rawf[j][i], one) == IMUCAL_OK);
      one_f_ok &= equal3f(one, aosf[j][i]);
      xf[i] = rawf[j][i][0];
      yf[i] = rawf[j][i][1];
      zf[i] = rawf[j][i][2];
      recf_in[i][0] = (float)i;
      memcpy(&recf_in[i][1], rawf[j][i], sizeof rawf[j][i]);
      recf_in[i][4] = 25.0f;
      memset(recf_out[i], 0, sizeof recf_out[i]);
      recf_out[i][0] = -1;
      recf_out[i][4] = -2;
      memcpy(framesf_in[i][j], rawf[j][i], sizeof rawf[j][i]);
    }
    CHECK(imucal_stream_applier_apply_soa_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, xf, yf, zf, oxf, oyf, ozf, N) == IMUCAL_OK);
    CHECK(imucal_stream_applier_apply_strided_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, &recf_in[0][1], sizeof recf_in[0], &recf_out[0][1], sizeof recf_out[0], N) == IMUCAL_OK);
    for (i = 0; i < N; ++i) {
      const float soa[3] = {oxf[i], oyf[i], ozf[i]};
      soa_f_ok &= equal3f(soa, aosf[j][i]);
      strided_f_ok &= equal3f(&recf_out[i][1], aosf[j][i]) && recf_out[i][0] == -1 && recf_out[i][4] == -2;
    }
    {
      float buf[N][3];
      memcpy(buf, rawf[j], sizeof buf);
      CHECK(imucal_stream_applier_apply_aos_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, &buf[0][0], &buf[0][0], N) == IMUCAL_OK);
      inplace_f_ok &= equal_nf(&buf[0][0], &aosf[j][0][0], 3 * N);
      /* strided in place with the same stride */
      CHECK(imucal_stream_applier_apply_strided_f32(a, j, IMUCAL_TRIAD_ACCELEROMETER, &recf_in[0][1], sizeof recf_in[0], &recf_in[0][1], sizeof recf_in[0], N) == IMUCAL_OK);
      for (i = 0; i < N; ++i) inplace_f_ok &= equal3f(&recf_in[i][1], aosf[j][i]) && recf_in[i][4] == 25.0f;
    }
  }
  CHECK(imucal_stream_applier_apply_frames_f32(a, IMUCAL_TRIAD_ACCELEROMETER, &framesf_in[0][0][0], &framesf_out[0][0][0], N) == IMUCAL_OK);
  for (i = 0; i < N; ++i)
    for (j = 0; j < SENSORS; ++j) frames_f_ok &= equal3f(framesf_out[i][j], aosf[j][i]);
  CHECK(bound_f_ok);
  CHECK(one_f_ok);
  CHECK(soa_f_ok);
  CHECK(strided_f_ok);
  CHECK(frames_f_ok);
  CHECK(inplace_f_ok);
  {
    uint64_t nf = 99;
    CHECK(imucal_stream_applier_non_finite_count_sensor(a, 0, &nf) == IMUCAL_OK && nf == 0);
  }
  imucal_stream_applier_destroy(a);
}

/* NaN and Inf samples under one policy: counted per sensor and triad, kept or replaced; the
 * neighbours are unaffected. */
static void check_non_finite(int policy) {
  imucal_stream_applier_options o;
  imucal_stream_applier* a = NULL;
  const double repl = -7.5;
  double in[N][3], out[N][3], clean[N][3], frames[2][SENSORS][3];
  float inf32[N][3], outf[N][3];
  uint64_t c = 0;
  size_t i, j;
  int neighbours_ok = 1, flagged_ok = 1;

  imucal_stream_applier_options_init(&o);
  o.non_finite = policy;
  o.replacement = repl;
  CHECK(imucal_stream_applier_create(SENSORS, &o, &a) == IMUCAL_OK);
  if (!a) return;
  for (j = 0; j < SENSORS; ++j)
    CHECK(imucal_stream_applier_set_calibration(a, j, IMUCAL_TRIAD_ACCELEROMETER, acc_cal[j]) == IMUCAL_OK);
  CHECK(imucal_stream_applier_apply_aos_f64(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &raw[2][0][0], &clean[0][0], N) == IMUCAL_OK);
  memcpy(in, raw[2], sizeof in);
  in[3][1] = NAN;
  in[20][2] = INFINITY;
  in[36][0] = -INFINITY;
  CHECK(imucal_stream_applier_apply_aos_f64(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &in[0][0], &out[0][0], N) == IMUCAL_OK);
  for (i = 0; i < N; ++i) {
    const int bad = i == 3 || i == 20 || i == 36;
    int k;
    if (!bad) {
      neighbours_ok &= equal3d(out[i], clean[i]);
      continue;
    }
    for (k = 0; k < 3; ++k)
      flagged_ok &= policy == IMUCAL_NON_FINITE_REPLACE ? out[i][k] == repl : !isfinite(out[i][k]);
  }
  CHECK(neighbours_ok);
  CHECK(flagged_ok);
  CHECK(imucal_stream_applier_non_finite_count(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &c) == IMUCAL_OK && c == 3);
  CHECK(imucal_stream_applier_non_finite_count(a, 2, IMUCAL_TRIAD_GYROSCOPE, &c) == IMUCAL_OK && c == 0);
  CHECK(imucal_stream_applier_non_finite_count(a, 1, IMUCAL_TRIAD_ACCELEROMETER, &c) == IMUCAL_OK && c == 0);
  CHECK(imucal_stream_applier_non_finite_count_sensor(a, 2, &c) == IMUCAL_OK && c == 3);

  /* float, SoA, strided and frames count too */
  for (i = 0; i < N; ++i) {
    int k;
    for (k = 0; k < 3; ++k) inf32[i][k] = (float)raw[2][i][k];
  }
  inf32[10][0] = NAN;
  CHECK(imucal_stream_applier_apply_aos_f32(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &inf32[0][0], &outf[0][0], N) == IMUCAL_OK);
  CHECK(policy == IMUCAL_NON_FINITE_REPLACE ? (outf[10][0] == (float)repl && outf[10][1] == (float)repl && outf[10][2] == (float)repl)
                                            : (isnan(outf[10][0]) && isnan(outf[10][1]) && isnan(outf[10][2])));
  CHECK(isfinite(outf[9][0]) && isfinite(outf[11][2]));
  {
    double x[2] = {1, NAN}, y[2] = {0, 0}, z[2] = {0, 0}, ox[2], oy[2], oz[2];
    double rec[2][4] = {{0.1, 0.2, INFINITY, 9}, {0.1, 0.2, 0.3, 9}};
    CHECK(imucal_stream_applier_apply_soa_f64(a, 2, IMUCAL_TRIAD_ACCELEROMETER, x, y, z, ox, oy, oz, 2) == IMUCAL_OK);
    CHECK(isfinite(ox[0]) && (policy == IMUCAL_NON_FINITE_REPLACE ? oz[1] == repl : isnan(oz[1])));
    CHECK(imucal_stream_applier_apply_strided_f64(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], sizeof rec[0], &rec[0][0], sizeof rec[0], 2) == IMUCAL_OK);
    CHECK((policy == IMUCAL_NON_FINITE_REPLACE ? rec[0][1] == repl : !isfinite(rec[0][1])) && rec[0][3] == 9 && isfinite(rec[1][0]));
  }
  CHECK(imucal_stream_applier_non_finite_count(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &c) == IMUCAL_OK && c == 6);
  for (i = 0; i < 2; ++i)
    for (j = 0; j < SENSORS; ++j) memcpy(frames[i][j], raw[j][i], sizeof frames[i][j]);
  frames[1][5][2] = NAN;
  CHECK(imucal_stream_applier_apply_frames_f64(a, IMUCAL_TRIAD_ACCELEROMETER, &frames[0][0][0], &frames[0][0][0], 2) == IMUCAL_OK);
  CHECK(policy == IMUCAL_NON_FINITE_REPLACE ? frames[1][5][0] == repl : isnan(frames[1][5][0]));
  CHECK(isfinite(frames[1][4][0]) && isfinite(frames[1][6][0]) && isfinite(frames[0][5][0]));
  CHECK(imucal_stream_applier_non_finite_count_sensor(a, 5, &c) == IMUCAL_OK && c == 1);
  CHECK(imucal_stream_applier_non_finite_count_sensor(a, 4, &c) == IMUCAL_OK && c == 0);
  CHECK(imucal_stream_applier_reset_non_finite_counts(a) == IMUCAL_OK);
  CHECK(imucal_stream_applier_non_finite_count(a, 2, IMUCAL_TRIAD_ACCELEROMETER, &c) == IMUCAL_OK && c == 0);
  CHECK(imucal_stream_applier_non_finite_count_sensor(a, 5, &c) == IMUCAL_OK && c == 0);
  imucal_stream_applier_destroy(a);
}

/* Replacing and clearing a calibration between calls; unknown indices and missing
 * calibrations. */
static void check_replace_and_errors(void) {
  imucal_stream_applier* a = NULL;
  double out[N][3], before[N][3], ref_b[N][3], frames[2][SENSORS][3], keep[2][SENSORS][3];
  imucal_calibration* back = NULL;
  uint64_t c = 5;
  size_t i, j;
  int ok = 1, changed = 0;
  const char* msg;

  CHECK(imucal_stream_applier_create(SENSORS, NULL, &a) == IMUCAL_OK);
  if (!a) return;
  CHECK(imucal_stream_applier_set_calibration(a, 4, IMUCAL_TRIAD_MAGNETOMETER, acc_cal[4]) == IMUCAL_OK);
  CHECK(imucal_stream_applier_apply_aos_f64(a, 4, IMUCAL_TRIAD_MAGNETOMETER, &raw[4][0][0], &before[0][0], N) == IMUCAL_OK);
  /* sensor 4's magnetometer now gets gyroscope calibration 4 */
  CHECK(imucal_stream_applier_set_calibration(a, 4, IMUCAL_TRIAD_MAGNETOMETER, gyr_cal[4]) == IMUCAL_OK);
  CHECK(imucal_stream_applier_apply_aos_f64(a, 4, IMUCAL_TRIAD_MAGNETOMETER, &raw[4][0][0], &out[0][0], N) == IMUCAL_OK);
  CHECK(imucal_calibration_apply_aos_f64(gyr_cal[4], &raw[4][0][0], &ref_b[0][0], N) == IMUCAL_OK);
  for (i = 0; i < N; ++i) {
    ok &= check_bound(&gyr[4], raw[4][i], ref_b[i], out[i], 0);
    changed |= !equal3d(out[i], before[i]);
  }
  CHECK(ok);
  CHECK(changed);
  CHECK(imucal_stream_applier_get_calibration(a, 4, IMUCAL_TRIAD_MAGNETOMETER, &back) == IMUCAL_OK);
  {
    double S[9], b[3];
    CHECK(imucal_calibration_get(back, S, b) == IMUCAL_OK);
    CHECK(memcmp(S, gyr[4].S, sizeof S) == 0 && memcmp(b, gyr[4].b, sizeof b) == 0);
  }
  imucal_calibration_destroy(back);
  back = NULL;

  /* clear: later calls fail, naming the sensor and the triad, output untouched */
  CHECK(imucal_stream_applier_clear_calibration(a, 4, IMUCAL_TRIAD_MAGNETOMETER) == IMUCAL_OK);
  memcpy(before, out, sizeof out);
  CHECK(imucal_stream_applier_apply_aos_f64(a, 4, IMUCAL_TRIAD_MAGNETOMETER, &raw[4][0][0], &out[0][0], N) == IMUCAL_ERR_OUT_OF_RANGE);
  msg = imucal_last_error_message();
  CHECK(strstr(msg, "imucal_stream_applier_apply_aos_f64") != NULL && strstr(msg, "sensor 4 has no magnetometer calibration") != NULL);
  CHECK(memcmp(before, out, sizeof out) == 0);
  CHECK(imucal_stream_applier_get_calibration(a, 4, IMUCAL_TRIAD_MAGNETOMETER, &back) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(back == NULL);

  /* unknown sensor index 17 of 17 */
  CHECK(imucal_stream_applier_set_calibration(a, 17, IMUCAL_TRIAD_ACCELEROMETER, acc_cal[0]) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "sensor index 17") != NULL);
  CHECK(imucal_stream_applier_apply_aos_f64(a, 17, IMUCAL_TRIAD_ACCELEROMETER, &raw[4][0][0], &out[0][0], N) == IMUCAL_ERR_OUT_OF_RANGE);
  msg = imucal_last_error_message();
  CHECK(strstr(msg, "sensor index 17") != NULL && strstr(msg, "17 sensors") != NULL);
  CHECK(memcmp(before, out, sizeof out) == 0);
  CHECK(imucal_stream_applier_apply_f64(a, 1000, IMUCAL_TRIAD_ACCELEROMETER, raw[0][0], out[0]) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "sensor index 1000") != NULL);
  CHECK(imucal_stream_applier_non_finite_count(a, 17, IMUCAL_TRIAD_ACCELEROMETER, &c) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "sensor index 17") != NULL && c == 5);
  CHECK(imucal_stream_applier_non_finite_count_sensor(a, 17, &c) == IMUCAL_ERR_OUT_OF_RANGE && c == 5);
  CHECK(imucal_stream_applier_clear_calibration(a, 17, IMUCAL_TRIAD_ACCELEROMETER) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(imucal_stream_applier_get_calibration(a, 17, IMUCAL_TRIAD_ACCELEROMETER, &back) == IMUCAL_ERR_OUT_OF_RANGE);
  /* unknown triad */
  CHECK(imucal_stream_applier_apply_aos_f64(a, 0, (imucal_triad)3, &raw[4][0][0], &out[0][0], N) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "triad 3") != NULL);
  /* frames need every sensor's calibration: only sensors 0..15 have one */
  for (j = 0; j + 1 < SENSORS; ++j)
    CHECK(imucal_stream_applier_set_calibration(a, j, IMUCAL_TRIAD_ACCELEROMETER, acc_cal[j]) == IMUCAL_OK);
  for (i = 0; i < 2; ++i)
    for (j = 0; j < SENSORS; ++j) memcpy(frames[i][j], raw[j][i], sizeof frames[i][j]);
  memcpy(keep, frames, sizeof frames);
  CHECK(imucal_stream_applier_apply_frames_f64(a, IMUCAL_TRIAD_ACCELEROMETER, &frames[0][0][0], &frames[0][0][0], 2) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "sensor 16") != NULL);
  CHECK(memcmp(keep, frames, sizeof frames) == 0);
  CHECK(imucal_stream_applier_set_calibration(a, 16, IMUCAL_TRIAD_ACCELEROMETER, acc_cal[16]) == IMUCAL_OK);
  CHECK(imucal_stream_applier_apply_frames_f64(a, IMUCAL_TRIAD_ACCELEROMETER, &frames[0][0][0], &frames[0][0][0], 2) == IMUCAL_OK);
  CHECK(memcmp(keep, frames, sizeof frames) != 0);
  imucal_stream_applier_destroy(a);
}

static void check_create(void) {
  imucal_stream_applier_options o;
  imucal_stream_applier* a = NULL;
  const imucal_simd_level best = imucal_simd_level_best();
  CHECK(strcmp(imucal_simd_level_name(IMUCAL_SIMD_AUTOMATIC), "automatic") == 0);
  CHECK(strcmp(imucal_simd_level_name(IMUCAL_SIMD_PORTABLE), "portable") == 0);
  CHECK(strcmp(imucal_simd_level_name(IMUCAL_SIMD_AVX2), "avx2") == 0);
  CHECK(strcmp(imucal_simd_level_name(IMUCAL_SIMD_AVX512), "avx512") == 0);
  CHECK(strcmp(imucal_simd_level_name((imucal_simd_level)7), "?") == 0);
  CHECK(imucal_simd_level_supported(IMUCAL_SIMD_AUTOMATIC) == 1);
  CHECK(imucal_simd_level_supported(IMUCAL_SIMD_PORTABLE) == 1);
  CHECK(imucal_simd_level_supported((imucal_simd_level)-1) == 0);
  CHECK(best == IMUCAL_SIMD_PORTABLE || best == IMUCAL_SIMD_AVX2 || best == IMUCAL_SIMD_AVX512);
  CHECK(imucal_simd_level_supported(best) == 1);
  imucal_stream_applier_options_init(&o);
  CHECK(o.struct_size == sizeof o && o.non_finite == IMUCAL_NON_FINITE_PROPAGATE && o.replacement == 0 &&
        o.simd == IMUCAL_SIMD_AUTOMATIC && o.streaming_store_bytes == IMUCAL_STREAMING_STORES_AUTOMATIC);
  /* automatic resolves to the best level */
  CHECK(imucal_stream_applier_create(1, &o, &a) == IMUCAL_OK);
  {
    imucal_simd_level l = IMUCAL_SIMD_AUTOMATIC;
    CHECK(imucal_stream_applier_simd_level(a, &l) == IMUCAL_OK && l == best);
  }
  imucal_stream_applier_destroy(a);
  a = NULL;
  if (!imucal_simd_level_supported(IMUCAL_SIMD_AVX2)) {
    o.simd = IMUCAL_SIMD_AVX2;
    CHECK(imucal_stream_applier_create(1, &o, &a) == IMUCAL_ERR_UNSUPPORTED);
    CHECK(strstr(imucal_last_error_message(), "avx2") != NULL && a == NULL);
  }
}

int main(void) {
  size_t j, i;
  /* the recording simulator of capi_test_util.h is not used here */
  (void)sim_default_sensor;
  (void)sim_make_recording;
  (void)sim_free_recording;
  for (j = 0; j < SENSORS; ++j) {
    make_truth((int)j, 0, &acc[j]);
    make_truth((int)j, 1, &gyr[j]);
    CHECK(imucal_calibration_create(acc[j].S, acc[j].b, &acc_cal[j]) == IMUCAL_OK);
    CHECK(imucal_calibration_create(gyr[j].S, gyr[j].b, &gyr_cal[j]) == IMUCAL_OK);
    for (i = 0; i < N; ++i) {
      int k;
      for (k = 0; k < 3; ++k) raw[j][i][k] = raw_value((int)j);
    }
    CHECK(imucal_calibration_apply_aos_f64(acc_cal[j], &raw[j][0][0], &ref_acc[j][0][0], N) == IMUCAL_OK);
    {
      double rf[N][3];
      for (i = 0; i < N; ++i) {
        int k;
        for (k = 0; k < 3; ++k) rf[i][k] = (double)(float)raw[j][i][k];
      }
      CHECK(imucal_calibration_apply_aos_f64(acc_cal[j], &rf[0][0], &ref_acc_f[j][0][0], N) == IMUCAL_OK);
    }
  }
  check_create();
  check_kernel(IMUCAL_SIMD_PORTABLE);
  if (imucal_simd_level_supported(IMUCAL_SIMD_AVX2))
    check_kernel(IMUCAL_SIMD_AVX2);
  else
    printf("avx2 kernel not supported here: only the portable kernel checked\n");
  if (imucal_simd_level_supported(IMUCAL_SIMD_AVX512))
    check_kernel(IMUCAL_SIMD_AVX512);
  else
    printf("avx512 kernel not supported here: not checked\n");
  printf("largest error / bound: %.3g\n", worst_ratio);
  check_non_finite(IMUCAL_NON_FINITE_PROPAGATE);
  check_non_finite(IMUCAL_NON_FINITE_REPLACE);
  check_replace_and_errors();
  for (j = 0; j < SENSORS; ++j) {
    imucal_calibration_destroy(acc_cal[j]);
    imucal_calibration_destroy(gyr_cal[j]);
  }
  return finish();
}
