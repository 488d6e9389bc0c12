/* The two types of xioTechnologies Fusion (FusionMath.h) that the output of
 * `imucal export --format fusion` initialises, laid out as Fusion declares
 * them (a union of an array and named elements; matrices row-major), so that
 * the exported C compiles here as it does against Fusion; and Fusion's two
 * calibration models written out from their documented formulas. */
#ifndef IMUCAL_TEST_FUSION_TYPES_H
#define IMUCAL_TEST_FUSION_TYPES_H

typedef union {
  float array[3];
  struct {
    float x;
    float y;
    float z;
  } axis;
} FusionVector;

typedef union {
  float array[3][3];
  struct {
    float xx;
    float xy;
    float xz;
    float yx;
    float yy;
    float yz;
    float zx;
    float zy;
    float zz;
  } element;
} FusionMatrix;

/* misalignment * ((uncalibrated - offset) * sensitivity), element-wise product */
static inline FusionVector test_calibration_inertial(FusionVector u, FusionMatrix misalignment,
                                                     FusionVector sensitivity,
                                                     FusionVector offset) {
  FusionVector d, out;
  int i;
  for (i = 0; i < 3; ++i) d.array[i] = (u.array[i] - offset.array[i]) * sensitivity.array[i];
  for (i = 0; i < 3; ++i)
    out.array[i] = misalignment.array[i][0] * d.array[0] + misalignment.array[i][1] * d.array[1] +
                   misalignment.array[i][2] * d.array[2];
  return out;
}

/* softIronMatrix * (uncalibrated - hardIronOffset) */
static inline FusionVector test_calibration_magnetic(FusionVector u, FusionMatrix soft_iron,
                                                     FusionVector hard_iron) {
  FusionVector d, out;
  int i;
  for (i = 0; i < 3; ++i) d.array[i] = u.array[i] - hard_iron.array[i];
  for (i = 0; i < 3; ++i)
    out.array[i] = soft_iron.array[i][0] * d.array[0] + soft_iron.array[i][1] * d.array[1] +
                   soft_iron.array[i][2] * d.array[2];
  return out;
}

#endif
