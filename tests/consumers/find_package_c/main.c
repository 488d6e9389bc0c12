/* Consumer of the installed C API from a C-only CMake project (find_package(imucal)). The
 * calls reach the C++ code behind the C API (operator new, the C++ library), so a link without
 * the C++ runtime fails. */
#include <imucal.h>
#include <stdio.h>

int main(void) {
  imucal_calibration* cal = NULL;
  double in[3] = {1, 2, 3}, out[3];
  if (imucal_calibration_create_identity(&cal) != IMUCAL_OK) return 1;
  if (imucal_calibration_apply(cal, in, out) != IMUCAL_OK) return 1;
  imucal_calibration_destroy(cal);
  printf("libimucal %s (C only): %g %g %g\n", imucal_version_string(), out[0], out[1], out[2]);
  return (out[0] == 1 && out[1] == 2 && out[2] == 3) ? 0 : 1;
}
