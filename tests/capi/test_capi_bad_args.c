/* The bad-argument sweep of the C API: every function called with NULL pointers, a wrong
 * struct_size (too small; larger with a zero tail, which is accepted; larger with a non-zero
 * tail, which is not), zero-length arrays, NaN data and missing or garbled files. Each failure
 * must return the documented status and leave a message naming the function and the argument;
 * nothing may crash. Usage: imucal_capi_bad_args_test TMP_DIR. */
#include "capi_test_util.h"

/* call returns status st and the message contains every given fragment */
#define EXPECT_ERR(call, st, frag)                                                          \
  do {                                                                                      \
    const imucal_status got_ = (call);                                                      \
    const char* msg_ = imucal_last_error_message();                                         \
    if (got_ == (st) && msg_ != NULL && strlen(msg_) > 0 && strstr(msg_, (frag)) != NULL) { \
      ++passed;                                                                             \
    } else {                                                                                \
      ++failed;                                                                             \
      printf("FAIL %s:%d: %s -> %d (%s), want %d with \"%s\"; message: %s\n", __FILE__,     \
             __LINE__, #call, (int)got_, imucal_status_string(got_), (int)(st), (frag),     \
             msg_ ? msg_ : "(null)");                                                       \
    }                                                                                       \
  } while (0)
#define EXPECT_NULL_ARG(call, fn, arg) EXPECT_ERR(call, IMUCAL_ERR_NULL_POINTER, fn ": " arg " is NULL")
#define EXPECT_OK(call) CHECK((call) == IMUCAL_OK)

/* An options/result struct followed by a tail, to pose as a newer, larger version. */
#define BIG(T)              \
  struct {                  \
    T s;                    \
    unsigned char tail[24]; \
  }

static const char* tmp_dir = ".";

static void write_file(const char* path, const char* text) {
  FILE* f = fopen(path, "w");
  if (f) {
    fputs(text, f);
    fclose(f);
  }
}

/* An IMU (accelerometer in g, gyroscope in rad/s, both ideal but for a little noise) held still
 * for 2 s in 13 poses and turned between them for 2 s about its x, y, z axes in turn (angles 60 to
 * 90 deg, rate 2 sin^2 profile). The caller frees t, accel and gyro. */
static void sim_imu_recording(size_t* n, double** t, double** accel, double** gyro) {
  const double rate = 100.0;
  const size_t poses = 13, ns = 200, nm = 200;
  double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  size_t k, i, idx = 0;
  *n = poses * ns + (poses - 1) * nm;
  *t = (double*)malloc(*n * sizeof(double));
  *accel = (double*)malloc(3 * *n * sizeof(double));
  *gyro = (double*)malloc(3 * *n * sizeof(double));
  for (k = 0; k < poses; ++k) {
    const size_t steps = k + 1 < poses ? ns + nm : ns;
    const int axis = (int)(k % 3);
    const double angle = (60.0 + 10.0 * (double)(k % 4)) * TEST_PI / 180.0;
    for (i = 0; i < steps; ++i, ++idx) {
      double w = 0.0;
      int j;
      if (i >= ns) {
        const double s = sin(TEST_PI * (double)(i - ns + 1) / (double)(nm + 1));
        w = 2.0 * s * s * angle / ((double)(nm + 1) / rate);
      }
      if (w != 0.0) { /* R = R * Rot_axis(w dt) */
        const double c = cos(w / rate), sn = sin(w / rate);
        const int a = (axis + 1) % 3, b = (axis + 2) % 3;
        for (j = 0; j < 3; ++j) {
          const double ra = R[3 * j + a], rb = R[3 * j + b];
          R[3 * j + a] = c * ra + sn * rb;
          R[3 * j + b] = -sn * ra + c * rb;
        }
      }
      (*t)[idx] = (double)idx / rate;
      for (j = 0; j < 3; ++j) {
        (*accel)[3 * idx + j] = R[6 + j] + 0.002 * sim_gauss(); /* R^T (0, 0, 1) */
        (*gyro)[3 * idx + j] = (j == axis ? w : 0.0) + 0.002 * sim_gauss();
      }
    }
  }
}

int main(int argc, char** argv) {
  const double nan = NAN;
  double S[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, b[3] = {0, 0, 0}, v3[3] = {0, 0, 1}, out3[3];
  double m9[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, m18[18], m9nan[9];
  double xyz[6] = {1, 2, 3, 4, 5, 6};
  float xyzf[6] = {1, 2, 3, 4, 5, 6};
  double T9[9], k3[3];
  size_t sz = 0, k;
  const char* str = NULL;
  char path[1024], bad_json[1024], bad_csv[1024], bad_model[1024], missing[1024], missing_csv[1024];
  imucal_calibration *cal = NULL, *tmp = NULL;
  imucal_still_detection* det = NULL;
  imucal_six_position* six = NULL;
  imucal_multi_position* mp = NULL;
  imucal_ellipsoid* ell = NULL;
  imucal_pose_monitor* mon = NULL;
  imucal_placement* pl = NULL;
  sim_sensor s;
  sim_recording rec;
  imucal_recording_view view;
  double ups[14][3], mp_means[42], pts[3 * 40];

  if (argc > 1) tmp_dir = argv[1];
  snprintf(path, sizeof path, "%s/bad_args_cal.json", tmp_dir);
  snprintf(bad_json, sizeof bad_json, "%s/bad_args_garbled.json", tmp_dir);
  snprintf(bad_csv, sizeof bad_csv, "%s/bad_args_garbled.csv", tmp_dir);
  snprintf(bad_model, sizeof bad_model, "%s/bad_args_model.json", tmp_dir);
  snprintf(missing, sizeof missing, "%s/no/such/file.json", tmp_dir);
  snprintf(missing_csv, sizeof missing_csv, "%s/no/such/file.csv", tmp_dir);
  write_file(bad_json, "{\"format\": \"imucal-calibration\", \"version\": 1,\n  \"accelerometer\": {\"matrix\": [1, 2,\n");
  write_file(bad_csv, "1,0,0\n0,1,x\n0,0,1\n0,0,0\n");
  write_file(bad_model, "{\"format\": \"imucal-placement\", \"version\": 1, \"sensors\": {\"a\": {\"up\": [1, 0]}}}\n");
  memcpy(m9nan, m9, sizeof m9);
  m9nan[4] = nan;

  /* fixtures: valid handles */
  sim_default_sensor(&s);
  sim_make_recording(&s, kSixUps, 6, 6.0, 2.0, 100.0, &rec, NULL, NULL);
  imucal_recording_view_init(&view);
  view.count = rec.n;
  view.t_s = rec.t;
  view.accel = rec.accel;
  for (k = 0; k < 6; ++k) sim_reading(&s, kSixUps[k], 0, m18 + 3 * k);
  for (k = 0; k < 6; ++k) memcpy(ups[k], kSixUps[k], sizeof ups[k]);
  for (k = 0; k < 8; ++k) {
    ups[6 + k][0] = (k & 1) ? 1 : -1;
    ups[6 + k][1] = (k & 2) ? 1 : -1;
    ups[6 + k][2] = (k & 4) ? 1 : -1;
    vec_normalize(ups[6 + k]);
  }
  for (k = 0; k < 14; ++k) sim_reading(&s, ups[k], 0, mp_means + 3 * k);
  for (k = 0; k < 40; ++k) {
    const double z = 1 - (2.0 * k + 1) / 40, r = sqrt(1 - z * z), phi = 2.399963229728653 * k;
    pts[3 * k] = 2 * r * cos(phi) + 1;
    pts[3 * k + 1] = 3 * r * sin(phi);
    pts[3 * k + 2] = 4 * z - 1;
  }
  EXPECT_OK(imucal_calibration_create(S, b, &cal));
  EXPECT_OK(imucal_still_detect(&view, NULL, &det));
  EXPECT_OK(imucal_six_position_calibrate(m18, NULL, &six));
  EXPECT_OK(imucal_multi_position_calibrate(mp_means, NULL, NULL, 14, NULL, &mp));
  EXPECT_OK(imucal_ellipsoid_fit(pts, 40, NULL, &ell));
  EXPECT_OK(imucal_pose_monitor_create(NULL, &mon));
  EXPECT_OK(imucal_placement_parse(
      "{\"format\": \"imucal-placement\", \"version\": 1, "
      "\"sensors\": {\"a\": {\"up\": [0, 0, 1], \"tolerance_deg\": 5}}}",
      NULL, NULL, &pl));

  /* ------------------------------------------------ version, status, last error */
  CHECK(imucal_version_number() == IMUCAL_VERSION_NUMBER);
  CHECK(imucal_version_string() != NULL);
  CHECK(strcmp(imucal_status_string((imucal_status)999), "unknown status") == 0);
  for (k = 0; k <= 11; ++k) CHECK(strlen(imucal_status_string((imucal_status)k)) > 0);
  CHECK(imucal_last_error_message() != NULL);

  /* ------------------------------------------------------------ calibration */
  EXPECT_NULL_ARG(imucal_calibration_create_identity(NULL), "imucal_calibration_create_identity", "out");
  EXPECT_NULL_ARG(imucal_calibration_create(NULL, b, &tmp), "imucal_calibration_create", "S");
  EXPECT_NULL_ARG(imucal_calibration_create(S, NULL, &tmp), "imucal_calibration_create", "b");
  EXPECT_NULL_ARG(imucal_calibration_create(S, b, NULL), "imucal_calibration_create", "out");
  EXPECT_ERR(imucal_calibration_create(m9nan, b, &tmp), IMUCAL_ERR_INVALID_ARGUMENT, "not finite");
  imucal_calibration_destroy(NULL);
  EXPECT_NULL_ARG(imucal_calibration_get(NULL, S, b), "imucal_calibration_get", "cal");
  EXPECT_NULL_ARG(imucal_calibration_load(NULL, IMUCAL_TRIAD_ACCELEROMETER, &tmp), "imucal_calibration_load", "path");
  EXPECT_NULL_ARG(imucal_calibration_load(path, IMUCAL_TRIAD_ACCELEROMETER, NULL), "imucal_calibration_load", "out");
  EXPECT_ERR(imucal_calibration_load(missing, IMUCAL_TRIAD_ACCELEROMETER, &tmp), IMUCAL_ERR_IO, missing);
  EXPECT_ERR(imucal_calibration_load(bad_json, IMUCAL_TRIAD_ACCELEROMETER, &tmp), IMUCAL_ERR_PARSE, "bad_args_garbled.json:");
  EXPECT_ERR(imucal_calibration_load(bad_csv, IMUCAL_TRIAD_ACCELEROMETER, &tmp), IMUCAL_ERR_PARSE, "bad_args_garbled.csv:2");
  EXPECT_OK(imucal_calibration_save_json(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 1.0, NULL));
  EXPECT_ERR(imucal_calibration_load(path, (imucal_triad)7, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "triad 7");
  CHECK(tmp == NULL);
  EXPECT_NULL_ARG(imucal_calibration_save_json(NULL, path, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), "imucal_calibration_save_json", "cal");
  EXPECT_NULL_ARG(imucal_calibration_save_json(cal, NULL, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), "imucal_calibration_save_json", "path");
  EXPECT_ERR(imucal_calibration_save_json(cal, path, (imucal_triad)-1, 1, ""), IMUCAL_ERR_OUT_OF_RANGE, "triad -1");
  EXPECT_ERR(imucal_calibration_save_json(cal, path, IMUCAL_TRIAD_ACCELEROMETER, nan, ""), IMUCAL_ERR_INVALID_ARGUMENT, "gravity");
  EXPECT_ERR(imucal_calibration_save_json(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 0, ""), IMUCAL_ERR_INVALID_ARGUMENT, "gravity");
  EXPECT_ERR(imucal_calibration_save_json(cal, missing, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), IMUCAL_ERR_IO, missing);
  EXPECT_NULL_ARG(imucal_calibration_save_csv(NULL, path), "imucal_calibration_save_csv", "cal");
  EXPECT_NULL_ARG(imucal_calibration_save_csv(cal, NULL), "imucal_calibration_save_csv", "path");
  EXPECT_ERR(imucal_calibration_save_csv(cal, missing_csv), IMUCAL_ERR_IO, missing_csv);
  /* a .json file is read as JSON: CSV there would not read back */
  EXPECT_ERR(imucal_calibration_save_csv(cal, missing), IMUCAL_ERR_INVALID_ARGUMENT, "name it .csv");
  EXPECT_ERR(imucal_calibration_save_json(cal, missing_csv, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), IMUCAL_ERR_INVALID_ARGUMENT, "name it .json");
  EXPECT_NULL_ARG(imucal_calibration_save(NULL, path, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), "imucal_calibration_save", "cal");
  EXPECT_NULL_ARG(imucal_calibration_save(cal, NULL, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), "imucal_calibration_save", "path");
  EXPECT_ERR(imucal_calibration_save(cal, path, (imucal_triad)3, 1, ""), IMUCAL_ERR_OUT_OF_RANGE, "triad 3");
  EXPECT_ERR(imucal_calibration_save(cal, path, IMUCAL_TRIAD_ACCELEROMETER, nan, ""), IMUCAL_ERR_INVALID_ARGUMENT, "gravity");
  EXPECT_ERR(imucal_calibration_save(cal, missing, IMUCAL_TRIAD_ACCELEROMETER, 1, ""), IMUCAL_ERR_IO, missing);
  EXPECT_ERR(imucal_calibration_save(cal, "cal.txt", IMUCAL_TRIAD_ACCELEROMETER, 1, ""), IMUCAL_ERR_INVALID_ARGUMENT, "unknown extension \".txt\"");
  EXPECT_ERR(imucal_calibration_save(cal, "cal.csv", IMUCAL_TRIAD_GYROSCOPE, 1, ""), IMUCAL_ERR_INVALID_ARGUMENT, "save the gyroscope block as .json");
  EXPECT_OK(imucal_calibration_save(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 1.0, NULL));
  EXPECT_NULL_ARG(imucal_calibration_apply(NULL, v3, out3), "imucal_calibration_apply", "cal");
  EXPECT_NULL_ARG(imucal_calibration_apply(cal, NULL, out3), "imucal_calibration_apply", "in");
  EXPECT_NULL_ARG(imucal_calibration_apply(cal, v3, NULL), "imucal_calibration_apply", "out");
  EXPECT_NULL_ARG(imucal_calibration_apply_aos_f64(NULL, xyz, xyz, 2), "imucal_calibration_apply_aos_f64", "cal");
  EXPECT_NULL_ARG(imucal_calibration_apply_aos_f64(cal, NULL, xyz, 2), "imucal_calibration_apply_aos_f64", "in");
  EXPECT_NULL_ARG(imucal_calibration_apply_aos_f64(cal, xyz, NULL, 2), "imucal_calibration_apply_aos_f64", "out");
  EXPECT_ERR(imucal_calibration_apply_aos_f64(cal, xyz, xyz, 0), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_calibration_apply_aos_f64: n is 0");
  EXPECT_NULL_ARG(imucal_calibration_apply_aos_f32(cal, NULL, xyzf, 2), "imucal_calibration_apply_aos_f32", "in");
  EXPECT_ERR(imucal_calibration_apply_aos_f32(cal, xyzf, xyzf, 0), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_calibration_apply_aos_f32: n is 0");
  EXPECT_NULL_ARG(imucal_calibration_apply_soa_f64(cal, xyz, xyz, NULL, xyz, xyz, xyz, 2), "imucal_calibration_apply_soa_f64", "z");
  EXPECT_NULL_ARG(imucal_calibration_apply_soa_f64(cal, xyz, xyz, xyz, xyz, NULL, xyz, 2), "imucal_calibration_apply_soa_f64", "oy");
  EXPECT_ERR(imucal_calibration_apply_soa_f64(cal, xyz, xyz, xyz, xyz, xyz, xyz, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
  EXPECT_NULL_ARG(imucal_calibration_apply_soa_f32(NULL, xyzf, xyzf, xyzf, xyzf, xyzf, xyzf, 2), "imucal_calibration_apply_soa_f32", "cal");
  EXPECT_ERR(imucal_calibration_apply_soa_f32(cal, xyzf, xyzf, xyzf, xyzf, xyzf, xyzf, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
  /* NaN through apply: documented pass-through, not an error */
  {
    double nv[3] = {nan, 0, 0};
    EXPECT_OK(imucal_calibration_apply(cal, nv, out3));
    CHECK(isnan(out3[0]));
  }
  EXPECT_NULL_ARG(imucal_calibration_inverse(NULL, &tmp), "imucal_calibration_inverse", "cal");
  EXPECT_NULL_ARG(imucal_calibration_inverse(cal, NULL), "imucal_calibration_inverse", "out");
  {
    const double zero[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    imucal_calibration* sing = NULL;
    EXPECT_OK(imucal_calibration_create(zero, b, &sing));
    EXPECT_ERR(imucal_calibration_inverse(sing, &tmp), IMUCAL_ERR_DEGENERATE, "imucal_calibration_inverse");
    EXPECT_ERR(imucal_calibration_to_imu_tk(sing, T9, k3, out3, NULL), IMUCAL_ERR_DEGENERATE, "imucal_calibration_to_imu_tk");
    EXPECT_ERR(imucal_calibration_to_ferraris(sing, T9, k3, out3), IMUCAL_ERR_DEGENERATE, "imucal_calibration_to_ferraris");
    imucal_calibration_destroy(sing);
  }
  EXPECT_NULL_ARG(imucal_calibration_to_imu_tk(NULL, T9, k3, out3, NULL), "imucal_calibration_to_imu_tk", "cal");
  EXPECT_NULL_ARG(imucal_calibration_to_imu_tk(cal, NULL, k3, out3, NULL), "imucal_calibration_to_imu_tk", "T");
  EXPECT_NULL_ARG(imucal_calibration_to_ferraris(cal, T9, NULL, out3), "imucal_calibration_to_ferraris", "k");
  EXPECT_NULL_ARG(imucal_calibration_to_ferraris(cal, T9, k3, NULL), "imucal_calibration_to_ferraris", "b");
  EXPECT_NULL_ARG(imucal_calibration_from_ferraris(NULL, k3, b, &tmp), "imucal_calibration_from_ferraris", "R");
  EXPECT_NULL_ARG(imucal_calibration_from_ferraris(S, k3, b, NULL), "imucal_calibration_from_ferraris", "out");
  {
    const double kz[3] = {1, 0, 1};
    EXPECT_ERR(imucal_calibration_from_ferraris(S, kz, b, &tmp), IMUCAL_ERR_DEGENERATE, "imucal_calibration_from_ferraris");
  }

  /* ------------------------------------------------------------- statistics, bias */
  {
    imucal_block_stats st;
    BIG(imucal_block_stats)
    big;
    double bad[6] = {1, 2, 3, 4, nan, 6};
    st.struct_size = sizeof st;
    EXPECT_NULL_ARG(imucal_block_stats_compute(NULL, 2, &st), "imucal_block_stats_compute", "xyz");
    EXPECT_NULL_ARG(imucal_block_stats_compute(xyz, 2, NULL), "imucal_block_stats_compute", "out");
    EXPECT_ERR(imucal_block_stats_compute(xyz, 0, &st), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_block_stats_compute(bad, 2, &st), IMUCAL_ERR_INVALID_ARGUMENT, "sample 1");
    st.struct_size = sizeof st - 1;
    EXPECT_ERR(imucal_block_stats_compute(xyz, 2, &st), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size");
    memset(&big, 0xAB, sizeof big);
    big.s.struct_size = sizeof big;
    EXPECT_OK(imucal_block_stats_compute(xyz, 2, &big.s));
    CHECK(big.s.count == 2 && big.s.struct_size == sizeof big && big.tail[0] == 0 && big.tail[23] == 0);
  }
  EXPECT_NULL_ARG(imucal_bias_three_pose(NULL, out3), "imucal_bias_three_pose", "m");
  EXPECT_NULL_ARG(imucal_bias_three_pose(m9, NULL), "imucal_bias_three_pose", "bias");
  EXPECT_ERR(imucal_bias_three_pose(m9nan, out3), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_bias_three_pose");
  EXPECT_NULL_ARG(imucal_bias_six_position(NULL, out3), "imucal_bias_six_position", "m");
  EXPECT_NULL_ARG(imucal_bias_six_position(m18, NULL), "imucal_bias_six_position", "bias");
  {
    double bad[18];
    memcpy(bad, m18, sizeof bad);
    bad[17] = nan;
    EXPECT_ERR(imucal_bias_six_position(bad, out3), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_bias_six_position");
  }

  /* ---------------------------------------------------------------- gram-schmidt */
  {
    imucal_gram_schmidt_options o;
    imucal_gram_schmidt_info info;
    BIG(imucal_gram_schmidt_options)
    big;
    imucal_gram_schmidt_options_init(NULL);
    imucal_gram_schmidt_options_init(&o);
    info.struct_size = sizeof info;
    EXPECT_NULL_ARG(imucal_gram_schmidt_calibrate(NULL, NULL, &o, &tmp, &info), "imucal_gram_schmidt_calibrate", "m");
    EXPECT_NULL_ARG(imucal_gram_schmidt_calibrate(m9, NULL, &o, NULL, &info), "imucal_gram_schmidt_calibrate", "out");
    EXPECT_ERR(imucal_gram_schmidt_calibrate(m9nan, NULL, &o, &tmp, NULL), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_gram_schmidt_calibrate");
    o.struct_size = 0;
    EXPECT_ERR(imucal_gram_schmidt_calibrate(m9, NULL, &o, &tmp, NULL), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 0");
    imucal_gram_schmidt_options_init(&o);
    info.struct_size = 8;
    EXPECT_ERR(imucal_gram_schmidt_calibrate(m9, NULL, &o, &tmp, &info), IMUCAL_ERR_STRUCT_SIZE, "info->struct_size is 8");
    o.gravity = nan;
    EXPECT_ERR(imucal_gram_schmidt_calibrate(m9, NULL, &o, &tmp, NULL), IMUCAL_ERR_INVALID_ARGUMENT, "gravity");
    memset(&big, 0, sizeof big);
    imucal_gram_schmidt_options_init(&big.s);
    big.s.struct_size = sizeof big;
    EXPECT_OK(imucal_gram_schmidt_calibrate(m9, NULL, &big.s, &tmp, NULL));
    imucal_calibration_destroy(tmp);
    tmp = NULL;
    big.tail[5] = 1;
    EXPECT_ERR(imucal_gram_schmidt_calibrate(m9, NULL, &big.s, &tmp, NULL), IMUCAL_ERR_STRUCT_SIZE, "not zero");
  }

  /* ----------------------------------------------------------------------- tilt */
  {
    imucal_tilt t;
    const double zero[3] = {0, 0, 0}, nv[3] = {0, nan, 1};
    double ang;
    t.struct_size = sizeof t;
    EXPECT_NULL_ARG(imucal_tilt_from_accel(NULL, &t), "imucal_tilt_from_accel", "accel");
    EXPECT_NULL_ARG(imucal_tilt_from_accel(v3, NULL), "imucal_tilt_from_accel", "out");
    EXPECT_ERR(imucal_tilt_from_accel(zero, &t), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_tilt_from_accel");
    EXPECT_ERR(imucal_tilt_from_accel(nv, &t), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_tilt_from_accel");
    t.struct_size = 1;
    EXPECT_ERR(imucal_tilt_from_accel(v3, &t), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 1");
    EXPECT_NULL_ARG(imucal_inclination_between(NULL, v3, &ang), "imucal_inclination_between", "a");
    EXPECT_NULL_ARG(imucal_inclination_between(v3, v3, NULL), "imucal_inclination_between", "out_rad");
    EXPECT_ERR(imucal_inclination_between(v3, nv, &ang), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_inclination_between");
  }

  /* ------------------------------------------------------------------ recordings */
  imucal_recording_view_init(NULL);
  {
    imucal_recording_view v = view;
    BIG(imucal_recording_view)
    big;
    double tbad[4] = {0, 0.01, 0.01, 0.03};
    EXPECT_NULL_ARG(imucal_still_detect(NULL, NULL, &det), "imucal_still_detect", "recording");
    EXPECT_NULL_ARG(imucal_still_detect(&view, NULL, NULL), "imucal_still_detect", "out");
    v.struct_size = sizeof v - 8;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_STRUCT_SIZE, "recording->struct_size");
    v = view;
    v.count = 0;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_INVALID_ARGUMENT, "recording->count is 0");
    v = view;
    v.t_s = NULL;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_NULL_POINTER, "recording->t_s is NULL");
    v = view;
    v.accel = NULL;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_NULL_POINTER, "recording->accel is NULL");
    v = view;
    rec.accel[3 * 77 + 1] = nan;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_INVALID_ARGUMENT, "77");
    rec.accel[3 * 77 + 1] = 0;
    v.count = 4;
    v.t_s = tbad;
    EXPECT_ERR(imucal_still_detect(&v, NULL, &det), IMUCAL_ERR_INVALID_ARGUMENT, "sample 2");
    memset(&big, 0, sizeof big);
    big.s = view;
    big.s.struct_size = sizeof big;
    {
      imucal_still_detection* d2 = NULL;
      EXPECT_OK(imucal_still_detect(&big.s, NULL, &d2));
      imucal_still_detection_destroy(d2);
    }
    big.tail[0] = 0x01;
    EXPECT_ERR(imucal_still_detect(&big.s, NULL, &det), IMUCAL_ERR_STRUCT_SIZE, "not zero");
  }

  /* ------------------------------------------------------------- still detection */
  {
    imucal_still_options o;
    imucal_still_summary su;
    imucal_still_interval iv;
    imucal_still_detection* d2 = NULL;
    imucal_still_options_init(NULL);
    imucal_still_options_init(&o);
    o.window_s = nan;
    EXPECT_ERR(imucal_still_detect(&view, &o, &d2), IMUCAL_ERR_INVALID_ARGUMENT, "window_s");
    imucal_still_options_init(&o);
    o.struct_size = 0;
    EXPECT_ERR(imucal_still_detect(&view, &o, &d2), IMUCAL_ERR_STRUCT_SIZE, "still options->struct_size is 0");
    CHECK(d2 == NULL);
    su.struct_size = sizeof su;
    iv.struct_size = sizeof iv;
    EXPECT_NULL_ARG(imucal_still_detection_summary(NULL, &su), "imucal_still_detection_summary", "detection");
    EXPECT_NULL_ARG(imucal_still_detection_summary(det, NULL), "imucal_still_detection_summary", "out");
    su.struct_size = sizeof su - 1;
    EXPECT_ERR(imucal_still_detection_summary(det, &su), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size");
    EXPECT_NULL_ARG(imucal_still_detection_interval(NULL, 0, &iv), "imucal_still_detection_interval", "detection");
    EXPECT_NULL_ARG(imucal_still_detection_interval(det, 0, NULL), "imucal_still_detection_interval", "out");
    EXPECT_ERR(imucal_still_detection_interval(det, 1000, &iv), IMUCAL_ERR_OUT_OF_RANGE, "interval 1000");
    iv.struct_size = 0;
    EXPECT_ERR(imucal_still_detection_interval(det, 0, &iv), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 0");
    EXPECT_NULL_ARG(imucal_still_detection_rejected(NULL, 0, &sz, &sz, &str), "imucal_still_detection_rejected", "detection");
    EXPECT_ERR(imucal_still_detection_rejected(det, 0, &sz, &sz, &str), IMUCAL_ERR_OUT_OF_RANGE, "rejected interval 0");
    imucal_still_detection_destroy(NULL);
  }

  /* ---------------------------------------------------------------- six-position */
  {
    imucal_six_position_options o;
    imucal_six_position_info info;
    imucal_six_position* r2 = NULL;
    double bad[18];
    imucal_six_position_options_init(NULL);
    imucal_six_position_options_init(&o);
    memcpy(bad, m18, sizeof bad);
    bad[7] = nan;
    EXPECT_NULL_ARG(imucal_six_position_calibrate(NULL, &o, &r2), "imucal_six_position_calibrate", "pose_means");
    EXPECT_NULL_ARG(imucal_six_position_calibrate(m18, &o, NULL), "imucal_six_position_calibrate", "out");
    EXPECT_ERR(imucal_six_position_calibrate(bad, &o, &r2), IMUCAL_ERR_DEGENERATE, "+Y up");
    o.bias_rule = 5;
    EXPECT_ERR(imucal_six_position_calibrate(m18, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "options->bias_rule 5");
    imucal_six_position_options_init(&o);
    o.gravity = -1;
    EXPECT_ERR(imucal_six_position_calibrate(m18, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "gravity");
    imucal_six_position_options_init(&o);
    o.struct_size = sizeof o / 2;
    EXPECT_ERR(imucal_six_position_calibrate(m18, &o, &r2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size");
    CHECK(r2 == NULL);
    EXPECT_NULL_ARG(imucal_six_position_run(NULL, NULL, NULL, &r2), "imucal_six_position_run", "recording");
    EXPECT_NULL_ARG(imucal_six_position_run(&view, NULL, NULL, NULL), "imucal_six_position_run", "out");
    {
      imucal_still_options so;
      imucal_still_options_init(&so);
      so.min_duration_s = -1;
      EXPECT_ERR(imucal_six_position_run(&view, NULL, &so, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "min_duration_s");
    }
    imucal_six_position_destroy(NULL);
    EXPECT_NULL_ARG(imucal_six_position_calibration(NULL, 0, &tmp), "imucal_six_position_calibration", "result");
    EXPECT_NULL_ARG(imucal_six_position_calibration(six, 0, NULL), "imucal_six_position_calibration", "out");
    info.struct_size = sizeof info;
    EXPECT_NULL_ARG(imucal_six_position_get_info(NULL, &info), "imucal_six_position_get_info", "result");
    EXPECT_NULL_ARG(imucal_six_position_get_info(six, NULL), "imucal_six_position_get_info", "out");
    info.struct_size = 16;
    EXPECT_ERR(imucal_six_position_get_info(six, &info), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 16");
    EXPECT_NULL_ARG(imucal_six_position_warning_count(NULL, &sz), "imucal_six_position_warning_count", "result");
    EXPECT_NULL_ARG(imucal_six_position_warning_count(six, NULL), "imucal_six_position_warning_count", "count");
    EXPECT_NULL_ARG(imucal_six_position_warning(NULL, 0, &str), "imucal_six_position_warning", "result");
    EXPECT_NULL_ARG(imucal_six_position_warning(six, 0, NULL), "imucal_six_position_warning", "text");
    EXPECT_ERR(imucal_six_position_warning(six, 99, &str), IMUCAL_ERR_OUT_OF_RANGE, "warning 99");
  }

  /* -------------------------------------------------------------------- Ferraris */
  {
    imucal_ferraris_options o;
    imucal_ferraris_info info;
    imucal_ferraris* fr = NULL;
    size_t sec[18];
    double w3[3];
    const double z3[3] = {0, 0, 0};
    imucal_ferraris_options_init(NULL);
    imucal_ferraris_options_init(&o);
    EXPECT_NULL_ARG(imucal_ferraris_calibrate(NULL, NULL, &o, NULL, &fr), "imucal_ferraris_calibrate", "recording");
    EXPECT_NULL_ARG(imucal_ferraris_calibrate(&view, NULL, &o, NULL, NULL), "imucal_ferraris_calibrate", "out");
    EXPECT_ERR(imucal_ferraris_calibrate(&view, NULL, &o, NULL, &fr), IMUCAL_ERR_INVALID_ARGUMENT, "no gyroscope");
    o.gyro_output_unit = 7;
    EXPECT_ERR(imucal_ferraris_calibrate(&view, NULL, &o, NULL, &fr), IMUCAL_ERR_INVALID_ARGUMENT, "options->gyro_output_unit 7");
    imucal_ferraris_options_init(&o);
    o.gravity = nan;
    EXPECT_ERR(imucal_ferraris_calibrate(&view, NULL, &o, NULL, &fr), IMUCAL_ERR_INVALID_ARGUMENT, "options->gravity");
    imucal_ferraris_options_init(&o);
    o.rotation_angle_rad = 0.0;
    EXPECT_ERR(imucal_ferraris_calibrate(&view, NULL, &o, NULL, &fr), IMUCAL_ERR_INVALID_ARGUMENT, "rotation angle");
    imucal_ferraris_options_init(&o);
    o.struct_size = sizeof o / 2;
    EXPECT_ERR(imucal_ferraris_calibrate(&view, NULL, &o, NULL, &fr), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size");
    CHECK(fr == NULL);
    imucal_ferraris_destroy(NULL);
    EXPECT_NULL_ARG(imucal_ferraris_accel_calibration(NULL, &tmp), "imucal_ferraris_accel_calibration", "result");
    EXPECT_NULL_ARG(imucal_ferraris_gyro_calibration(NULL, &tmp), "imucal_ferraris_gyro_calibration", "result");
    info.struct_size = sizeof info;
    EXPECT_NULL_ARG(imucal_ferraris_get_info(NULL, &info), "imucal_ferraris_get_info", "result");
    EXPECT_NULL_ARG(imucal_ferraris_apply_gyro(NULL, z3, z3, w3), "imucal_ferraris_apply_gyro", "result");
    EXPECT_NULL_ARG(imucal_ferraris_warning_count(NULL, &sz), "imucal_ferraris_warning_count", "result");
    EXPECT_NULL_ARG(imucal_ferraris_warning(NULL, 0, &str), "imucal_ferraris_warning", "result");
    EXPECT_NULL_ARG(imucal_ferraris_load_sections(NULL, sec), "imucal_ferraris_load_sections", "path");
    EXPECT_NULL_ARG(imucal_ferraris_load_sections("x.json", NULL), "imucal_ferraris_load_sections", "sections");
    EXPECT_ERR(imucal_ferraris_load_sections("/nonexistent/x.json", sec), IMUCAL_ERR_IO, "/nonexistent/x.json");
  }

  /* -------------------------------------------------------------- multi-position */
  {
    imucal_multi_position_options o;
    imucal_multi_position_info info;
    imucal_multi_position* r2 = NULL;
    double bad[42];
    size_t counts[14];
    imucal_multi_position_options_init(NULL);
    imucal_multi_position_options_init(&o);
    memcpy(bad, mp_means, sizeof bad);
    bad[3 * 9 + 2] = nan;
    for (k = 0; k < 14; ++k) counts[k] = 100;
    counts[3] = 0;
    EXPECT_NULL_ARG(imucal_multi_position_calibrate(NULL, NULL, NULL, 14, &o, &r2), "imucal_multi_position_calibrate", "means");
    EXPECT_NULL_ARG(imucal_multi_position_calibrate(mp_means, NULL, NULL, 14, &o, NULL), "imucal_multi_position_calibrate", "out");
    EXPECT_ERR(imucal_multi_position_calibrate(mp_means, NULL, NULL, 0, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_multi_position_calibrate: n is 0");
    EXPECT_ERR(imucal_multi_position_calibrate(bad, NULL, NULL, 14, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "9");
    EXPECT_ERR(imucal_multi_position_calibrate(mp_means, NULL, counts, 14, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "pose 3");
    o.weighting = 2;
    EXPECT_ERR(imucal_multi_position_calibrate(mp_means, NULL, NULL, 14, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "options->weighting 2");
    imucal_multi_position_options_init(&o);
    o.tolerance = nan;
    EXPECT_ERR(imucal_multi_position_calibrate(mp_means, NULL, NULL, 14, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "tolerance");
    imucal_multi_position_options_init(&o);
    o.struct_size = 3;
    EXPECT_ERR(imucal_multi_position_calibrate(mp_means, NULL, NULL, 14, &o, &r2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 3");
    CHECK(r2 == NULL);
    EXPECT_NULL_ARG(imucal_multi_position_run(NULL, NULL, NULL, &r2), "imucal_multi_position_run", "recording");
    EXPECT_NULL_ARG(imucal_multi_position_run(&view, NULL, NULL, NULL), "imucal_multi_position_run", "out");
    EXPECT_ERR(imucal_multi_position_run(&view, NULL, NULL, &r2), IMUCAL_ERR_DEGENERATE, "6"); /* six poses < 9 */
    imucal_multi_position_destroy(NULL);
    EXPECT_NULL_ARG(imucal_multi_position_calibration(NULL, &tmp), "imucal_multi_position_calibration", "result");
    EXPECT_NULL_ARG(imucal_multi_position_calibration(mp, NULL), "imucal_multi_position_calibration", "out");
    info.struct_size = sizeof info;
    EXPECT_NULL_ARG(imucal_multi_position_get_info(NULL, &info), "imucal_multi_position_get_info", "result");
    EXPECT_NULL_ARG(imucal_multi_position_get_info(mp, NULL), "imucal_multi_position_get_info", "out");
    info.struct_size = sizeof info - 8;
    EXPECT_ERR(imucal_multi_position_get_info(mp, &info), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size");
    EXPECT_NULL_ARG(imucal_multi_position_warning_count(NULL, &sz), "imucal_multi_position_warning_count", "result");
    EXPECT_NULL_ARG(imucal_multi_position_warning_count(mp, NULL), "imucal_multi_position_warning_count", "count");
    EXPECT_NULL_ARG(imucal_multi_position_warning(NULL, 0, &str), "imucal_multi_position_warning", "result");
    EXPECT_NULL_ARG(imucal_multi_position_warning(mp, 0, NULL), "imucal_multi_position_warning", "text");
    EXPECT_ERR(imucal_multi_position_warning(mp, 1000, &str), IMUCAL_ERR_OUT_OF_RANGE, "warning 1000");
  }

  /* ------------------------------------------------------------------- ellipsoid */
  {
    imucal_ellipsoid_options o;
    imucal_ellipsoid_info info;
    imucal_sphere_coverage cov;
    imucal_ellipsoid* r2 = NULL;
    double bad[3 * 40];
    imucal_ellipsoid_options_init(NULL);
    imucal_ellipsoid_options_magneto(NULL, 2);
    imucal_ellipsoid_options_calibrate3(NULL, 1000);
    imucal_ellipsoid_options_init(&o);
    memcpy(bad, pts, sizeof bad);
    bad[3 * 12] = nan;
    EXPECT_NULL_ARG(imucal_ellipsoid_fit(NULL, 40, &o, &r2), "imucal_ellipsoid_fit", "points");
    EXPECT_NULL_ARG(imucal_ellipsoid_fit(pts, 40, &o, NULL), "imucal_ellipsoid_fit", "out");
    EXPECT_ERR(imucal_ellipsoid_fit(pts, 0, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_ellipsoid_fit: n is 0");
    EXPECT_ERR(imucal_ellipsoid_fit(pts, 5, &o, &r2), IMUCAL_ERR_DEGENERATE, "imucal_ellipsoid_fit");
    EXPECT_ERR(imucal_ellipsoid_fit(bad, 40, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "12");
    o.target = nan;
    EXPECT_ERR(imucal_ellipsoid_fit(pts, 40, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "options->target");
    imucal_ellipsoid_options_init(&o);
    o.reject_sigma = -1;
    EXPECT_ERR(imucal_ellipsoid_fit(pts, 40, &o, &r2), IMUCAL_ERR_INVALID_ARGUMENT, "reject_sigma");
    imucal_ellipsoid_options_init(&o);
    o.struct_size = sizeof o - 1;
    EXPECT_ERR(imucal_ellipsoid_fit(pts, 40, &o, &r2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size");
    CHECK(r2 == NULL);
    imucal_ellipsoid_destroy(NULL);
    EXPECT_NULL_ARG(imucal_ellipsoid_calibration(NULL, &tmp), "imucal_ellipsoid_calibration", "result");
    EXPECT_NULL_ARG(imucal_ellipsoid_calibration(ell, NULL), "imucal_ellipsoid_calibration", "out");
    info.struct_size = sizeof info;
    EXPECT_NULL_ARG(imucal_ellipsoid_get_info(NULL, &info), "imucal_ellipsoid_get_info", "result");
    EXPECT_NULL_ARG(imucal_ellipsoid_get_info(ell, NULL), "imucal_ellipsoid_get_info", "out");
    info.struct_size = 0;
    EXPECT_ERR(imucal_ellipsoid_get_info(ell, &info), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 0");
    EXPECT_NULL_ARG(imucal_ellipsoid_rejected(NULL, 0, &sz), "imucal_ellipsoid_rejected", "result");
    EXPECT_NULL_ARG(imucal_ellipsoid_rejected(ell, 0, NULL), "imucal_ellipsoid_rejected", "point");
    EXPECT_ERR(imucal_ellipsoid_rejected(ell, 0, &sz), IMUCAL_ERR_OUT_OF_RANGE, "rejected point 0");
    EXPECT_NULL_ARG(imucal_ellipsoid_warning_count(NULL, &sz), "imucal_ellipsoid_warning_count", "result");
    EXPECT_NULL_ARG(imucal_ellipsoid_warning_count(ell, NULL), "imucal_ellipsoid_warning_count", "count");
    EXPECT_NULL_ARG(imucal_ellipsoid_warning(NULL, 0, &str), "imucal_ellipsoid_warning", "result");
    EXPECT_NULL_ARG(imucal_ellipsoid_warning(ell, 0, NULL), "imucal_ellipsoid_warning", "text");
    EXPECT_ERR(imucal_ellipsoid_warning(ell, 50, &str), IMUCAL_ERR_OUT_OF_RANGE, "warning 50");
    cov.struct_size = sizeof cov;
    EXPECT_NULL_ARG(imucal_sphere_coverage_compute(NULL, 3, &cov), "imucal_sphere_coverage_compute", "xyz");
    EXPECT_NULL_ARG(imucal_sphere_coverage_compute(pts, 3, NULL), "imucal_sphere_coverage_compute", "out");
    EXPECT_OK(imucal_sphere_coverage_compute(NULL, 0, &cov)); /* documented: zero figures */
    CHECK(cov.directions == 0 && cov.cells_hit == 0);
    EXPECT_OK(imucal_sphere_coverage_compute(bad, 40, &cov)); /* non-finite vectors skipped */
    CHECK(cov.directions == 39);
    cov.struct_size = 7;
    EXPECT_ERR(imucal_sphere_coverage_compute(pts, 3, &cov), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 7");
  }

  /* ---------------------------------------------------- poses, correction, monitor */
  {
    imucal_pose_correction c;
    imucal_pose_monitor_options o;
    imucal_pose_feedback fb;
    BIG(imucal_pose_feedback)
    bigfb;
    BIG(imucal_pose_monitor_options)
    bigo;
    imucal_pose_monitor* m2 = NULL;
    const double zero[3] = {0, 0, 0}, nv[3] = {nan, 0, 1};
    double up[3];
    CHECK(strcmp(imucal_canonical_pose_name((imucal_canonical_pose)17), "?") == 0);
    EXPECT_NULL_ARG(imucal_canonical_up(IMUCAL_POSE_POS_X, NULL), "imucal_canonical_up", "up");
    EXPECT_ERR(imucal_canonical_up((imucal_canonical_pose)-1, up), IMUCAL_ERR_OUT_OF_RANGE, "pose -1");
    c.struct_size = sizeof c;
    EXPECT_NULL_ARG(imucal_pose_correction_compute(NULL, v3, &c), "imucal_pose_correction_compute", "measured_up");
    EXPECT_NULL_ARG(imucal_pose_correction_compute(v3, NULL, &c), "imucal_pose_correction_compute", "required_up");
    EXPECT_NULL_ARG(imucal_pose_correction_compute(v3, v3, NULL), "imucal_pose_correction_compute", "out");
    EXPECT_ERR(imucal_pose_correction_compute(zero, v3, &c), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_pose_correction_compute");
    EXPECT_ERR(imucal_pose_correction_compute(v3, nv, &c), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_pose_correction_compute");
    c.struct_size = 4;
    EXPECT_ERR(imucal_pose_correction_compute(v3, v3, &c), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 4");

    imucal_pose_monitor_options_init(NULL);
    imucal_pose_monitor_options_init(&o);
    EXPECT_NULL_ARG(imucal_pose_monitor_options_set_units(NULL, 1, 1), "imucal_pose_monitor_options_set_units", "options");
    EXPECT_ERR(imucal_pose_monitor_options_set_units(&o, nan, 1), IMUCAL_ERR_INVALID_ARGUMENT, "accel_units_per_g");
    EXPECT_ERR(imucal_pose_monitor_options_set_units(&o, 1, 0), IMUCAL_ERR_INVALID_ARGUMENT, "gyro_units_per_dps");
    EXPECT_OK(imucal_pose_monitor_options_set_units(&o, 9.80665, TEST_PI / 180));
    CHECK(fabs(o.expected_magnitude - 9.80665) < 1e-15);
    o.struct_size = 0;
    EXPECT_ERR(imucal_pose_monitor_options_set_units(&o, 1, 1), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 0");
    EXPECT_ERR(imucal_pose_monitor_create(&o, &m2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 0");
    EXPECT_NULL_ARG(imucal_pose_monitor_create(NULL, NULL), "imucal_pose_monitor_create", "out");
    imucal_pose_monitor_options_init(&o);
    o.window_s = nan;
    EXPECT_ERR(imucal_pose_monitor_create(&o, &m2), IMUCAL_ERR_INVALID_ARGUMENT, "window_s");
    imucal_pose_monitor_options_init(&o);
    o.required_up[0] = o.required_up[1] = o.required_up[2] = 0;
    EXPECT_ERR(imucal_pose_monitor_create(&o, &m2), IMUCAL_ERR_INVALID_ARGUMENT, "required_up");
    imucal_pose_monitor_options_init(&o);
    o.still_accel_variance = -1;
    EXPECT_ERR(imucal_pose_monitor_create(&o, &m2), IMUCAL_ERR_INVALID_ARGUMENT, "accel_variance");
    CHECK(m2 == NULL);
    memset(&bigo, 0, sizeof bigo);
    imucal_pose_monitor_options_init(&bigo.s);
    bigo.s.struct_size = sizeof bigo;
    EXPECT_OK(imucal_pose_monitor_create(&bigo.s, &m2));
    imucal_pose_monitor_destroy(m2);
    m2 = NULL;
    bigo.tail[23] = 0xFF;
    EXPECT_ERR(imucal_pose_monitor_create(&bigo.s, &m2), IMUCAL_ERR_STRUCT_SIZE, "not zero");
    imucal_pose_monitor_destroy(NULL);

    fb.struct_size = sizeof fb;
    EXPECT_NULL_ARG(imucal_pose_monitor_push(NULL, 0, v3, NULL, &fb), "imucal_pose_monitor_push", "monitor");
    EXPECT_NULL_ARG(imucal_pose_monitor_push(mon, 0, NULL, NULL, &fb), "imucal_pose_monitor_push", "accel");
    EXPECT_ERR(imucal_pose_monitor_push(mon, 0, nv, NULL, &fb), IMUCAL_ERR_INVALID_ARGUMENT, "non-finite");
    EXPECT_ERR(imucal_pose_monitor_push(mon, nan, v3, NULL, &fb), IMUCAL_ERR_INVALID_ARGUMENT, "non-finite");
    EXPECT_ERR(imucal_pose_monitor_push(mon, 0.5, v3, nv, &fb), IMUCAL_ERR_INVALID_ARGUMENT, "non-finite");
    fb.struct_size = sizeof fb - 1;
    EXPECT_ERR(imucal_pose_monitor_push(mon, 0, v3, NULL, &fb), IMUCAL_ERR_STRUCT_SIZE, "feedback->struct_size");
    fb.struct_size = sizeof fb;
    EXPECT_OK(imucal_pose_monitor_feedback(mon, &fb));
    CHECK(fb.rejected_samples == 3 && fb.window_samples == 0); /* a wrong struct_size pushes nothing */
    EXPECT_NULL_ARG(imucal_pose_monitor_push_batch(NULL, rec.t, rec.accel, NULL, 10, &fb), "imucal_pose_monitor_push_batch", "monitor");
    EXPECT_NULL_ARG(imucal_pose_monitor_push_batch(mon, rec.t, NULL, NULL, 10, &fb), "imucal_pose_monitor_push_batch", "accel");
    EXPECT_ERR(imucal_pose_monitor_push_batch(mon, NULL, rec.accel, NULL, 10, &fb), IMUCAL_ERR_NULL_POINTER, "t_s is NULL");
    EXPECT_ERR(imucal_pose_monitor_push_batch(mon, rec.t, rec.accel, NULL, 0, &fb), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_pose_monitor_push_batch: n is 0");
    fb.struct_size = 0;
    EXPECT_ERR(imucal_pose_monitor_push_batch(mon, rec.t, rec.accel, NULL, 10, &fb), IMUCAL_ERR_STRUCT_SIZE, "feedback->struct_size is 0");
    EXPECT_NULL_ARG(imucal_pose_monitor_feedback(NULL, &fb), "imucal_pose_monitor_feedback", "monitor");
    EXPECT_NULL_ARG(imucal_pose_monitor_feedback(mon, NULL), "imucal_pose_monitor_feedback", "feedback");
    EXPECT_ERR(imucal_pose_monitor_feedback(mon, &fb), IMUCAL_ERR_STRUCT_SIZE, "feedback->struct_size is 0");
    memset(&bigfb, 0x5A, sizeof bigfb);
    bigfb.s.struct_size = sizeof bigfb;
    EXPECT_OK(imucal_pose_monitor_feedback(mon, &bigfb.s));
    CHECK(bigfb.tail[0] == 0 && bigfb.tail[23] == 0 && bigfb.s.rejected_samples == 3);
    CHECK(bigfb.s.correction.struct_size == sizeof(imucal_pose_correction));
    EXPECT_NULL_ARG(imucal_pose_monitor_reset(NULL), "imucal_pose_monitor_reset", "monitor");
    EXPECT_NULL_ARG(imucal_pose_monitor_capacity(NULL, &sz), "imucal_pose_monitor_capacity", "monitor");
    EXPECT_NULL_ARG(imucal_pose_monitor_capacity(mon, NULL), "imucal_pose_monitor_capacity", "capacity");
  }

  /* ------------------------------------------------------------------ placement */
  {
    imucal_placement_options o;
    imucal_placement_summary su;
    imucal_sensor_placement sp;
    imucal_joint_placement jp;
    imucal_placement* p2 = NULL;
    const double nv[3] = {nan, 0, 1};
    int pass = 7;
    imucal_placement_options_init(NULL);
    imucal_placement_options_init(&o);
    EXPECT_NULL_ARG(imucal_placement_load(NULL, &o, &p2), "imucal_placement_load", "path");
    EXPECT_NULL_ARG(imucal_placement_load(bad_model, &o, NULL), "imucal_placement_load", "out");
    EXPECT_ERR(imucal_placement_load(missing, &o, &p2), IMUCAL_ERR_IO, missing);
    EXPECT_ERR(imucal_placement_load(bad_model, &o, &p2), IMUCAL_ERR_PARSE, "bad_args_model.json:1:");
    EXPECT_ERR(imucal_placement_load(bad_model, &o, &p2), IMUCAL_ERR_PARSE, "sensors.a.up");
    EXPECT_ERR(imucal_placement_load(bad_json, &o, &p2), IMUCAL_ERR_PARSE, "bad_args_garbled.json:");
    EXPECT_NULL_ARG(imucal_placement_parse(NULL, "x", &o, &p2), "imucal_placement_parse", "json");
    EXPECT_NULL_ARG(imucal_placement_parse("{}", "x", &o, NULL), "imucal_placement_parse", "out");
    EXPECT_ERR(imucal_placement_parse("", NULL, &o, &p2), IMUCAL_ERR_PARSE, "<string>");
    EXPECT_ERR(imucal_placement_parse("{\"format\": \"imucal-placement\", \"version\": 9, \"sensors\": {}}", "v9", &o, &p2),
               IMUCAL_ERR_UNSUPPORTED, "v9");
    o.struct_size = 2;
    EXPECT_ERR(imucal_placement_load(bad_model, &o, &p2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 2");
    CHECK(p2 == NULL);
    imucal_placement_destroy(NULL);
    EXPECT_NULL_ARG(imucal_placement_model_size(NULL, &sz, &sz), "imucal_placement_model_size", "placement");
    EXPECT_OK(imucal_placement_model_size(pl, NULL, NULL));
    EXPECT_NULL_ARG(imucal_placement_sensor_name(NULL, 0, &str), "imucal_placement_sensor_name", "placement");
    EXPECT_NULL_ARG(imucal_placement_sensor_name(pl, 0, NULL), "imucal_placement_sensor_name", "name");
    EXPECT_ERR(imucal_placement_sensor_name(pl, 1, &str), IMUCAL_ERR_OUT_OF_RANGE, "sensor 1");
    EXPECT_NULL_ARG(imucal_placement_joint_name(NULL, 0, &str), "imucal_placement_joint_name", "placement");
    EXPECT_NULL_ARG(imucal_placement_joint_name(pl, 0, NULL), "imucal_placement_joint_name", "name");
    EXPECT_ERR(imucal_placement_joint_name(pl, 0, &str), IMUCAL_ERR_OUT_OF_RANGE, "joint 0");
    su.struct_size = sizeof su;
    sp.struct_size = sizeof sp;
    jp.struct_size = sizeof jp;
    EXPECT_ERR(imucal_placement_report_summary(pl, &su), IMUCAL_ERR_OUT_OF_RANGE, "no report yet");
    EXPECT_ERR(imucal_placement_report_sensor(pl, 0, &sp), IMUCAL_ERR_OUT_OF_RANGE, "no report yet");
    EXPECT_ERR(imucal_placement_report_joint(pl, 0, &jp), IMUCAL_ERR_OUT_OF_RANGE, "no report yet");
    EXPECT_ERR(imucal_placement_report_list(pl, IMUCAL_PLACEMENT_MISSING, 0, &str), IMUCAL_ERR_OUT_OF_RANGE, "no report yet");
    EXPECT_NULL_ARG(imucal_placement_set_reading(NULL, "a", v3, 1), "imucal_placement_set_reading", "placement");
    EXPECT_NULL_ARG(imucal_placement_set_reading(pl, NULL, v3, 1), "imucal_placement_set_reading", "sensor");
    EXPECT_NULL_ARG(imucal_placement_set_reading(pl, "a", NULL, 1), "imucal_placement_set_reading", "accel_mean");
    EXPECT_NULL_ARG(imucal_placement_set_monitor(NULL, "a", mon), "imucal_placement_set_monitor", "placement");
    EXPECT_NULL_ARG(imucal_placement_set_monitor(pl, NULL, mon), "imucal_placement_set_monitor", "sensor");
    EXPECT_NULL_ARG(imucal_placement_set_monitor(pl, "a", NULL), "imucal_placement_set_monitor", "monitor");
    EXPECT_NULL_ARG(imucal_placement_clear_readings(NULL), "imucal_placement_clear_readings", "placement");
    EXPECT_NULL_ARG(imucal_placement_check(NULL, &pass), "imucal_placement_check", "placement");
    /* a NaN reading is no error here: the check reports it as an invalid reading */
    EXPECT_OK(imucal_placement_set_reading(pl, "a", nv, 1));
    EXPECT_OK(imucal_placement_check(pl, &pass));
    CHECK(pass == 0);
    EXPECT_OK(imucal_placement_report_sensor(pl, 0, &sp));
    CHECK(sp.status == IMUCAL_SENSOR_INVALID_READING);
    EXPECT_OK(imucal_placement_report_list(pl, IMUCAL_PLACEMENT_INVALID, 0, &str));
    CHECK(strcmp(str, "a") == 0);
    EXPECT_NULL_ARG(imucal_placement_report_summary(NULL, &su), "imucal_placement_report_summary", "placement");
    EXPECT_NULL_ARG(imucal_placement_report_summary(pl, NULL), "imucal_placement_report_summary", "out");
    su.struct_size = 1;
    EXPECT_ERR(imucal_placement_report_summary(pl, &su), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 1");
    EXPECT_NULL_ARG(imucal_placement_report_sensor(NULL, 0, &sp), "imucal_placement_report_sensor", "placement");
    EXPECT_NULL_ARG(imucal_placement_report_sensor(pl, 0, NULL), "imucal_placement_report_sensor", "out");
    EXPECT_ERR(imucal_placement_report_sensor(pl, 3, &sp), IMUCAL_ERR_OUT_OF_RANGE, "sensor 3");
    sp.struct_size = sizeof sp - 4;
    EXPECT_ERR(imucal_placement_report_sensor(pl, 0, &sp), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size");
    EXPECT_NULL_ARG(imucal_placement_report_joint(NULL, 0, &jp), "imucal_placement_report_joint", "placement");
    EXPECT_NULL_ARG(imucal_placement_report_joint(pl, 0, NULL), "imucal_placement_report_joint", "out");
    EXPECT_ERR(imucal_placement_report_joint(pl, 0, &jp), IMUCAL_ERR_OUT_OF_RANGE, "joint 0");
    jp.struct_size = 0;
    EXPECT_ERR(imucal_placement_report_joint(pl, 0, &jp), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 0");
    EXPECT_NULL_ARG(imucal_placement_report_list(NULL, IMUCAL_PLACEMENT_MISSING, 0, &str), "imucal_placement_report_list", "placement");
    EXPECT_NULL_ARG(imucal_placement_report_list(pl, IMUCAL_PLACEMENT_MISSING, 0, NULL), "imucal_placement_report_list", "name");
    EXPECT_ERR(imucal_placement_report_list(pl, (imucal_placement_list)4, 0, &str), IMUCAL_ERR_OUT_OF_RANGE, "list 4");
    EXPECT_ERR(imucal_placement_report_list(pl, IMUCAL_PLACEMENT_MISSING, 0, &str), IMUCAL_ERR_OUT_OF_RANGE, "entry 0");
  }

  /* -------------------------------------------------------------------- session */
  {
    imucal_session_options o;
    imucal_session_event ev;
    imucal_session_status st;
    imucal_pose_feedback fb;
    imucal_pose_monitor_options mo;
    imucal_session* ses = NULL;
    imucal_session* s2 = NULL;
    int has = 7;
    imucal_session_options_init(NULL);
    imucal_session_options_init(&o);
    EXPECT_NULL_ARG(imucal_session_create(&o, NULL), "imucal_session_create", "out");
    o.method = 4;
    EXPECT_ERR(imucal_session_create(&o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->method 4");
    {
      imucal_session_turn_options t;
      imucal_session_turn_options_init(NULL);
      imucal_session_turn_options_init(&t);
      EXPECT_NULL_ARG(imucal_session_create_with_turns(NULL, &t, NULL), "imucal_session_create_with_turns", "out");
      t.gyro_output_unit = IMUCAL_GYRO_COUNTS;
      EXPECT_ERR(imucal_session_create_with_turns(NULL, &t, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "turns->gyro_output_unit 2");
      imucal_session_turn_options_init(&t);
      t.gyro_units_per_dps = -1;
      EXPECT_ERR(imucal_session_create_with_turns(NULL, &t, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "turns->gyro_units_per_dps");
      imucal_session_turn_options_init(&t);
      t.struct_size = 4;
      EXPECT_ERR(imucal_session_create_with_turns(NULL, &t, &s2), IMUCAL_ERR_STRUCT_SIZE, "turns->struct_size");
      imucal_session_options_init(&o);
    }
    imucal_session_options_init(&o);
    o.still_time_s = nan;
    EXPECT_ERR(imucal_session_create(&o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "still_time_s");
    imucal_session_options_init(&o);
    o.gravity = 0;
    EXPECT_ERR(imucal_session_create(&o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->gravity");
    imucal_session_options_init(&o);
    o.struct_size = sizeof o - 8;
    EXPECT_ERR(imucal_session_create(&o, &s2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size");
    imucal_session_options_init(&o);
    imucal_pose_monitor_options_init(&mo);
    mo.struct_size = 0;
    o.monitor = &mo;
    EXPECT_ERR(imucal_session_create(&o, &s2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 0");
    CHECK(s2 == NULL);
    EXPECT_OK(imucal_session_create(NULL, &ses));
    imucal_session_destroy(NULL);
    EXPECT_NULL_ARG(imucal_session_push(NULL, 0, v3, NULL, NULL), "imucal_session_push", "session");
    EXPECT_NULL_ARG(imucal_session_push(ses, 0, NULL, NULL, NULL), "imucal_session_push", "accel");
    {
      const double nv[3] = {0, nan, 1};
      EXPECT_ERR(imucal_session_push(ses, 0, nv, NULL, NULL), IMUCAL_ERR_INVALID_ARGUMENT, "non-finite");
    }
    ev.struct_size = sizeof ev;
    EXPECT_NULL_ARG(imucal_session_poll(NULL, &ev, &has), "imucal_session_poll", "session");
    EXPECT_NULL_ARG(imucal_session_poll(ses, NULL, &has), "imucal_session_poll", "event");
    EXPECT_NULL_ARG(imucal_session_poll(ses, &ev, NULL), "imucal_session_poll", "has_event");
    ev.struct_size = sizeof ev - 200;
    EXPECT_ERR(imucal_session_poll(ses, &ev, &has), IMUCAL_ERR_STRUCT_SIZE, "event->struct_size");
    CHECK(has == 7);
    EXPECT_NULL_ARG(imucal_session_capture_now(NULL), "imucal_session_capture_now", "session");
    EXPECT_ERR(imucal_session_capture_now(ses), IMUCAL_ERR_DEGENERATE, "imucal_session_capture_now");
    EXPECT_NULL_ARG(imucal_session_redo(NULL, 0), "imucal_session_redo", "session");
    EXPECT_ERR(imucal_session_redo(ses, 9), IMUCAL_ERR_OUT_OF_RANGE, "imucal_session_redo");
    st.struct_size = sizeof st;
    EXPECT_NULL_ARG(imucal_session_get_status(NULL, &st), "imucal_session_get_status", "session");
    EXPECT_NULL_ARG(imucal_session_get_status(ses, NULL), "imucal_session_get_status", "out");
    st.struct_size = 3;
    EXPECT_ERR(imucal_session_get_status(ses, &st), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 3");
    fb.struct_size = sizeof fb;
    EXPECT_NULL_ARG(imucal_session_feedback(NULL, &fb), "imucal_session_feedback", "session");
    EXPECT_NULL_ARG(imucal_session_feedback(ses, NULL), "imucal_session_feedback", "feedback");
    EXPECT_NULL_ARG(imucal_session_calibration(NULL, &tmp), "imucal_session_calibration", "session");
    EXPECT_NULL_ARG(imucal_session_calibration(ses, NULL), "imucal_session_calibration", "out");
    EXPECT_ERR(imucal_session_calibration(ses, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "not done");
    EXPECT_NULL_ARG(imucal_session_gyro_calibration(NULL, &tmp, NULL), "imucal_session_gyro_calibration", "session");
    EXPECT_NULL_ARG(imucal_session_gyro_calibration(ses, NULL, NULL), "imucal_session_gyro_calibration", "out");
    EXPECT_ERR(imucal_session_gyro_calibration(ses, &tmp, NULL), IMUCAL_ERR_OUT_OF_RANGE,
               "not a done Ferraris session");
    EXPECT_NULL_ARG(imucal_session_cancel(NULL), "imucal_session_cancel", "session");
    EXPECT_OK(imucal_session_cancel(ses));
    EXPECT_ERR(imucal_session_redo(ses, 0), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_session_redo");
    imucal_session_destroy(ses);
  }

  /* ------------------------------------------------------------- stream applier */
  {
    imucal_stream_applier_options o, got;
    BIG(imucal_stream_applier_options)
    big;
    imucal_stream_applier* sa = NULL;
    imucal_stream_applier* s2 = NULL;
    imucal_simd_level lvl = IMUCAL_SIMD_AUTOMATIC;
    uint64_t cnt = 0;
    double rec[2][4] = {{1, 2, 3, 4}, {5, 6, 7, 8}};
    float recf[2][4] = {{1, 2, 3, 4}, {5, 6, 7, 8}};
    CHECK(strcmp(imucal_simd_level_name((imucal_simd_level)-3), "?") == 0);
    CHECK(imucal_simd_level_supported((imucal_simd_level)9) == 0);
    CHECK(imucal_simd_level_supported(imucal_simd_level_best()) == 1);
    imucal_stream_applier_options_init(NULL);
    imucal_stream_applier_options_init(&o);
    EXPECT_NULL_ARG(imucal_stream_applier_create(2, &o, NULL), "imucal_stream_applier_create", "out");
    EXPECT_ERR(imucal_stream_applier_create(0, &o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "sensor_count is 0");
    o.replacement = nan;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->replacement is not finite");
    imucal_stream_applier_options_init(&o);
    o.non_finite = 2;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->non_finite 2");
    imucal_stream_applier_options_init(&o);
    o.simd = -1;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->simd -1");
    o.simd = 4;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_INVALID_ARGUMENT, "options->simd 4");
    imucal_stream_applier_options_init(&o);
    o.struct_size = sizeof o - 8;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size");
    o.struct_size = 0;
    EXPECT_ERR(imucal_stream_applier_create(2, &o, &s2), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 0");
    memset(&big, 0, sizeof big);
    imucal_stream_applier_options_init(&big.s);
    big.s.struct_size = sizeof big;
    big.tail[5] = 1;
    EXPECT_ERR(imucal_stream_applier_create(2, &big.s, &s2), IMUCAL_ERR_STRUCT_SIZE, "is not zero");
    CHECK(s2 == NULL);
    big.tail[5] = 0;
    big.s.replacement = 3.0;
    EXPECT_OK(imucal_stream_applier_create(2, &big.s, &sa)); /* a newer caller's zero tail is accepted */
    imucal_stream_applier_destroy(NULL);

    EXPECT_NULL_ARG(imucal_stream_applier_sensor_count(NULL, &sz), "imucal_stream_applier_sensor_count", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_sensor_count(sa, NULL), "imucal_stream_applier_sensor_count", "count");
    EXPECT_NULL_ARG(imucal_stream_applier_simd_level(NULL, &lvl), "imucal_stream_applier_simd_level", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_simd_level(sa, NULL), "imucal_stream_applier_simd_level", "level");
    got.struct_size = sizeof got;
    EXPECT_NULL_ARG(imucal_stream_applier_get_options(NULL, &got), "imucal_stream_applier_get_options", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_get_options(sa, NULL), "imucal_stream_applier_get_options", "out");
    got.struct_size = 4;
    EXPECT_ERR(imucal_stream_applier_get_options(sa, &got), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 4");
    memset(&big, 0xAB, sizeof big);
    big.s.struct_size = sizeof big;
    EXPECT_OK(imucal_stream_applier_get_options(sa, &big.s));
    CHECK(big.s.replacement == 3.0 && big.s.struct_size == sizeof big && big.tail[0] == 0 && big.tail[23] == 0);

    EXPECT_NULL_ARG(imucal_stream_applier_set_calibration(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, cal), "imucal_stream_applier_set_calibration", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_set_calibration(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL), "imucal_stream_applier_set_calibration", "cal");
    EXPECT_ERR(imucal_stream_applier_set_calibration(sa, 2, IMUCAL_TRIAD_ACCELEROMETER, cal), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 2");
    EXPECT_ERR(imucal_stream_applier_set_calibration(sa, 0, (imucal_triad)3, cal), IMUCAL_ERR_OUT_OF_RANGE, "triad 3");
    EXPECT_ERR(imucal_stream_applier_set_calibration(sa, 0, (imucal_triad)-1, cal), IMUCAL_ERR_OUT_OF_RANGE, "triad -1");
    EXPECT_OK(imucal_stream_applier_set_calibration(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, cal));
    EXPECT_NULL_ARG(imucal_stream_applier_clear_calibration(NULL, 0, IMUCAL_TRIAD_GYROSCOPE), "imucal_stream_applier_clear_calibration", "applier");
    EXPECT_ERR(imucal_stream_applier_clear_calibration(sa, 5, IMUCAL_TRIAD_GYROSCOPE), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 5");
    EXPECT_ERR(imucal_stream_applier_clear_calibration(sa, 0, (imucal_triad)9), IMUCAL_ERR_OUT_OF_RANGE, "triad 9");
    EXPECT_NULL_ARG(imucal_stream_applier_get_calibration(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, &tmp), "imucal_stream_applier_get_calibration", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_get_calibration(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL), "imucal_stream_applier_get_calibration", "out");
    EXPECT_ERR(imucal_stream_applier_get_calibration(sa, 1, IMUCAL_TRIAD_ACCELEROMETER, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "sensor 1 has no accelerometer calibration");
    EXPECT_ERR(imucal_stream_applier_get_calibration(sa, 0, (imucal_triad)4, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "triad 4");
    CHECK(tmp == NULL);

    /* one sample */
    EXPECT_NULL_ARG(imucal_stream_applier_apply_f64(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, v3, out3), "imucal_stream_applier_apply_f64", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, out3), "imucal_stream_applier_apply_f64", "in");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, v3, NULL), "imucal_stream_applier_apply_f64", "out");
    EXPECT_ERR(imucal_stream_applier_apply_f64(sa, 0, (imucal_triad)3, v3, out3), IMUCAL_ERR_OUT_OF_RANGE, "triad 3");
    EXPECT_ERR(imucal_stream_applier_apply_f64(sa, 2, IMUCAL_TRIAD_ACCELEROMETER, v3, out3), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 2");
    EXPECT_ERR(imucal_stream_applier_apply_f64(sa, 0, IMUCAL_TRIAD_GYROSCOPE, v3, out3), IMUCAL_ERR_OUT_OF_RANGE, "no gyroscope calibration");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_f32(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf), "imucal_stream_applier_apply_f32", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, xyzf), "imucal_stream_applier_apply_f32", "in");
    EXPECT_ERR(imucal_stream_applier_apply_f32(sa, 7, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 7");
    /* NaN data: not an error, counted (non_finite_count) */
    {
      double nv[3] = {nan, 0, 0}, o3[3];
      EXPECT_OK(imucal_stream_applier_apply_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, nv, o3));
      CHECK(isnan(o3[0]) && isnan(o3[1]) && isnan(o3[2]));
      EXPECT_OK(imucal_stream_applier_non_finite_count(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &cnt));
      CHECK(cnt == 1);
    }

    /* AoS */
    EXPECT_NULL_ARG(imucal_stream_applier_apply_aos_f64(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 2), "imucal_stream_applier_apply_aos_f64", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_aos_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, xyz, 2), "imucal_stream_applier_apply_aos_f64", "in");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_aos_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, NULL, 2), "imucal_stream_applier_apply_aos_f64", "out");
    EXPECT_ERR(imucal_stream_applier_apply_aos_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 0), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_stream_applier_apply_aos_f64: n is 0");
    EXPECT_ERR(imucal_stream_applier_apply_aos_f64(sa, 3, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 2), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 3");
    EXPECT_ERR(imucal_stream_applier_apply_aos_f64(sa, 0, (imucal_triad)3, xyz, xyz, 2), IMUCAL_ERR_OUT_OF_RANGE, "triad 3");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_aos_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyzf, NULL, 2), "imucal_stream_applier_apply_aos_f32", "out");
    EXPECT_ERR(imucal_stream_applier_apply_aos_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, 0), IMUCAL_ERR_INVALID_ARGUMENT, "imucal_stream_applier_apply_aos_f32: n is 0");
    EXPECT_ERR(imucal_stream_applier_apply_aos_f32(sa, 1, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, 2), IMUCAL_ERR_OUT_OF_RANGE, "sensor 1 has no accelerometer");

    /* SoA */
    EXPECT_NULL_ARG(imucal_stream_applier_apply_soa_f64(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, xyz, xyz, xyz, xyz, 2), "imucal_stream_applier_apply_soa_f64", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_soa_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, NULL, xyz, xyz, xyz, xyz, 2), "imucal_stream_applier_apply_soa_f64", "y");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_soa_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, xyz, xyz, xyz, NULL, 2), "imucal_stream_applier_apply_soa_f64", "out_z");
    EXPECT_ERR(imucal_stream_applier_apply_soa_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, xyz, xyz, xyz, xyz, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_stream_applier_apply_soa_f64(sa, 9, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, xyz, xyz, xyz, xyz, 2), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 9");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_soa_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, xyzf, xyzf, xyzf, xyzf, xyzf, 2), "imucal_stream_applier_apply_soa_f32", "x");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_soa_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, xyzf, NULL, xyzf, xyzf, 2), "imucal_stream_applier_apply_soa_f32", "out_x");
    EXPECT_ERR(imucal_stream_applier_apply_soa_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, xyzf, xyzf, xyzf, xyzf, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");

    /* strided */
    EXPECT_NULL_ARG(imucal_stream_applier_apply_strided_f64(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 32, &rec[0][0], 32, 2), "imucal_stream_applier_apply_strided_f64", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_strided_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, 32, &rec[0][0], 32, 2), "imucal_stream_applier_apply_strided_f64", "in");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_strided_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 32, NULL, 32, 2), "imucal_stream_applier_apply_strided_f64", "out");
    EXPECT_ERR(imucal_stream_applier_apply_strided_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 32, &rec[0][0], 32, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_stream_applier_apply_strided_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 16, &rec[0][0], 32, 2), IMUCAL_ERR_INVALID_ARGUMENT, "stride 16 bytes");
    EXPECT_ERR(imucal_stream_applier_apply_strided_f64(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 32, &rec[0][0], 30, 2), IMUCAL_ERR_INVALID_ARGUMENT, "stride 30 bytes");
    CHECK(rec[0][0] == 1 && rec[1][3] == 8); /* untouched by the failures */
    EXPECT_ERR(imucal_stream_applier_apply_strided_f64(sa, 4, IMUCAL_TRIAD_ACCELEROMETER, &rec[0][0], 32, &rec[0][0], 32, 2), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 4");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_strided_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL, 16, &recf[0][0], 16, 2), "imucal_stream_applier_apply_strided_f32", "in");
    EXPECT_ERR(imucal_stream_applier_apply_strided_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &recf[0][0], 16, &recf[0][0], 16, 0), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_stream_applier_apply_strided_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &recf[0][0], 8, &recf[0][0], 16, 2), IMUCAL_ERR_INVALID_ARGUMENT, "stride 8 bytes");
    EXPECT_OK(imucal_stream_applier_apply_strided_f32(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, &recf[0][0], 16, &recf[0][0], 16, 2));
    CHECK(recf[0][3] == 4 && recf[1][3] == 8);

    /* frames: sensor 1 has no accelerometer calibration yet */
    EXPECT_NULL_ARG(imucal_stream_applier_apply_frames_f64(NULL, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 1), "imucal_stream_applier_apply_frames_f64", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_frames_f64(sa, IMUCAL_TRIAD_ACCELEROMETER, NULL, xyz, 1), "imucal_stream_applier_apply_frames_f64", "in");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_frames_f64(sa, IMUCAL_TRIAD_ACCELEROMETER, xyz, NULL, 1), "imucal_stream_applier_apply_frames_f64", "out");
    EXPECT_ERR(imucal_stream_applier_apply_frames_f64(sa, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 0), IMUCAL_ERR_INVALID_ARGUMENT, "frames is 0");
    EXPECT_ERR(imucal_stream_applier_apply_frames_f64(sa, (imucal_triad)5, xyz, xyz, 1), IMUCAL_ERR_OUT_OF_RANGE, "triad 5");
    EXPECT_ERR(imucal_stream_applier_apply_frames_f64(sa, IMUCAL_TRIAD_ACCELEROMETER, xyz, xyz, 1), IMUCAL_ERR_OUT_OF_RANGE, "sensor 1 has no accelerometer calibration");
    EXPECT_NULL_ARG(imucal_stream_applier_apply_frames_f32(sa, IMUCAL_TRIAD_ACCELEROMETER, NULL, xyzf, 1), "imucal_stream_applier_apply_frames_f32", "in");
    EXPECT_ERR(imucal_stream_applier_apply_frames_f32(sa, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, 0), IMUCAL_ERR_INVALID_ARGUMENT, "frames is 0");
    EXPECT_ERR(imucal_stream_applier_apply_frames_f32(sa, IMUCAL_TRIAD_ACCELEROMETER, xyzf, xyzf, 1), IMUCAL_ERR_OUT_OF_RANGE, "sensor 1 has no accelerometer calibration");

    /* counts */
    EXPECT_NULL_ARG(imucal_stream_applier_non_finite_count(NULL, 0, IMUCAL_TRIAD_ACCELEROMETER, &cnt), "imucal_stream_applier_non_finite_count", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_non_finite_count(sa, 0, IMUCAL_TRIAD_ACCELEROMETER, NULL), "imucal_stream_applier_non_finite_count", "count");
    EXPECT_ERR(imucal_stream_applier_non_finite_count(sa, 2, IMUCAL_TRIAD_ACCELEROMETER, &cnt), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 2");
    EXPECT_ERR(imucal_stream_applier_non_finite_count(sa, 0, (imucal_triad)3, &cnt), IMUCAL_ERR_OUT_OF_RANGE, "triad 3");
    EXPECT_NULL_ARG(imucal_stream_applier_non_finite_count_sensor(NULL, 0, &cnt), "imucal_stream_applier_non_finite_count_sensor", "applier");
    EXPECT_NULL_ARG(imucal_stream_applier_non_finite_count_sensor(sa, 0, NULL), "imucal_stream_applier_non_finite_count_sensor", "count");
    EXPECT_ERR(imucal_stream_applier_non_finite_count_sensor(sa, 2, &cnt), IMUCAL_ERR_OUT_OF_RANGE, "sensor index 2");
    EXPECT_NULL_ARG(imucal_stream_applier_reset_non_finite_counts(NULL), "imucal_stream_applier_reset_non_finite_counts", "applier");
    EXPECT_OK(imucal_stream_applier_reset_non_finite_counts(sa));
    EXPECT_OK(imucal_stream_applier_non_finite_count_sensor(sa, 0, &cnt));
    CHECK(cnt == 0);
    imucal_stream_applier_destroy(sa);
  }

  /* ---- Allan deviation and noise model (issue 15) ---- */
  {
    double nbs[9] = {892, 809, 823, 798, 671, 644, 883, 903, 677}, taus[16], adevs[16], rels[16];
    double *ng = (double*)malloc(sizeof(double) * 3 * 1000), *na = (double*)malloc(sizeof(double) * 3 * 1000);
    uint64_t terms[16];
    size_t cnt_pts = 0, len = 0, ii;
    char yaml[2048];
    imucal_noise_axis ax;
    BIG(imucal_noise_axis)
    bigax;
    imucal_kalibr_options ko;
    BIG(imucal_kalibr_options)
    bigko;
    unsigned int lcg = 1u;
    for (ii = 0; ii < 3000; ++ii) {
      lcg = lcg * 1103515245u + 12345u;
      ng[ii] = (double)(lcg >> 8) / 16777216.0 - 0.5;
      lcg = lcg * 1103515245u + 12345u;
      na[ii] = (double)(lcg >> 8) / 16777216.0 - 0.5;
    }
    EXPECT_NULL_ARG(imucal_allan_point_count(9, IMUCAL_ALLAN_ALL, 1, NULL), "imucal_allan_point_count", "count");
    EXPECT_ERR(imucal_allan_point_count(2, IMUCAL_ALLAN_OCTAVE, 1, &cnt_pts), IMUCAL_ERR_INVALID_ARGUMENT, "needs at least 3");
    EXPECT_ERR(imucal_allan_point_count(9, (imucal_allan_taus)7, 1, &cnt_pts), IMUCAL_ERR_OUT_OF_RANGE, "taus 7");
    EXPECT_OK(imucal_allan_point_count(9, IMUCAL_ALLAN_ALL, 0, &cnt_pts));
    CHECK(cnt_pts == 4);
    EXPECT_NULL_ARG(imucal_allan_deviation(NULL, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts), "imucal_allan_deviation", "data");
    EXPECT_NULL_ARG(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, NULL, adevs, rels, terms, 16, &cnt_pts), "imucal_allan_deviation", "tau_s");
    EXPECT_NULL_ARG(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, NULL, rels, terms, 16, &cnt_pts), "imucal_allan_deviation", "adev");
    EXPECT_NULL_ARG(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, NULL), "imucal_allan_deviation", "count");
    EXPECT_ERR(imucal_allan_deviation(nbs, 1, 0, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_allan_deviation(nbs, 0, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts), IMUCAL_ERR_INVALID_ARGUMENT, "stride is 0");
    EXPECT_ERR(imucal_allan_deviation(nbs, 1, 9, nan, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts), IMUCAL_ERR_INVALID_ARGUMENT, "sample spacing");
    EXPECT_ERR(imucal_allan_deviation(nbs, 1, 9, 1.0, (imucal_allan_taus)-1, 0, taus, adevs, rels, terms, 16, &cnt_pts), IMUCAL_ERR_OUT_OF_RANGE, "taus -1");
    EXPECT_ERR(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 2, &cnt_pts), IMUCAL_ERR_OUT_OF_RANGE, "capacity 2");
    nbs[4] = nan;
    EXPECT_ERR(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts), IMUCAL_ERR_INVALID_ARGUMENT, "sample 4");
    nbs[4] = 671;
    EXPECT_OK(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 0, taus, adevs, rels, terms, 16, &cnt_pts));
    CHECK(cnt_pts == 4 && fabs(adevs[0] - 91.22945) < 5e-5 && fabs(adevs[1] - 115.8082) < 5e-4 && terms[1] == 3);
    EXPECT_OK(imucal_allan_deviation(nbs, 1, 9, 1.0, IMUCAL_ALLAN_ALL, 1, taus, adevs, NULL, NULL, 16, &cnt_pts));
    CHECK(cnt_pts == 4 && fabs(adevs[1] - 85.95287) < 5e-5 && taus[1] == 2.0);

    ax.struct_size = sizeof ax;
    EXPECT_NULL_ARG(imucal_noise_estimate(NULL, 3, 1000, 0.01, &ax), "imucal_noise_estimate", "data");
    EXPECT_NULL_ARG(imucal_noise_estimate(ng, 3, 1000, 0.01, NULL), "imucal_noise_estimate", "out");
    ax.struct_size = 8;
    EXPECT_ERR(imucal_noise_estimate(ng, 3, 1000, 0.01, &ax), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 8");
    ax.struct_size = sizeof ax;
    EXPECT_ERR(imucal_noise_estimate(ng, 0, 1000, 0.01, &ax), IMUCAL_ERR_INVALID_ARGUMENT, "stride is 0");
    EXPECT_ERR(imucal_noise_estimate(ng, 3, 0, 0.01, &ax), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    EXPECT_ERR(imucal_noise_estimate(ng, 3, 100, 0.01, &ax), IMUCAL_ERR_DEGENERATE, "at least 2.56 s");
    EXPECT_OK(imucal_noise_estimate(ng, 3, 1000, 0.01, &ax));
    /* uniform white noise of variance 1/12 per sample: N = sqrt(tau0 / 12) */
    CHECK(ax.white_noise.status == IMUCAL_NOISE_OK && fabs(ax.white_noise.value / sqrt(0.01 / 12.0) - 1) < 0.1);
    CHECK(ax.rate_random_walk.status == IMUCAL_NOISE_NOT_REACHED && ax.rate_random_walk.value == 0 &&
          ax.rate_random_walk.needed_duration_s == 20.0);
    memset(&bigax, 0x5a, sizeof bigax);
    bigax.s.struct_size = sizeof bigax;
    EXPECT_OK(imucal_noise_estimate(ng, 3, 1000, 0.01, &bigax.s));
    CHECK(bigax.tail[0] == 0 && bigax.tail[23] == 0);

    imucal_kalibr_options_init(NULL);
    imucal_kalibr_options_init(&ko);
    CHECK(ko.struct_size == sizeof ko && ko.gyro_unit == IMUCAL_GYRO_RAD_PER_S);
    EXPECT_NULL_ARG(imucal_kalibr_imu_yaml(NULL, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), "imucal_kalibr_imu_yaml", "gyro");
    EXPECT_NULL_ARG(imucal_kalibr_imu_yaml(ng, NULL, 1000, 0.01, &ko, yaml, sizeof yaml, &len), "imucal_kalibr_imu_yaml", "accel");
    EXPECT_NULL_ARG(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, NULL), "imucal_kalibr_imu_yaml", "length");
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, NULL, 10, &len), IMUCAL_ERR_NULL_POINTER, "out is NULL");
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 0, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_INVALID_ARGUMENT, "n is 0");
    /* white noise only: the random walk is not reached and is refused, never 0 */
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_DEGENERATE, "rate random walk not reached");
    ko.random_walk_upper_bound = 1;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, NULL, 0, &len), IMUCAL_ERR_OUT_OF_RANGE, "too small");
    CHECK(len > 100);
    EXPECT_OK(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len));
    CHECK(strstr(yaml, "gyroscope_random_walk: ") != NULL && strstr(yaml, "UPPER BOUND") != NULL && strlen(yaml) == len);
    ko.gyro_unit = IMUCAL_GYRO_COUNTS;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_INVALID_ARGUMENT, "counts per rad/s");
    ko.gyro_unit = (imucal_gyro_unit)9;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_OUT_OF_RANGE, "gyro_unit 9");
    ko.gyro_unit = IMUCAL_GYRO_DEG_PER_S;
    ko.accel_unit = (imucal_accel_unit)9;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_OUT_OF_RANGE, "accel_unit 9");
    ko.accel_unit = IMUCAL_ACCEL_G;
    ko.struct_size = 4;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &ko, yaml, sizeof yaml, &len), IMUCAL_ERR_STRUCT_SIZE, "options->struct_size is 4");
    memset(&bigko, 0, sizeof bigko);
    imucal_kalibr_options_init(&bigko.s);
    bigko.s.struct_size = sizeof bigko;
    bigko.s.random_walk_upper_bound = 1;
    EXPECT_OK(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &bigko.s, yaml, sizeof yaml, &len));
    bigko.tail[3] = 1;
    EXPECT_ERR(imucal_kalibr_imu_yaml(ng, na, 1000, 0.01, &bigko.s, yaml, sizeof yaml, &len), IMUCAL_ERR_STRUCT_SIZE, "not zero");
    free(ng);
    free(na);
  }

  /* ------------------------------------------- gyroscope multi-position (gyro_c.cpp) */
  {
    imucal_gyro_multi_position_options go;
    imucal_multi_position_options ao;
    imucal_gyro_multi_position_info gi;
    imucal_gyro_transition tr;
    imucal_imu_multi_position* imu = NULL;
    imucal_recording_view iv;
    size_t in = 0;
    double *it = NULL, *ia = NULL, *ig = NULL;
    BIG(imucal_gyro_multi_position_options)
    bigo;
    sim_imu_recording(&in, &it, &ia, &ig);
    imucal_recording_view_init(&iv);
    iv.count = in;
    iv.t_s = it;
    iv.accel = ia;
    iv.gyro = ig;
    imucal_gyro_multi_position_options_init(NULL);
    imucal_gyro_multi_position_options_init(&go);
    imucal_multi_position_options_init(&ao);
    EXPECT_NULL_ARG(imucal_imu_multi_position_run(NULL, NULL, NULL, NULL, &imu), "imucal_imu_multi_position_run", "recording");
    EXPECT_NULL_ARG(imucal_imu_multi_position_run(&iv, NULL, NULL, NULL, NULL), "imucal_imu_multi_position_run", "out");
    EXPECT_ERR(imucal_imu_multi_position_run(&view, NULL, NULL, NULL, &imu), IMUCAL_ERR_INVALID_ARGUMENT, "recording->gyro is NULL");
    go.bias_source = 3;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, &go, NULL, &imu), IMUCAL_ERR_INVALID_ARGUMENT, "gyro->bias_source 3");
    imucal_gyro_multi_position_options_init(&go);
    go.bias_refinement = -1;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, &go, NULL, &imu), IMUCAL_ERR_INVALID_ARGUMENT, "gyro->bias_refinement -1");
    imucal_gyro_multi_position_options_init(&go);
    go.output_per_rad_s = nan;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, &go, NULL, &imu), IMUCAL_ERR_INVALID_ARGUMENT, "output_per_rad_s");
    imucal_gyro_multi_position_options_init(&go);
    go.struct_size = 3;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, &go, NULL, &imu), IMUCAL_ERR_STRUCT_SIZE, "gyro->struct_size is 3");
    ao.weighting = 2;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, &ao, NULL, NULL, &imu), IMUCAL_ERR_INVALID_ARGUMENT, "accel->weighting 2");
    imucal_multi_position_options_init(&ao);
    memset(&bigo, 0, sizeof bigo);
    imucal_gyro_multi_position_options_init(&bigo.s);
    bigo.s.struct_size = sizeof bigo;
    bigo.tail[5] = 1;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, &bigo.s, NULL, &imu), IMUCAL_ERR_STRUCT_SIZE, "unknown tail is not zero");
    bigo.tail[5] = 0;
    EXPECT_OK(imucal_imu_multi_position_run(&iv, &ao, &bigo.s, NULL, &imu));
    CHECK(imu != NULL);
    imucal_imu_multi_position_destroy(NULL);
    EXPECT_NULL_ARG(imucal_imu_multi_position_calibration(NULL, IMUCAL_TRIAD_GYROSCOPE, &tmp), "imucal_imu_multi_position_calibration", "result");
    EXPECT_NULL_ARG(imucal_imu_multi_position_calibration(imu, IMUCAL_TRIAD_GYROSCOPE, NULL), "imucal_imu_multi_position_calibration", "out");
    EXPECT_ERR(imucal_imu_multi_position_calibration(imu, IMUCAL_TRIAD_MAGNETOMETER, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "triad 2");
    EXPECT_ERR(imucal_imu_multi_position_calibration(imu, (imucal_triad)7, &tmp), IMUCAL_ERR_OUT_OF_RANGE, "triad 7");
    EXPECT_OK(imucal_imu_multi_position_calibration(imu, IMUCAL_TRIAD_GYROSCOPE, &tmp));
    EXPECT_OK(imucal_calibration_get(tmp, T9, k3));
    CHECK_NEAR(T9[0], 1.0, 0.01); /* ideal gyro in rad/s */
    CHECK_NEAR(T9[4], 1.0, 0.01);
    CHECK_NEAR(T9[8], 1.0, 0.01);
    imucal_calibration_destroy(tmp);
    tmp = NULL;
    EXPECT_OK(imucal_imu_multi_position_calibration(imu, IMUCAL_TRIAD_ACCELEROMETER, &tmp));
    imucal_calibration_destroy(tmp);
    tmp = NULL;
    gi.struct_size = sizeof gi;
    EXPECT_NULL_ARG(imucal_imu_multi_position_gyro_info(NULL, &gi), "imucal_imu_multi_position_gyro_info", "result");
    EXPECT_NULL_ARG(imucal_imu_multi_position_gyro_info(imu, NULL), "imucal_imu_multi_position_gyro_info", "out");
    gi.struct_size = 16;
    EXPECT_ERR(imucal_imu_multi_position_gyro_info(imu, &gi), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 16");
    gi.struct_size = sizeof gi;
    EXPECT_OK(imucal_imu_multi_position_gyro_info(imu, &gi));
    CHECK(gi.transition_count == 12);
    CHECK(gi.transitions_used == 12);
    CHECK(gi.still_intervals == 13);
    CHECK(gi.rms_residual_deg < gi.initial_rms_residual_deg);
    CHECK(gi.bias_source != NULL && strlen(gi.bias_source) > 0);
    tr.struct_size = sizeof tr;
    EXPECT_NULL_ARG(imucal_imu_multi_position_transition(NULL, 0, &tr), "imucal_imu_multi_position_transition", "result");
    EXPECT_NULL_ARG(imucal_imu_multi_position_transition(imu, 0, NULL), "imucal_imu_multi_position_transition", "out");
    EXPECT_ERR(imucal_imu_multi_position_transition(imu, 12, &tr), IMUCAL_ERR_OUT_OF_RANGE, "transition 12");
    tr.struct_size = 8;
    EXPECT_ERR(imucal_imu_multi_position_transition(imu, 0, &tr), IMUCAL_ERR_STRUCT_SIZE, "out->struct_size is 8");
    tr.struct_size = sizeof tr;
    EXPECT_OK(imucal_imu_multi_position_transition(imu, 1, &tr));
    CHECK(tr.used == 1 && tr.from_interval == 1 && tr.note != NULL);
    CHECK(tr.rotation_deg > 50.0 && tr.rotation_deg < 100.0);
    EXPECT_NULL_ARG(imucal_imu_multi_position_warning_count(NULL, &sz), "imucal_imu_multi_position_warning_count", "result");
    EXPECT_NULL_ARG(imucal_imu_multi_position_warning_count(imu, NULL), "imucal_imu_multi_position_warning_count", "count");
    EXPECT_OK(imucal_imu_multi_position_warning_count(imu, &sz));
    EXPECT_NULL_ARG(imucal_imu_multi_position_warning(NULL, 0, &str), "imucal_imu_multi_position_warning", "result");
    EXPECT_NULL_ARG(imucal_imu_multi_position_warning(imu, 0, NULL), "imucal_imu_multi_position_warning", "text");
    EXPECT_ERR(imucal_imu_multi_position_warning(imu, sz, &str), IMUCAL_ERR_OUT_OF_RANGE, "warning");
    imucal_imu_multi_position_destroy(imu);
    /* too few poses for the gyro: 5 still intervals */
    iv.count = 5 * 200 + 4 * 200;
    EXPECT_ERR(imucal_imu_multi_position_run(&iv, NULL, NULL, NULL, &imu), IMUCAL_ERR_DEGENERATE, "imucal_imu_multi_position_run");
    free(it);
    free(ia);
    free(ig);
  }

  imucal_calibration_destroy(cal);
  imucal_still_detection_destroy(det);
  imucal_six_position_destroy(six);
  imucal_multi_position_destroy(mp);
  imucal_ellipsoid_destroy(ell);
  imucal_pose_monitor_destroy(mon);
  imucal_placement_destroy(pl);
  sim_free_recording(&rec);
  return finish();
}
