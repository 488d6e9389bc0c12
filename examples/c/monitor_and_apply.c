/* monitor_and_apply: the C API from plain C99. Loads a calibration (JSON), reads a CSV
 * recording (header naming t, ax, ay, az; more columns are ignored), feeds it through a pose
 * monitor that applies the calibration, prints the pose feedback once a second and at the end,
 * and applies the calibration to the whole recording (optionally writing it out).
 *
 * usage: monitor_and_apply CAL.json REC.csv [REQUIRED_UP (+x|-x|+y|-y|+z|-z)] [TOLERANCE_DEG]
 *                          [OUT.csv]
 * exit status: 0 the final pose is still and within tolerance, 3 it is not, 1 an error. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "imucal.h"

#define MAX_COLUMNS 32

static int fail(const char* what, imucal_status st) {
  fprintf(stderr, "monitor_and_apply: %s: %s: %s\n", what, imucal_status_string(st),
          imucal_last_error_message());
  return 1;
}

/* Reads "t,ax,ay,az,..." CSV into malloc'ed arrays; returns the sample count or 0 (message
 * printed). */
static size_t read_csv(const char* path, double** t_out, double** accel_out) {
  FILE* f = fopen(path, "r");
  char line[4096];
  int col_t = -1, col_a[3] = {-1, -1, -1}, ncol = 0, lineno = 1;
  size_t n = 0, cap = 1024;
  double *t = NULL, *a = NULL;
  char* tok;
  if (!f) {
    fprintf(stderr, "monitor_and_apply: cannot open %s\n", path);
    return 0;
  }
  if (!fgets(line, sizeof line, f)) {
    fprintf(stderr, "monitor_and_apply: %s: empty file\n", path);
    fclose(f);
    return 0;
  }
  for (tok = strtok(line, ",\r\n"); tok && ncol < MAX_COLUMNS;
       tok = strtok(NULL, ",\r\n"), ++ncol) {
    while (*tok == ' ') ++tok;
    if (strcmp(tok, "t") == 0 || strcmp(tok, "time") == 0 || strcmp(tok, "t_s") == 0) col_t = ncol;
    if (strcmp(tok, "ax") == 0) col_a[0] = ncol;
    if (strcmp(tok, "ay") == 0) col_a[1] = ncol;
    if (strcmp(tok, "az") == 0) col_a[2] = ncol;
  }
  if (col_t < 0 || col_a[0] < 0 || col_a[1] < 0 || col_a[2] < 0) {
    fprintf(stderr, "monitor_and_apply: %s:1: the header must name t, ax, ay and az\n", path);
    fclose(f);
    return 0;
  }
  t = (double*)malloc(cap * sizeof *t);
  a = (double*)malloc(3 * cap * sizeof *a);
  while (t && a && fgets(line, sizeof line, f)) {
    double v[MAX_COLUMNS];
    int c = 0;
    char* p = line;
    ++lineno;
    if (line[0] == '\n' || line[0] == '\r') continue;
    while (c < ncol) {
      char* end;
      v[c] = strtod(p, &end);
      if (end == p) {
        fprintf(stderr, "monitor_and_apply: %s:%d: column %d is not a number\n", path, lineno,
                c + 1);
        free(t);
        free(a);
        fclose(f);
        return 0;
      }
      ++c;
      p = end;
      if (*p == ',') ++p;
    }
    if (n == cap) {
      double *t2, *a2;
      cap *= 2;
      t2 = (double*)realloc(t, cap * sizeof *t);
      a2 = (double*)realloc(a, 3 * cap * sizeof *a);
      if (!t2 || !a2) {
        free(t2 ? t2 : t);
        free(a2 ? a2 : a);
        fclose(f);
        fprintf(stderr, "monitor_and_apply: out of memory\n");
        return 0;
      }
      t = t2;
      a = a2;
    }
    t[n] = v[col_t];
    a[3 * n] = v[col_a[0]];
    a[3 * n + 1] = v[col_a[1]];
    a[3 * n + 2] = v[col_a[2]];
    ++n;
  }
  fclose(f);
  if (n == 0) {
    fprintf(stderr, "monitor_and_apply: %s: no samples\n", path);
    free(t);
    free(a);
    return 0;
  }
  *t_out = t;
  *accel_out = a;
  return n;
}

static void print_feedback(const imucal_pose_feedback* fb) {
  const double deg = 180.0 / 3.14159265358979323846;
  printf("t=%7.2f s  %-6s", fb->t_s, fb->still ? "still" : "moving");
  if (fb->valid)
    printf("  up=(%+.3f %+.3f %+.3f)  %6.2f deg from required, %s  %s", fb->up[0], fb->up[1],
           fb->up[2], fb->angle_rad * deg,
           fb->within_tolerance ? "within tolerance" : "OUT OF TOLERANCE",
           fb->correction.axis_words);
  printf("\n");
}

int main(int argc, char** argv) {
  const char *cal_path, *rec_path, *out_path = NULL;
  imucal_calibration* cal = NULL;
  imucal_pose_monitor* mon = NULL;
  imucal_pose_monitor_options opt;
  imucal_pose_feedback fb;
  double *t = NULL, *accel = NULL, *calibrated = NULL;
  double next_print = 0, mean_mag = 0;
  size_t n, i;
  imucal_status st;
  int rc = 1;

  if (argc < 3) {
    fprintf(stderr,
            "usage: monitor_and_apply CAL.json REC.csv [+x|-x|+y|-y|+z|-z] [TOLERANCE_DEG] "
            "[OUT.csv]\n");
    return 1;
  }
  cal_path = argv[1];
  rec_path = argv[2];
  if (argc > 5) out_path = argv[5];
  printf("libimucal %s\n", imucal_version_string());

  st = imucal_calibration_load(cal_path, IMUCAL_TRIAD_ACCELEROMETER, &cal);
  if (st != IMUCAL_OK) return fail("loading the calibration", st);
  n = read_csv(rec_path, &t, &accel);
  if (n == 0) goto done;

  imucal_pose_monitor_options_init(&opt);
  opt.accel_calibration = cal; /* the monitor keeps its own copy */
  if (argc > 3) {
    static const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    int p;
    for (p = 0; p < 6 && strcmp(argv[3], names[p]) != 0; ++p) {
    }
    if (p == 6) {
      fprintf(stderr, "monitor_and_apply: required up '%s' is not one of +x -x +y -y +z -z\n",
              argv[3]);
      goto done;
    }
    st = imucal_canonical_up((imucal_canonical_pose)p, opt.required_up);
    if (st != IMUCAL_OK) {
      rc = fail("required up", st);
      goto done;
    }
  }
  if (argc > 4) opt.tolerance_rad = atof(argv[4]) * 3.14159265358979323846 / 180.0;
  st = imucal_pose_monitor_create(&opt, &mon);
  if (st != IMUCAL_OK) {
    rc = fail("creating the pose monitor", st);
    goto done;
  }

  fb.struct_size = sizeof fb;
  for (i = 0; i < n; ++i) {
    st = imucal_pose_monitor_push(mon, t[i], accel + 3 * i, NULL, &fb);
    if (st == IMUCAL_ERR_INVALID_ARGUMENT) {
      fprintf(stderr, "monitor_and_apply: sample %lu skipped: %s\n", (unsigned long)i,
              imucal_last_error_message());
      continue;
    }
    if (st != IMUCAL_OK) {
      rc = fail("pushing a sample", st);
      goto done;
    }
    if (t[i] >= next_print) {
      print_feedback(&fb);
      next_print = t[i] + 1.0;
    }
  }
  st = imucal_pose_monitor_feedback(mon, &fb);
  if (st != IMUCAL_OK) {
    rc = fail("reading the feedback", st);
    goto done;
  }
  printf("final: ");
  print_feedback(&fb);

  calibrated = (double*)malloc(3 * n * sizeof *calibrated);
  if (!calibrated) goto done;
  st = imucal_calibration_apply_aos_f64(cal, accel, calibrated, n);
  if (st != IMUCAL_OK) {
    rc = fail("applying the calibration", st);
    goto done;
  }
  for (i = 0; i < n; ++i)
    mean_mag +=
        sqrt(calibrated[3 * i] * calibrated[3 * i] + calibrated[3 * i + 1] * calibrated[3 * i + 1] +
             calibrated[3 * i + 2] * calibrated[3 * i + 2]);
  printf("calibrated %lu samples, mean |a| = %.4f\n", (unsigned long)n, mean_mag / (double)n);
  if (out_path) {
    FILE* f = fopen(out_path, "w");
    if (!f) {
      fprintf(stderr, "monitor_and_apply: cannot write %s\n", out_path);
      goto done;
    }
    fprintf(f, "t,ax,ay,az\n");
    for (i = 0; i < n; ++i)
      fprintf(f, "%.6f,%.9g,%.9g,%.9g\n", t[i], calibrated[3 * i], calibrated[3 * i + 1],
              calibrated[3 * i + 2]);
    fclose(f);
  }
  rc = fb.placed_ok ? 0 : 3;

done:
  imucal_pose_monitor_destroy(mon);
  imucal_calibration_destroy(cal);
  free(t);
  free(accel);
  free(calibrated);
  return rc;
}
