/* The C API used from C99: compiled as C, run by ctest. Prints "N passed, M failed". */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "imucal.h"

static int passed = 0, failed = 0;
#define CHECK(cond)                                              \
  do {                                                           \
    if (cond) {                                                  \
      ++passed;                                                  \
    } else {                                                     \
      ++failed;                                                  \
      printf("FAIL %s:%d: %s (%s)\n", __FILE__, __LINE__, #cond, \
             imucal_last_error_message());                       \
    }                                                            \
  } while (0)

int main(int argc, char** argv) {
  const char* tmp = argc > 1 ? argv[1] : ".";
  char path[1024];
  imucal_calibration* cal = NULL;
  imucal_calibration* inv = NULL;
  imucal_calibration* loaded = NULL;
  double S[9] = {2, 0, 0, 0, 3, 0, 1, 0, 4}, b[3] = {1, 2, 3};
  double in[3] = {5, 5, 5}, out[3];
  double aos[6] = {5, 5, 5, 1, 2, 3};
  float aosf[6] = {5, 5, 5, 1, 2, 3};
  double x[2] = {5, 1}, y[2] = {5, 2}, z[2] = {5, 3};
  imucal_block_stats st;
  imucal_tilt tilt;
  double means[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  imucal_gram_schmidt_options opt;
  imucal_gram_schmidt_info info;
  double angle = 0;

  CHECK(imucal_version_number() == IMUCAL_VERSION_NUMBER);
  CHECK(strlen(imucal_version_string()) >= 5);
  CHECK(strcmp(imucal_status_string(IMUCAL_ERR_PARSE), "malformed input") == 0);

  CHECK(imucal_calibration_create(S, b, &cal) == IMUCAL_OK);
  CHECK(imucal_calibration_apply(cal, in, out) == IMUCAL_OK);
  CHECK(out[0] == 8 && out[1] == 9 && out[2] == 12);
  CHECK(imucal_calibration_apply_aos_f64(cal, aos, aos, 2) == IMUCAL_OK);
  CHECK(aos[0] == 8 && aos[3] == 0 && aos[5] == 0);
  CHECK(imucal_calibration_apply_aos_f32(cal, aosf, aosf, 2) == IMUCAL_OK);
  CHECK(aosf[2] == 12.0f);
  CHECK(imucal_calibration_apply_soa_f64(cal, x, y, z, x, y, z, 2) == IMUCAL_OK);
  CHECK(x[0] == 8 && y[0] == 9 && z[0] == 12 && x[1] == 0);
  CHECK(imucal_calibration_apply_aos_f64(cal, aos, aos, 0) == IMUCAL_ERR_INVALID_ARGUMENT);
  CHECK(strstr(imucal_last_error_message(), "n is 0") != NULL);
  CHECK(imucal_calibration_apply(NULL, in, out) == IMUCAL_ERR_NULL_POINTER);
  CHECK(strstr(imucal_last_error_message(), "cal is NULL") != NULL);

  CHECK(imucal_calibration_inverse(cal, &inv) == IMUCAL_OK);
  CHECK(imucal_calibration_apply(inv, out, out) == IMUCAL_OK);
  CHECK(fabs(out[0] - 5) < 1e-12 && fabs(out[2] - 5) < 1e-12);

  snprintf(path, sizeof path, "%s/capi_c.json", tmp);
  CHECK(imucal_calibration_save_json(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 1.0, "test") == IMUCAL_OK);
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_ACCELEROMETER, &loaded) == IMUCAL_OK);
  {
    double S2[9], b2[3];
    CHECK(imucal_calibration_get(loaded, S2, b2) == IMUCAL_OK);
    CHECK(memcmp(S, S2, sizeof S) == 0 && memcmp(b, b2, sizeof b) == 0);
  }
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_GYROSCOPE, &inv) == IMUCAL_ERR_OUT_OF_RANGE);
  CHECK(imucal_calibration_load("/nonexistent/x.json", IMUCAL_TRIAD_ACCELEROMETER, &inv) ==
        IMUCAL_ERR_IO);
  CHECK(strstr(imucal_last_error_message(), "/nonexistent/x.json") != NULL);

  /* imucal_calibration_save: the format by the name, and what it writes reads back. */
  snprintf(path, sizeof path, "%s/capi_c_save.CSV", tmp);
  CHECK(imucal_calibration_save(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 1.0, "test") == IMUCAL_OK);
  imucal_calibration_destroy(loaded);
  loaded = NULL;
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_ACCELEROMETER, &loaded) == IMUCAL_OK);
  {
    double S2[9], b2[3];
    CHECK(imucal_calibration_get(loaded, S2, b2) == IMUCAL_OK);
    CHECK(memcmp(S, S2, sizeof S) == 0 && memcmp(b, b2, sizeof b) == 0);
  }
  CHECK(imucal_calibration_save(cal, path, IMUCAL_TRIAD_MAGNETOMETER, 48.0, "ellipsoid") ==
        IMUCAL_ERR_INVALID_ARGUMENT);
  CHECK(strstr(imucal_last_error_message(),
               "the reference CSV format holds an accelerometer calibration only; save the "
               "magnetometer block as .json") != NULL);
  snprintf(path, sizeof path, "%s/capi_c_save.Json", tmp);
  CHECK(imucal_calibration_save(cal, path, IMUCAL_TRIAD_MAGNETOMETER, 48.0, "ellipsoid") ==
        IMUCAL_OK);
  imucal_calibration_destroy(loaded);
  loaded = NULL;
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_MAGNETOMETER, &loaded) == IMUCAL_OK);
  CHECK(imucal_calibration_load(path, IMUCAL_TRIAD_ACCELEROMETER, &inv) == IMUCAL_ERR_OUT_OF_RANGE);
  snprintf(path, sizeof path, "%s/capi_c_save.txt", tmp);
  CHECK(imucal_calibration_save(cal, path, IMUCAL_TRIAD_ACCELEROMETER, 1.0, "test") ==
        IMUCAL_ERR_INVALID_ARGUMENT);
  CHECK(strstr(imucal_last_error_message(), "unknown extension \".txt\"") != NULL);
  imucal_calibration_destroy(loaded);
  loaded = NULL;

  st.struct_size = sizeof st;
  CHECK(imucal_block_stats_compute(aos, 2, &st) == IMUCAL_OK);
  CHECK(st.count == 2 && st.mean[0] == 4 && fabs(st.std[0] - sqrt(32.0)) < 1e-12);
  st.struct_size = 0;
  CHECK(imucal_block_stats_compute(aos, 2, &st) == IMUCAL_ERR_STRUCT_SIZE);

  tilt.struct_size = sizeof tilt;
  CHECK(imucal_tilt_from_accel(means + 6, &tilt) == IMUCAL_OK);
  CHECK(fabs(tilt.axis_to_vertical_rad[2]) < 1e-15);
  CHECK(imucal_inclination_between(means, means + 3, &angle) == IMUCAL_OK);
  CHECK(fabs(angle - 3.14159265358979323846 / 2) < 1e-15);

  imucal_gram_schmidt_options_init(&opt);
  info.struct_size = sizeof info;
  imucal_calibration_destroy(inv);
  inv = NULL;
  CHECK(imucal_gram_schmidt_calibrate(means, NULL, &opt, &inv, &info) == IMUCAL_OK);
  CHECK(fabs(info.axis_angles_before_rad[0] - 3.14159265358979323846 / 2) < 1e-15);
  means[4] = 0.3; /* pose +Y up far from 1 g */
  CHECK(imucal_gram_schmidt_calibrate(means, NULL, &opt, &loaded, NULL) == IMUCAL_ERR_DEGENERATE);
  CHECK(strstr(imucal_last_error_message(), "pose +Y up") != NULL);

  imucal_calibration_destroy(cal);
  imucal_calibration_destroy(inv);
  imucal_calibration_destroy(loaded);
  imucal_calibration_destroy(NULL);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
