/* The output of `imucal export --format fusion` (fusion_calibration.inc),
 * compiled as strict C99 against Fusion's types (fusion_types.h) and applied
 * with Fusion's calibration models to CSV rows t,ax,ay,az,gx,gy,gz on
 * standard input; writes t and the calibrated channels (and, with a
 * magnetometer block, the accelerometer columns taken as magnetometer
 * readings) for tests/cli/formats_test.sh to compare with `imucal apply`. */
#include <stdio.h>
#include <stdlib.h>

#include "fusion_types.h"

#include "fusion_calibration.inc"

int main(void) {
  char line[1024];
  long rows = 0;
  if (!fgets(line, sizeof line, stdin)) return 1;
  printf("t,ax,ay,az,gx,gy,gz");
#ifdef TEST_HAVE_MAG
  printf(",mx,my,mz");
#endif
  printf("\n");
  while (fgets(line, sizeof line, stdin)) {
    float v[7];
    FusionVector a, g, ca, cg;
    char* p = line;
    int i;
    for (i = 0; i < 7; ++i) {
      char* end;
      v[i] = strtof(p, &end);
      if (end == p) return 3;
      p = end;
      if (*p == ',') ++p;
    }
    for (i = 0; i < 3; ++i) {
      a.array[i] = v[1 + i];
      g.array[i] = v[4 + i];
    }
    ca = test_calibration_inertial(a, accelerometerMisalignment, accelerometerSensitivity,
                                   accelerometerOffset);
    cg = test_calibration_inertial(g, gyroscopeMisalignment, gyroscopeSensitivity, gyroscopeOffset);
    printf("%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", v[0], ca.axis.x, ca.axis.y, ca.axis.z, cg.axis.x,
           cg.axis.y, cg.axis.z);
#ifdef TEST_HAVE_MAG
    {
      FusionVector m = test_calibration_magnetic(a, softIronMatrix, hardIronOffset);
      printf(",%.9g,%.9g,%.9g", m.axis.x, m.axis.y, m.axis.z);
    }
#endif
    printf("\n");
    ++rows;
  }
  return rows > 0 ? 0 : 4;
}
