/* The C API of the calibration methods, the pose monitor and the placement check, from C99,
 * on data simulated in C (capi_test_util.h). Usage: imucal_capi_methods_test TMP_DIR.
 * Prints "N passed, M failed". */
#include "capi_test_util.h"

static const char* tmp_dir = ".";

static void test_still_and_six_position(void) {
  sim_sensor s;
  sim_recording rec;
  size_t tb[6], te[6], k;
  imucal_recording_view view;
  imucal_still_detection* det = NULL;
  imucal_still_summary sum;
  imucal_six_position* six = NULL;
  imucal_six_position_info info;
  imucal_calibration* cal = NULL;
  double Sinv[9], S[9], b[3], means[18];

  sim_default_sensor(&s);
  mat_inverse(s.F, Sinv);
  sim_make_recording(&s, kSixUps, 6, 6.0, 2.0, 100.0, &rec, tb, te);
  imucal_recording_view_init(&view);
  view.count = rec.n;
  view.t_s = rec.t;
  view.accel = rec.accel;

  /* still detection: six intervals, each inside its true pose, at most a window in */
  CHECK(imucal_still_detect(&view, NULL, &det) == IMUCAL_OK);
  sum.struct_size = sizeof sum;
  CHECK(imucal_still_detection_summary(det, &sum) == IMUCAL_OK);
  CHECK(sum.interval_count == 6);
  CHECK_NEAR(sum.sample_rate_hz, 100.0, 1e-9);
  CHECK(sum.window_samples == 50);
  CHECK(sum.threshold_source != NULL && strstr(sum.threshold_source, "noise floor") != NULL);
  for (k = 0; k < 6 && k < sum.interval_count; ++k) {
    imucal_still_interval iv;
    double expect[3];
    iv.struct_size = sizeof iv;
    CHECK(imucal_still_detection_interval(det, k, &iv) == IMUCAL_OK);
    CHECK(iv.begin >= tb[k] && iv.begin <= tb[k] + 50);
    CHECK(iv.end <= te[k] && iv.end + 50 >= te[k]);
    sim_reading(&s, kSixUps[k], 0, expect);
    CHECK_NEAR(iv.accel_mean[0], expect[0], 1e-3);
    CHECK_NEAR(iv.accel_mean[2], expect[2], 1e-3);
    CHECK_NEAR(iv.accel_std[1], s.sigma, 0.3 * s.sigma);
    CHECK(iv.has_gyro == 0);
  }
  {
    imucal_still_interval iv;
    iv.struct_size = sizeof iv;
    CHECK(imucal_still_detection_interval(det, 6, &iv) == IMUCAL_ERR_OUT_OF_RANGE);
    CHECK(strstr(imucal_last_error_message(), "interval 6") != NULL);
    CHECK(imucal_still_detection_rejected(det, 0, NULL, NULL, NULL) == IMUCAL_ERR_OUT_OF_RANGE);
  }
  imucal_still_detection_destroy(det);

  /* six-position from exact means: S = F^-1 and b exactly */
  for (k = 0; k < 6; ++k) sim_reading(&s, kSixUps[k], 0, means + 3 * k);
  CHECK(imucal_six_position_calibrate(means, NULL, &six) == IMUCAL_OK);
  CHECK(imucal_six_position_calibration(six, 0, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_get(cal, S, b) == IMUCAL_OK);
  for (k = 0; k < 9; ++k) CHECK_NEAR(S[k], Sinv[k], 1e-12);
  for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], s.b[k], 1e-15);
  imucal_calibration_destroy(cal);
  cal = NULL;
  info.struct_size = sizeof info;
  CHECK(imucal_six_position_get_info(six, &info) == IMUCAL_OK);
  for (k = 0; k < 9; ++k) CHECK_NEAR(info.forward[k], s.F[k], 1e-12);
  CHECK_NEAR(info.rms_after, 0.0, 1e-12);
  CHECK(info.from_recording == 0 && info.has_uncertainty == 0);
  /* the least-squares fit of exact affine data: the same S_f, bias = mean of six = b */
  for (k = 0; k < 9; ++k) CHECK_NEAR(info.ls_forward[k], s.F[k], 1e-12);
  for (k = 0; k < 3; ++k) CHECK_NEAR(info.ls_bias[k], s.b[k], 1e-12);
  CHECK(imucal_six_position_calibration(six, 1, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_get(cal, S, NULL) == IMUCAL_OK);
  CHECK_NEAR(S[4], Sinv[4], 1e-12);
  imucal_calibration_destroy(cal);
  cal = NULL;
  imucal_six_position_destroy(six);
  six = NULL;

  /* a pose taken the wrong way up is named */
  {
    double bad[18];
    memcpy(bad, means, sizeof bad);
    bad[6] = means[9], bad[7] = means[10], bad[8] = means[11]; /* +Y slot holds -Y */
    CHECK(imucal_six_position_calibrate(bad, NULL, &six) == IMUCAL_ERR_DEGENERATE);
    CHECK(strstr(imucal_last_error_message(), "+Y up") != NULL);
    CHECK(six == NULL);
  }

  /* six-position on the recording: poses found in any order, calibration within the noise */
  CHECK(imucal_six_position_run(&view, NULL, NULL, &six) == IMUCAL_OK);
  info.struct_size = sizeof info;
  CHECK(imucal_six_position_get_info(six, &info) == IMUCAL_OK);
  CHECK(info.from_recording == 1 && info.has_uncertainty == 1);
  for (k = 0; k < 6; ++k) {
    CHECK(info.segments[2 * k] >= tb[k] && info.segments[2 * k + 1] <= te[k]);
    CHECK(info.intervals_per_pose[k] == 1);
  }
  CHECK(imucal_six_position_calibration(six, 0, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_get(cal, S, b) == IMUCAL_OK);
  for (k = 0; k < 9; ++k) CHECK_NEAR(S[k], Sinv[k], 1e-3);
  for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], s.b[k], 1e-3);
  /* the propagated uncertainty matches the simulated noise: sigma / sqrt(2 n) per axis */
  CHECK(info.u_bias[0] > 0.5 * s.sigma / sqrt(2.0 * 600) && info.u_bias[0] < 2.0 * s.sigma / sqrt(2.0 * 500));
  {
    size_t nw = 99;
    CHECK(imucal_six_position_warning_count(six, &nw) == IMUCAL_OK);
    CHECK(nw < 99);
    if (nw > 0) {
      const char* w = NULL;
      CHECK(imucal_six_position_warning(six, 0, &w) == IMUCAL_OK && w && strlen(w) > 0);
    }
    CHECK(imucal_six_position_warning(six, nw, (const char**)&nw) == IMUCAL_ERR_OUT_OF_RANGE);
  }
  imucal_calibration_destroy(cal);
  imucal_six_position_destroy(six);

  /* only three poses: the procedure says which are missing */
  view.count = te[2];
  CHECK(imucal_six_position_run(&view, NULL, NULL, &six) == IMUCAL_ERR_DEGENERATE);
  CHECK(strstr(imucal_last_error_message(), "-Y up") != NULL);
  sim_free_recording(&rec);
}

/* S^T S of a calibration: invariant under the output rotation the multi-position fit fixes. */
static void sts(const double S[9], double out[9]) {
  int i, j, k;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      out[3 * i + j] = 0;
      for (k = 0; k < 3; ++k) out[3 * i + j] += S[3 * k + i] * S[3 * k + j];
    }
}

static void test_multi_position(void) {
  sim_sensor s;
  double ups[14][3], means[42], Sinv[9], S[9], b[3], a[9], e[9];
  size_t k;
  imucal_multi_position* mp = NULL;
  imucal_multi_position_info info;
  imucal_calibration* cal = NULL;
  imucal_multi_position_options opt;

  sim_default_sensor(&s);
  mat_inverse(s.F, Sinv);
  for (k = 0; k < 6; ++k) memcpy(ups[k], kSixUps[k], sizeof ups[k]);
  for (k = 0; k < 8; ++k) {
    ups[6 + k][0] = (k & 1) ? 1 : -1;
    ups[6 + k][1] = (k & 2) ? 1 : -1;
    ups[6 + k][2] = (k & 4) ? 1 : -1;
    vec_normalize(ups[6 + k]);
  }
  for (k = 0; k < 14; ++k) sim_reading(&s, ups[k], 0, means + 3 * k);

  CHECK(imucal_multi_position_calibrate(means, NULL, NULL, 14, NULL, &mp) == IMUCAL_OK);
  CHECK(imucal_multi_position_calibration(mp, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_get(cal, S, b) == IMUCAL_OK);
  for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], s.b[k], 1e-9);
  CHECK(S[3] == 0 && S[6] == 0 && S[7] == 0); /* upper triangular */
  sts(S, a);
  sts(Sinv, e);
  for (k = 0; k < 9; ++k) CHECK_NEAR(a[k], e[k], 1e-9);
  info.struct_size = sizeof info;
  CHECK(imucal_multi_position_get_info(mp, &info) == IMUCAL_OK);
  CHECK(info.pose_count == 14 && info.distinct_directions == 14);
  CHECK(info.octants_covered == 8);
  CHECK_NEAR(info.parameters[0], s.b[0], 1e-9);
  CHECK(info.solver_status != NULL && strlen(info.solver_status) > 0);
  CHECK(info.initialisation != NULL && strcmp(info.initialisation, "ellipsoid") == 0);
  CHECK(info.noise_known == 0 && info.still_intervals == 0);
  imucal_calibration_destroy(cal);
  cal = NULL;
  imucal_multi_position_destroy(mp);
  mp = NULL;

  /* uniform weighting with counts gives the same answer on exact data */
  {
    size_t counts[14];
    for (k = 0; k < 14; ++k) counts[k] = 300 + 10 * k;
    imucal_multi_position_options_init(&opt);
    opt.weighting = IMUCAL_MULTI_POSITION_UNIFORM;
    CHECK(imucal_multi_position_calibrate(means, NULL, counts, 14, &opt, &mp) == IMUCAL_OK);
    info.struct_size = sizeof info;
    CHECK(imucal_multi_position_get_info(mp, &info) == IMUCAL_OK);
    CHECK(info.solver_runs == 1);
    CHECK_NEAR(info.parameters[2], s.b[2], 1e-9);
    imucal_multi_position_destroy(mp);
    mp = NULL;
  }
  /* known noise (u_a): the covariance is the per-pose noise, bias sigma about u / sqrt(N/3...) */
  {
    double u[42];
    for (k = 0; k < 42; ++k) u[k] = 1e-4;
    CHECK(imucal_multi_position_calibrate(means, u, NULL, 14, NULL, &mp) == IMUCAL_OK);
    info.struct_size = sizeof info;
    CHECK(imucal_multi_position_get_info(mp, &info) == IMUCAL_OK);
    CHECK(info.noise_known == 1);
    CHECK(info.bias_sigma[0] > 1e-5 && info.bias_sigma[0] < 1e-4);
    CHECK_NEAR(info.covariance[0], info.std_dev[0] * info.std_dev[0], 1e-18);
    imucal_multi_position_destroy(mp);
    mp = NULL;
  }
  /* 8 poses: too few, says how many */
  CHECK(imucal_multi_position_calibrate(means, NULL, NULL, 8, NULL, &mp) == IMUCAL_ERR_DEGENERATE);
  CHECK(strstr(imucal_last_error_message(), "8") != NULL);
  CHECK(mp == NULL);

  /* on a recording of 14 poses */
  {
    sim_recording rec;
    imucal_recording_view view;
    sim_make_recording(&s, (const double(*)[3])ups, 14, 4.0, 2.0, 100.0, &rec, NULL, NULL);
    imucal_recording_view_init(&view);
    view.count = rec.n;
    view.t_s = rec.t;
    view.accel = rec.accel;
    CHECK(imucal_multi_position_run(&view, NULL, NULL, &mp) == IMUCAL_OK);
    info.struct_size = sizeof info;
    CHECK(imucal_multi_position_get_info(mp, &info) == IMUCAL_OK);
    CHECK(info.still_intervals == 14 && info.pose_count == 14 && info.noise_known == 1);
    CHECK(imucal_multi_position_calibration(mp, &cal) == IMUCAL_OK);
    CHECK(imucal_calibration_get(cal, S, b) == IMUCAL_OK);
    for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], s.b[k], 5 * info.bias_sigma[k] + 1e-6);
    CHECK(info.bias_sigma[0] > 1e-5 && info.bias_sigma[0] < 3e-4);
    CHECK(info.reduced_chi2 > 0.2 && info.reduced_chi2 < 3.0);
    sts(S, a);
    for (k = 0; k < 9; ++k) CHECK_NEAR(a[k], e[k], 2e-3);
    imucal_calibration_destroy(cal);
    imucal_multi_position_destroy(mp);
    sim_free_recording(&rec);
  }
}

static void test_ellipsoid_magnetometer(void) {
  /* h = A (F u) + b: soft iron A (symmetric), field F, hard iron b, noise */
  const double A[9] = {1.1, 0.05, 0.02, 0.05, 0.9, -0.03, 0.02, -0.03, 1.0};
  const double hard[3] = {12, -7, 20};
  const double F = 50;
  enum { N = 300 };
  static double h[3 * N];
  double Ainv[9], S[9], b[3];
  size_t i, k;
  imucal_ellipsoid_options opt;
  imucal_ellipsoid* fit = NULL;
  imucal_ellipsoid_info info;
  imucal_calibration *cal = NULL, *loaded = NULL;
  char path[1024];

  mat_inverse(A, Ainv);
  for (i = 0; i < N; ++i) { /* Fibonacci sphere */
    const double z = 1 - (2.0 * i + 1) / N, r = sqrt(1 - z * z), phi = 2.399963229728653 * i;
    const double u[3] = {r * cos(phi), r * sin(phi), z};
    for (k = 0; k < 3; ++k)
      h[3 * i + k] = F * (A[3 * k] * u[0] + A[3 * k + 1] * u[1] + A[3 * k + 2] * u[2]) + hard[k] +
                     0.05 * sim_gauss();
  }
  imucal_ellipsoid_options_calibrate3(&opt, F);
  CHECK(imucal_ellipsoid_fit(h, N, &opt, &fit) == IMUCAL_OK);
  info.struct_size = sizeof info;
  CHECK(imucal_ellipsoid_get_info(fit, &info) == IMUCAL_OK);
  for (k = 0; k < 3; ++k) CHECK_NEAR(info.center[k], hard[k], 0.05);
  for (k = 0; k < 9; ++k) CHECK_NEAR(info.a_inv[k], Ainv[k], 3e-3);
  CHECK_NEAR(info.target, F, 0);
  CHECK(info.used == N && info.rejected_count == 0);
  CHECK(info.coverage.cell_fraction > 0.9 && info.poor_coverage == 0);
  CHECK(info.rms_after < 0.1);
  CHECK_NEAR(info.radii[0] * info.radii[1] * info.radii[2], F * F * F * 0.9877, F * F * F * 0.02);
  CHECK(imucal_ellipsoid_calibration(fit, &cal) == IMUCAL_OK);
  {
    double c[3];
    CHECK(imucal_calibration_apply(cal, h + 30, c) == IMUCAL_OK);
    CHECK_NEAR(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), F, 0.3);
  }
  /* magnetometer use: saved and loaded as the magnetometer triad */
  snprintf(path, sizeof path, "%s/capi_mag.json", tmp_dir);
  CHECK(imucal_calibration_save_json(cal, path, IMUCAL_TRIAD_MAGNETOMETER, F, "ellipsoid") == IMUCAL_OK);
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_MAGNETOMETER, &loaded) == IMUCAL_OK);
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_ACCELEROMETER, &cal) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "accelerometer") != NULL);
  CHECK(imucal_calibration_get(loaded, S, b) == IMUCAL_OK);
  for (k = 0; k < 9; ++k) CHECK_NEAR(S[k], info.a_inv[k], 1e-12);
  for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], info.center[k], 1e-12);
  imucal_calibration_destroy(cal);
  imucal_calibration_destroy(loaded);
  imucal_ellipsoid_destroy(fit);
  fit = NULL;

  /* Magneto's settings reject outliers by |h|: three gross ones are among the rejected */
  {
    size_t r, found = 0, idx;
    for (k = 0; k < 3; ++k) h[3 * 10 + k] *= 3, h[3 * 100 + k] *= 3, h[3 * 200 + k] *= 3;
    imucal_ellipsoid_options_magneto(&opt, 2.0);
    CHECK(imucal_ellipsoid_fit(h, N, &opt, &fit) == IMUCAL_OK);
    info.struct_size = sizeof info;
    CHECK(imucal_ellipsoid_get_info(fit, &info) == IMUCAL_OK);
    CHECK(info.rejected_count >= 3 && info.used == N - info.rejected_count);
    for (r = 0; r < info.rejected_count; ++r) {
      CHECK(imucal_ellipsoid_rejected(fit, r, &idx) == IMUCAL_OK);
      found += idx == 10 || idx == 100 || idx == 200;
    }
    CHECK(found == 3);
    CHECK(imucal_ellipsoid_rejected(fit, info.rejected_count, &idx) == IMUCAL_ERR_OUT_OF_RANGE);
    {
      size_t nw = 0;
      const char* w = NULL;
      CHECK(imucal_ellipsoid_warning_count(fit, &nw) == IMUCAL_OK);
      if (nw > 0) CHECK(imucal_ellipsoid_warning(fit, nw - 1, &w) == IMUCAL_OK && strlen(w) > 0);
    }
    imucal_ellipsoid_destroy(fit);
    fit = NULL;
  }
  /* points on a plane are degenerate */
  {
    double plane[3 * 20];
    for (i = 0; i < 20; ++i) {
      plane[3 * i] = cos(0.3 * i);
      plane[3 * i + 1] = sin(0.3 * i);
      plane[3 * i + 2] = 0;
    }
    CHECK(imucal_ellipsoid_fit(plane, 20, NULL, &fit) == IMUCAL_ERR_DEGENERATE);
    CHECK(strstr(imucal_last_error_message(), "coplanar") != NULL);
  }
  {
    imucal_sphere_coverage cov;
    cov.struct_size = sizeof cov;
    CHECK(imucal_sphere_coverage_compute(kSixUps[0], 6, &cov) == IMUCAL_OK);
    CHECK(cov.directions == 6 && cov.cells_hit == 6 && cov.cells_total == 105);
    CHECK_NEAR(cov.scatter_ratio, 1.0, 1e-12);
  }
}

static void push_still(imucal_pose_monitor* m, const double up[3], double mag, size_t n,
                       double* t, imucal_pose_feedback* fb) {
  size_t i;
  for (i = 0; i < n; ++i) {
    double a[3];
    int k;
    for (k = 0; k < 3; ++k) a[k] = mag * up[k] + 0.002 * sim_gauss();
    imucal_pose_monitor_push(m, *t, a, NULL, fb);
    *t += 0.01;
  }
}

static void test_pose_monitor_and_placement(void) {
  const double d10 = 10 * TEST_PI / 180;
  const double tilted[3] = {0, sin(d10), cos(d10)};
  imucal_pose_monitor_options opt;
  imucal_pose_monitor *m = NULL, *m2 = NULL, *thigh = NULL;
  imucal_pose_feedback fb;
  double t = 0;
  size_t cap = 0;

  imucal_pose_monitor_options_init(&opt);
  opt.sample_rate_hz = 100;
  CHECK(imucal_pose_monitor_create(&opt, &m) == IMUCAL_OK);
  CHECK(imucal_pose_monitor_capacity(m, &cap) == IMUCAL_OK && cap >= 100);
  fb.struct_size = sizeof fb;
  push_still(m, tilted, 1.0, 150, &t, &fb);
  CHECK(fb.window_samples == 100 && fb.window_full == 1);
  CHECK(fb.still == 1 && fb.valid == 1);
  CHECK_NEAR(fb.angle_rad, d10, 0.2 * TEST_PI / 180);
  CHECK(fb.within_tolerance == 0 && fb.placed_ok == 0);
  CHECK(fb.nearest_pose == IMUCAL_POSE_POS_Z);
  CHECK(fb.correction.dominant_axis == 0 && fb.correction.dominant_sign == 1);
  CHECK(strcmp(fb.correction.axis_words, "tilt about +x") == 0);
  CHECK(fb.correction.body_axis[0] < -0.99);
  CHECK_NEAR(fb.still_duration_s, 0.5 + 0.99, 0.02);
  CHECK_NEAR(fb.magnitude, 1.0, 2e-3);
  /* moving: the direction turns quickly */
  {
    size_t i;
    for (i = 0; i < 50; ++i) {
      const double a[3] = {sin(0.1 * i), 0, cos(0.1 * i)};
      CHECK(imucal_pose_monitor_push(m, t, a, NULL, &fb) == IMUCAL_OK);
      t += 0.01;
    }
    CHECK(fb.still == 0 && fb.still_duration_s == 0);
  }
  /* a non-finite sample is rejected, counted, and the window is kept */
  {
    const double bad[3] = {NAN, 0, 1};
    imucal_pose_feedback before;
    before.struct_size = sizeof before;
    CHECK(imucal_pose_monitor_feedback(m, &before) == IMUCAL_OK);
    fb.t_s = -1;
    CHECK(imucal_pose_monitor_push(m, t, bad, NULL, &fb) == IMUCAL_ERR_INVALID_ARGUMENT);
    CHECK(fb.t_s == -1); /* untouched on failure */
    CHECK(strstr(imucal_last_error_message(), "non-finite") != NULL);
    CHECK(imucal_pose_monitor_feedback(m, &fb) == IMUCAL_OK);
    CHECK(fb.rejected_samples == 1 && fb.last_rejected == 1);
    CHECK(fb.window_samples == before.window_samples && fb.accel_mean[0] == before.accel_mean[0]);
  }
  CHECK(imucal_pose_monitor_reset(m) == IMUCAL_OK);
  CHECK(imucal_pose_monitor_feedback(m, &fb) == IMUCAL_OK);
  CHECK(fb.window_samples == 0 && fb.rejected_samples == 0 && fb.valid == 0);

  /* push_batch gives what single pushes give; a monitor requiring the tilted up is placed ok */
  {
    enum { NB = 120 };
    static double tb[NB], ab[3 * NB];
    imucal_pose_feedback f1, f2;
    size_t i;
    int k;
    opt.required_up[0] = tilted[0];
    opt.required_up[1] = tilted[1];
    opt.required_up[2] = tilted[2];
    CHECK(imucal_pose_monitor_create(&opt, &m2) == IMUCAL_OK);
    for (i = 0; i < NB; ++i) {
      tb[i] = 0.01 * i;
      for (k = 0; k < 3; ++k) ab[3 * i + k] = tilted[k] + 0.002 * sim_gauss();
    }
    f1.struct_size = f2.struct_size = sizeof f1;
    CHECK(imucal_pose_monitor_push_batch(m2, tb, ab, NULL, NB, &f1) == IMUCAL_OK);
    CHECK(imucal_pose_monitor_reset(m) == IMUCAL_OK);
    for (i = 0; i < NB; ++i) CHECK(imucal_pose_monitor_push(m, tb[i], ab + 3 * i, NULL, &f2) == IMUCAL_OK);
    CHECK(f1.accel_mean[1] == f2.accel_mean[1] && f1.window_samples == f2.window_samples);
    CHECK(f1.placed_ok == 1 && f2.placed_ok == 0);
    CHECK(f1.angle_rad < 0.2 * TEST_PI / 180);
  }
  imucal_pose_monitor_destroy(m);
  imucal_pose_monitor_destroy(m2);
  m = m2 = NULL;

  /* a calibration applied inside the monitor: raw readings of the simulated sensor */
  {
    sim_sensor s;
    double Sinv[9];
    imucal_calibration* cal = NULL;
    size_t i;
    sim_default_sensor(&s);
    mat_inverse(s.F, Sinv);
    CHECK(imucal_calibration_create(Sinv, s.b, &cal) == IMUCAL_OK);
    imucal_pose_monitor_options_init(&opt);
    opt.sample_rate_hz = 100;
    opt.accel_calibration = cal;
    CHECK(imucal_pose_monitor_create(&opt, &m) == IMUCAL_OK);
    imucal_calibration_destroy(cal); /* the monitor keeps a copy */
    opt.accel_calibration = NULL;
    CHECK(imucal_pose_monitor_create(&opt, &m2) == IMUCAL_OK);
    for (i = 0; i < 120; ++i) {
      double a[3];
      sim_reading(&s, tilted, 1, a);
      CHECK(imucal_pose_monitor_push(m, 0, a, NULL, &fb) == IMUCAL_OK);
      CHECK(imucal_pose_monitor_push(m2, 0, a, NULL, NULL) == IMUCAL_OK);
    }
    CHECK_NEAR(fb.angle_rad, d10, 0.1 * TEST_PI / 180);
    CHECK(imucal_pose_monitor_feedback(m2, &fb) == IMUCAL_OK);
    CHECK(fabs(fb.angle_rad - d10) > 0.5 * TEST_PI / 180); /* uncalibrated is visibly off */
    imucal_pose_monitor_destroy(m);
    imucal_pose_monitor_destroy(m2);
    m = m2 = NULL;
  }

  /* placement: two sensors and a knee */
  {
    const char* model =
        "{\"format\": \"imucal-placement\", \"version\": 1, \"name\": \"test\",\n"
        " \"default_tolerance_deg\": 5,\n"
        " \"sensors\": {\"thigh\": {\"up\": [1, 0, 0]}, \"shank\": {\"up\": [1, 0, 0]}},\n"
        " \"joints\": {\"knee\": {\"sensors\": [\"thigh\", \"shank\"], \"tolerance_deg\": 3}}}\n";
    const double xup[3] = {1, 0, 0};
    const double d8 = 8 * TEST_PI / 180, d2 = 2 * TEST_PI / 180;
    const double shank8[3] = {cos(d8), sin(d8), 0}, shank2[3] = {cos(d2), sin(d2), 0};
    imucal_placement* p = NULL;
    imucal_placement_summary sum;
    imucal_sensor_placement sp;
    imucal_joint_placement jp;
    size_t ns = 0, nj = 0;
    const char* name = NULL;
    int pass = -1;
    char path[1024];
    FILE* f;

    CHECK(imucal_placement_parse(model, "model.json", NULL, &p) == IMUCAL_OK);
    CHECK(imucal_placement_model_size(p, &ns, &nj) == IMUCAL_OK && ns == 2 && nj == 1);
    CHECK(imucal_placement_sensor_name(p, 1, &name) == IMUCAL_OK && strcmp(name, "shank") == 0);
    CHECK(imucal_placement_joint_name(p, 0, &name) == IMUCAL_OK && strcmp(name, "knee") == 0);
    sum.struct_size = sizeof sum;
    CHECK(imucal_placement_report_summary(p, &sum) == IMUCAL_ERR_OUT_OF_RANGE);

    imucal_pose_monitor_options_init(&opt);
    opt.sample_rate_hz = 100;
    opt.required_up[0] = 1, opt.required_up[1] = 0, opt.required_up[2] = 0;
    CHECK(imucal_pose_monitor_create(&opt, &thigh) == IMUCAL_OK);
    t = 0;
    push_still(thigh, xup, 1.0, 150, &t, NULL);
    CHECK(imucal_placement_set_monitor(p, "thigh", thigh) == IMUCAL_OK);
    CHECK(imucal_placement_set_reading(p, "shank", shank8, 1) == IMUCAL_OK);
    CHECK(imucal_placement_check(p, &pass) == IMUCAL_OK && pass == 0);
    sp.struct_size = sizeof sp;
    CHECK(imucal_placement_report_sensor(p, 0, &sp) == IMUCAL_OK);
    CHECK(strcmp(sp.name, "thigh") == 0 && sp.status == IMUCAL_SENSOR_OK && sp.pass == 1);
    CHECK(imucal_placement_report_sensor(p, 1, &sp) == IMUCAL_OK);
    CHECK(sp.status == IMUCAL_SENSOR_OUT_OF_TOLERANCE);
    CHECK_NEAR(sp.error_rad, d8, 1e-12);
    CHECK_NEAR(sp.tolerance_rad, 5 * TEST_PI / 180, 1e-12);
    CHECK(sp.correction.dominant_axis == 2 && sp.correction.dominant_sign == -1);
    CHECK(strstr(sp.message, "shank") != NULL && strstr(sp.message, "out of tolerance") != NULL);
    jp.struct_size = sizeof jp;
    CHECK(imucal_placement_report_joint(p, 0, &jp) == IMUCAL_OK);
    CHECK(jp.status == IMUCAL_JOINT_OUT_OF_TOLERANCE && strcmp(jp.sensor_b, "shank") == 0);
    CHECK_NEAR(jp.inclination_rad, d8, 2e-3); /* thigh reading carries noise */
    CHECK(imucal_placement_report_joint(p, 1, &jp) == IMUCAL_ERR_OUT_OF_RANGE);

    CHECK(imucal_placement_set_reading(p, "shank", shank2, 1) == IMUCAL_OK);
    CHECK(imucal_placement_check(p, &pass) == IMUCAL_OK && pass == 1);
    CHECK(imucal_placement_report_summary(p, &sum) == IMUCAL_OK);
    CHECK(sum.pass == 1 && sum.sensor_count == 2 && sum.joint_count == 1);
    CHECK(strncmp(sum.text, "PASS", 4) == 0);

    CHECK(imucal_placement_set_reading(p, "arm", xup, 1) == IMUCAL_OK);
    CHECK(imucal_placement_check(p, &pass) == IMUCAL_OK && pass == 0);
    CHECK(imucal_placement_report_summary(p, &sum) == IMUCAL_OK);
    CHECK(sum.list_count[IMUCAL_PLACEMENT_UNKNOWN] == 1);
    CHECK(imucal_placement_report_list(p, IMUCAL_PLACEMENT_UNKNOWN, 0, &name) == IMUCAL_OK &&
          strcmp(name, "arm") == 0);

    CHECK(imucal_placement_clear_readings(p) == IMUCAL_OK);
    CHECK(imucal_placement_set_reading(p, "thigh", shank2, 0) == IMUCAL_OK);
    CHECK(imucal_placement_check(p, &pass) == IMUCAL_OK && pass == 0);
    CHECK(imucal_placement_report_summary(p, &sum) == IMUCAL_OK);
    CHECK(sum.list_count[IMUCAL_PLACEMENT_MISSING] == 1 && sum.list_count[IMUCAL_PLACEMENT_MOVING] == 1);
    CHECK(imucal_placement_report_sensor(p, 0, &sp) == IMUCAL_OK && sp.status == IMUCAL_SENSOR_MOVING);
    CHECK(imucal_placement_report_sensor(p, 1, &sp) == IMUCAL_OK && sp.status == IMUCAL_SENSOR_MISSING);
    CHECK(isnan(sp.error_rad));
    CHECK(imucal_placement_report_joint(p, 0, &jp) == IMUCAL_OK && jp.status == IMUCAL_JOINT_NOT_CHECKED);
    CHECK(imucal_placement_report_list(p, IMUCAL_PLACEMENT_MISSING, 0, &name) == IMUCAL_OK &&
          strcmp(name, "shank") == 0);
    imucal_placement_destroy(p);
    p = NULL;

    /* from a file; allow_unknown_sensors */
    snprintf(path, sizeof path, "%s/capi_model.json", tmp_dir);
    f = fopen(path, "w");
    CHECK(f != NULL);
    if (f) {
      imucal_placement_options po;
      fputs(model, f);
      fclose(f);
      imucal_placement_options_init(&po);
      po.allow_unknown_sensors = 1;
      CHECK(imucal_placement_load(path, &po, &p) == IMUCAL_OK);
      CHECK(imucal_placement_set_reading(p, "thigh", xup, 1) == IMUCAL_OK);
      CHECK(imucal_placement_set_reading(p, "shank", xup, 1) == IMUCAL_OK);
      CHECK(imucal_placement_set_reading(p, "arm", xup, 1) == IMUCAL_OK);
      CHECK(imucal_placement_check(p, &pass) == IMUCAL_OK && pass == 1);
      imucal_placement_destroy(p);
      p = NULL;
    }
    /* a wrong value is named with line, column and JSON path */
    CHECK(imucal_placement_parse("{\"format\": \"imucal-placement\", \"version\": 1,\n"
                                 " \"sensors\": {\"a\": {\"up\": [0, 0, 0], \"tolerance_deg\": 5}}}",
                                 "bad.json", NULL, &p) == IMUCAL_ERR_PARSE);
    CHECK(strstr(imucal_last_error_message(), "bad.json:2:") != NULL);
    CHECK(strstr(imucal_last_error_message(), "sensors.a.up") != NULL);
    CHECK(p == NULL);
    imucal_pose_monitor_destroy(thigh);
  }
  /* pose correction and canonical poses */
  {
    imucal_pose_correction c;
    double up[3];
    const double z[3] = {0, 0, 1};
    c.struct_size = sizeof c;
    CHECK(imucal_pose_correction_compute(tilted, z, &c) == IMUCAL_OK);
    CHECK_NEAR(c.angle_rad, d10, 1e-12);
    CHECK(strcmp(c.body_words, "turn the sensor about its -x axis (right-hand rule)") == 0);
    CHECK(imucal_canonical_up(IMUCAL_POSE_NEG_Y, up) == IMUCAL_OK && up[1] == -1);
    CHECK(strcmp(imucal_canonical_pose_name(IMUCAL_POSE_NEG_Y), "-Y up") == 0);
    CHECK(imucal_canonical_up((imucal_canonical_pose)6, up) == IMUCAL_ERR_OUT_OF_RANGE);
  }
}

static void test_session(void) {
  sim_sensor s;
  sim_recording rec;
  imucal_session_options opt;
  imucal_session* ses = NULL;
  imucal_session_event ev;
  imucal_session_status st;
  imucal_pose_feedback fb;
  imucal_calibration* cal = NULL;
  double Sinv[9], S[9], b[3];
  size_t i, k;
  int has = 0, state = -1, captured = 0, done = 0, wanted_first = -1;

  sim_default_sensor(&s);
  mat_inverse(s.F, Sinv);
  sim_make_recording(&s, kSixUps, 6, 8.0, 2.0, 100.0, &rec, NULL, NULL);
  imucal_session_options_init(&opt);
  CHECK(opt.method == IMUCAL_SESSION_SIX_POSITION && opt.struct_size == sizeof opt);
  CHECK(imucal_session_create(&opt, &ses) == IMUCAL_OK);
  ev.struct_size = sizeof ev;
  st.struct_size = sizeof st;
  CHECK(imucal_session_get_status(ses, &st) == IMUCAL_OK);
  CHECK(st.state == 0 && st.required_count == 6 && st.captured_count == 0);
  CHECK(st.missing != NULL && strstr(st.missing, "+X up") != NULL);
  CHECK(imucal_session_calibration(ses, &cal) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(strstr(imucal_last_error_message(), "not done") != NULL);
  for (i = 0; i < rec.n; ++i) {
    CHECK(imucal_session_push(ses, rec.t[i], rec.accel + 3 * i, NULL, &state) == IMUCAL_OK);
    for (;;) {
      CHECK(imucal_session_poll(ses, &ev, &has) == IMUCAL_OK);
      if (!has) break;
      if (ev.kind == 1 && wanted_first < 0) wanted_first = ev.wanted;
      if (ev.kind == 3) ++captured;
      if (ev.kind == 5) ++done;
      CHECK(strlen(ev.message) > 0 && strlen(ev.message) < sizeof ev.message);
    }
  }
  CHECK(wanted_first == IMUCAL_POSE_POS_X);
  CHECK(captured == 6 && done == 1 && state == 2);
  CHECK(imucal_session_get_status(ses, &st) == IMUCAL_OK);
  CHECK(st.state == 2 && st.captured_count == 6 && st.pending_events == 0 && strlen(st.missing) == 0);
  CHECK(imucal_session_calibration(ses, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_get(cal, S, b) == IMUCAL_OK);
  for (k = 0; k < 9; ++k) CHECK_NEAR(S[k], Sinv[k], 1.5e-3);
  for (k = 0; k < 3; ++k) CHECK_NEAR(b[k], s.b[k], 1e-3);
  fb.struct_size = sizeof fb;
  CHECK(imucal_session_feedback(ses, &fb) == IMUCAL_OK && fb.still == 1);
  /* redo reopens the session; capture_now without stillness is refused; cancel ends it */
  CHECK(imucal_session_redo(ses, 2) == IMUCAL_OK);
  CHECK(imucal_session_get_status(ses, &st) == IMUCAL_OK && st.state != 2 && st.captured_count == 5);
  CHECK(imucal_session_redo(ses, 2) == IMUCAL_ERR_OUT_OF_RANGE);
  {
    const double moving[3] = {0.7, 0.7, 0};
    CHECK(imucal_session_push(ses, 100.0, moving, NULL, NULL) == IMUCAL_OK);
  }
  CHECK(imucal_session_capture_now(ses) == IMUCAL_ERR_DEGENERATE);
  {
    const double bad[3] = {NAN, 0, 1};
    CHECK(imucal_session_push(ses, 100.01, bad, NULL, NULL) == IMUCAL_ERR_INVALID_ARGUMENT);
  }
  CHECK(imucal_session_cancel(ses) == IMUCAL_OK);
  CHECK(imucal_session_get_status(ses, &st) == IMUCAL_OK && st.state == 4);
  CHECK(imucal_session_redo(ses, 0) == IMUCAL_ERR_INVALID_ARGUMENT);
  imucal_calibration_destroy(cal);
  imucal_session_destroy(ses);
  sim_free_recording(&rec);
}

int main(int argc, char** argv) {
  if (argc > 1) tmp_dir = argv[1];
  test_still_and_six_position();
  test_multi_position();
  test_ellipsoid_magnetometer();
  test_pose_monitor_and_placement();
  test_session();
  return finish();
}
