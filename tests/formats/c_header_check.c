/* The C header of `imucal export --format c-header`, compiled as strict C99
 * (tests/cli/formats_test.sh: -std=c99 -Wall -Wextra -Werror -pedantic) and
 * applied to a recording: reads CSV rows t,ax,ay,az,gx,gy,gz from standard
 * input (a header line first) and writes t and the calibrated channels with
 * the header's functions and, as a check of the constants themselves, the
 * accelerometer again from IMUCAL_ACCEL_S and IMUCAL_ACCEL_B directly; with a
 * magnetometer block also the accelerometer columns taken as magnetometer
 * readings through imucal_mag_apply(). The script compares the output with
 * `imucal apply` (the library). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "imucal_calibration.h"

#ifndef IMUCAL_HAVE_ACCEL
#error "the header has no accelerometer block"
#endif
#ifndef IMUCAL_HAVE_GYRO
#error "the header has no gyroscope block"
#endif

int main(void) {
  char line[1024];
  long rows = 0;
  if (!fgets(line, sizeof line, stdin)) return 1; /* the header */
  printf("t,ax,ay,az,gx,gy,gz,ax_direct,ay_direct,az_direct");
#ifdef IMUCAL_HAVE_MAG
  printf(",mx,my,mz");
#endif
  printf("\n");
  /* the constants the apply functions do not use */
  if (!(IMUCAL_ACCEL_GRAVITY > 0.0f) || !(IMUCAL_GYRO_GRAVITY > 0.0f)) return 2;
  if (strlen(IMUCAL_ACCEL_OUTPUT_UNIT) + strlen(IMUCAL_GYRO_INPUT_UNIT) == 0) return 2;
  while (fgets(line, sizeof line, stdin)) {
    float v[7], acc[3], gyr[3], direct[3];
    char* p = line;
    int i, j;
    for (i = 0; i < 7; ++i) {
      char* end;
      v[i] = strtof(p, &end);
      if (end == p) return 3;
      p = end;
      if (*p == ',') ++p;
    }
    imucal_accel_apply(v + 1, acc);
    imucal_gyro_apply(v + 4, acc, gyr);
    for (i = 0; i < 3; ++i) {
      direct[i] = 0.0f;
      for (j = 0; j < 3; ++j) direct[i] += IMUCAL_ACCEL_S[i][j] * (v[1 + j] - IMUCAL_ACCEL_B[j]);
    }
    printf("%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", v[0], acc[0], acc[1], acc[2],
           gyr[0], gyr[1], gyr[2], direct[0], direct[1], direct[2]);
#ifdef IMUCAL_HAVE_MAG
    {
      float mag[3];
      imucal_mag_apply(v + 1, mag);
      printf(",%.9g,%.9g,%.9g", mag[0], mag[1], mag[2]);
    }
#endif
    printf("\n");
    ++rows;
  }
  return rows > 0 ? 0 : 4;
}
