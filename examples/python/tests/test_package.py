"""Tests of the imucal package's own parts: the error classes, the library loader, the CSV
reader, multi-block calibration files, type hints and docstrings, the old import path.

Run from the source tree: IMUCAL_C_LIBRARY=.../libimucal_c.so PYTHONPATH=../src \
    python3 -m unittest test_package
Optional environment: IMUCAL_CLI (the imucal command-line tool: recordings from its simulator
are read here and calibrated by both), IMUCAL_SOURCE_DIR (the checkout: tests the old import
path examples/python/imucal.py), IMUCAL_EXPECT_INSTALLED (a venv: the package must be imported
from it, with its bundled library).
"""
import dataclasses
import inspect
import json
import math
import os
import stat
import subprocess
import sys
import tempfile
import typing
import unittest

import numpy as np

import imucal

F = np.array([[1.02, 0.01, -0.02], [0.005, 0.98, 0.015], [-0.01, 0.02, 1.01]])
B = np.array([0.03, -0.02, 0.05])
SIX = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def _env_without_library():
    env = os.environ.copy()
    env.pop("IMUCAL_C_LIBRARY", None)
    return env


class ErrorsTest(unittest.TestCase):
    def test_one_subclass_per_status_with_its_builtin_bases(self):
        classes = {}
        for status, name in imucal.STATUS_NAMES.items():
            if status == 0:
                continue
            e = imucal.error_for_status(status, "m")
            self.assertIsInstance(e, imucal.ImucalError)
            self.assertIsNot(type(e), imucal.ImucalError, name)
            self.assertEqual((e.status, e.status_name, e.message), (status, name, "m"))
            self.assertEqual(str(e), "%s: m" % name)
            classes[name] = type(e)
        self.assertEqual(len(set(classes.values())), 11)
        self.assertTrue(issubclass(imucal.IoError, OSError))
        self.assertTrue(issubclass(imucal.InvalidArgumentError, ValueError))
        self.assertTrue(issubclass(imucal.OutOfRangeError, IndexError))
        self.assertTrue(issubclass(imucal.OutOfMemoryError, MemoryError))
        self.assertIsNone(imucal.error_for_status(2, "x").errno)
        self.assertIs(type(imucal.error_for_status(99, "new")), imucal.ImucalError)

    def test_the_library_raises_the_subclasses(self):
        with tempfile.TemporaryDirectory() as d:
            with self.assertRaises(OSError) as e:  # an I/O error is an OSError
                imucal.Calibration.load(os.path.join(d, "missing.json"))
            self.assertIsInstance(e.exception, imucal.IoError)
            self.assertIn("missing.json", str(e.exception))
            bad = os.path.join(d, "bad.json")
            with open(bad, "w") as f:
                f.write('{"format": "imucal-calibration",\n "version": 1,\n "accelerometer": [}')
            with self.assertRaises(imucal.ParseError) as e:
                imucal.Calibration.load(bad)
            self.assertRegex(e.exception.message, r"bad\.json:3:\d+: ")
            good = os.path.join(d, "good.json")
            imucal.Calibration().save_json(good)
            with self.assertRaises(imucal.OutOfRangeError):
                imucal.Calibration.load(good, imucal.TRIAD_MAGNETOMETER)
            with self.assertRaises(imucal.IoError):  # a directory that does not exist
                imucal.Calibration().save_json(os.path.join(d, "no", "such", "dir", "c.json"))
        with self.assertRaises(ValueError) as e:
            imucal.Calibration().apply(np.zeros((0, 3)))
        self.assertIsInstance(e.exception, imucal.InvalidArgumentError)
        with self.assertRaises(imucal.DegenerateError):
            imucal.SixPosition.from_means(np.zeros((6, 3)))
        # The binding's own argument checks raise the same class, with the plain message.
        with self.assertRaises(imucal.InvalidArgumentError) as e:
            imucal.Calibration().apply(np.zeros((3, 2)))
        self.assertRegex(str(e.exception), r"^samples must have shape \(n, 3\), not \(3, 2\)")
        with self.assertRaises(imucal.InvalidArgumentError):
            imucal.Recording("x.csv", np.zeros(1), mag=np.zeros((1, 3))).view()


class LoaderTest(unittest.TestCase):
    def test_a_wrong_library_path_is_an_import_error_naming_it(self):
        env = _env_without_library()
        env["IMUCAL_C_LIBRARY"] = "/nonexistent/libimucal_c.so"
        r = subprocess.run([sys.executable, "-c", "import imucal"], capture_output=True,
                           text=True, env=env, timeout=60)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("ImportError", r.stderr)
        self.assertIn("IMUCAL_C_LIBRARY=/nonexistent/libimucal_c.so", r.stderr)
        self.assertIn("IMUCAL_C_LIBRARY_BUNDLE", r.stderr)

    def test_not_libimucal_is_refused(self):
        env = _env_without_library()
        env["IMUCAL_C_LIBRARY"] = "libc.so.6"
        r = subprocess.run([sys.executable, "-c", "import imucal"], capture_output=True,
                           text=True, env=env, timeout=60)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("not libimucal_c", r.stderr)

    def test_the_loaded_library_is_reported(self):
        path = imucal.library_path()
        self.assertTrue(path and os.path.basename(path).startswith("libimucal_c.so"), path)
        self.assertTrue(os.path.isfile(path), path)

    @unittest.skipUnless(os.environ.get("IMUCAL_EXPECT_INSTALLED"), "not the installed package")
    def test_installed_package_uses_its_bundled_library(self):
        venv = os.path.realpath(os.environ["IMUCAL_EXPECT_INSTALLED"])
        pkg = os.path.dirname(os.path.realpath(imucal.__file__))
        self.assertTrue(pkg.startswith(venv + os.sep), pkg)
        self.assertEqual(os.path.realpath(imucal.library_path()),
                         os.path.join(pkg, "libimucal_c.so"))
        self.assertTrue(os.path.isfile(os.path.join(pkg, "py.typed")))
        self.assertIsNone(os.environ.get("IMUCAL_C_LIBRARY"))

    @unittest.skipUnless(os.environ.get("IMUCAL_SOURCE_DIR"), "no source tree (IMUCAL_SOURCE_DIR)")
    def test_old_import_path_still_works(self):
        old = os.path.join(os.environ["IMUCAL_SOURCE_DIR"], "examples", "python")
        env = os.environ.copy()
        env["PYTHONPATH"] = old
        code = ("import imucal, numpy as np\n"
                "print(imucal.__file__)\n"
                "print(imucal.Calibration(np.eye(3) * 2, [1, 1, 1]).apply([[2, 3, 4]]).tolist())\n"
                "from imucal import IoError, read_csv\n")
        with tempfile.TemporaryDirectory() as d:
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               env=env, cwd=d, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual(os.path.realpath(lines[0]),
                         os.path.realpath(os.path.join(old, "src", "imucal", "__init__.py")))
        self.assertEqual(lines[1], "[[2.0, 4.0, 6.0]]")


class DocumentationTest(unittest.TestCase):
    """Every public function, class, method and property has a docstring and type hints."""

    def _check_function(self, qual, f, problems, doc_ok=False):
        if not doc_ok and not (f.__doc__ or "").strip():
            problems.append(qual + ": no docstring")
        sig = inspect.signature(f)
        for name, p in sig.parameters.items():
            if name in ("self", "cls"):
                continue
            if p.annotation is inspect.Parameter.empty:
                problems.append("%s: parameter %s has no type hint" % (qual, name))
        if sig.return_annotation is inspect.Signature.empty:
            problems.append(qual + ": no return type hint")
        try:
            typing.get_type_hints(f)  # every hint names a type that exists
        except Exception as e:  # noqa: BLE001 (any failure to resolve is the finding)
            problems.append("%s: type hints do not resolve (%s)" % (qual, e))

    def test_public_api_is_documented_and_typed(self):
        problems = []
        checked = 0
        for name in imucal.__all__:
            obj = getattr(imucal, name)
            if inspect.isfunction(obj):
                self._check_function(name, obj, problems)
                checked += 1
            elif inspect.isclass(obj):
                if not (obj.__doc__ or "").strip():
                    problems.append(name + ": no docstring")
                for attr, member in vars(obj).items():
                    if attr.startswith("_") and attr != "__init__":
                        continue
                    if isinstance(member, (classmethod, staticmethod)):
                        member = member.__func__
                    if isinstance(member, property):
                        member = member.fget
                    if inspect.isfunction(member):
                        # A dataclass's generated __init__: its fields are documented (and
                        # typed) in the class's docstring.
                        doc_ok = attr == "__init__" and dataclasses.is_dataclass(obj)
                        self._check_function("%s.%s" % (name, attr), member, problems, doc_ok)
                        checked += 1
        self.assertEqual(problems, [])
        self.assertGreater(checked, 100)


def _write(path, text, newline_at_end=True):
    with open(path, "w", newline="") as f:
        f.write(text + ("\n" if newline_at_end else ""))


class CsvReaderTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def test_header_units_delimiters_and_line_ends(self):
        p = self.path("a.csv")
        _write(p, "\ufeff# logger v2\r\ntime_ms;Acc_X (g);acc_y (g);acc_z (g);temp;note\r\n"
                  "\r\n0;0.01;-0.02;1.0;25.5;x\r\n10;0.02;-0.01;0.99;25.6;y\r\n"
                  "# pause\r\n20;0.03;0.0;1.01;25.7;z\r\n")
        rec = imucal.read_csv(p)
        self.assertEqual(len(rec), 3)
        np.testing.assert_allclose(rec.t_s, [0.0, 0.01, 0.02])
        np.testing.assert_array_equal(rec.accel, [[0.01, -0.02, 1.0], [0.02, -0.01, 0.99],
                                                  [0.03, 0.0, 1.01]])
        self.assertEqual(rec.accel.dtype, np.float64)
        self.assertTrue(rec.accel.flags["C_CONTIGUOUS"])
        np.testing.assert_array_equal(rec.temp, [25.5, 25.6, 25.7])
        self.assertIsNone(rec.gyro)
        self.assertIsNone(rec.mag)
        self.assertEqual([c for _, c in rec.columns], ["t", "ax", "ay", "az", "temp", ""])
        self.assertEqual(rec.warnings, [])

    def test_whitespace_tab_millis_and_all_groups(self):
        p = self.path("b.txt")
        _write(p, "millis\tax\tay\taz\tgx\tgy\tgz\tmx\tmy\tmz\n"
                  "1000\t0\t0\t1\t0.1\t0.2\t0.3\t20\t-5\t40\n"
                  "1010\t0\t0\t1\t0.1\t0.2\t0.3\t20\t-5\t41\n")
        rec = imucal.read_csv(p)
        np.testing.assert_allclose(rec.t_s, [1.0, 1.01])
        np.testing.assert_array_equal(rec.gyro, [[0.1, 0.2, 0.3]] * 2)
        np.testing.assert_array_equal(rec.mag[:, 2], [40, 41])
        q = self.path("c.txt")
        _write(q, "t  ax   ay  az\n0   1  2  3\n0.5 4 5 6\n")
        np.testing.assert_array_equal(imucal.read_csv(q).accel, [[1, 2, 3], [4, 5, 6]])

    def test_headerless_with_columns_and_sample_rate(self):
        p = self.path("raw.csv")
        _write(p, "32768,32800,49152,9\n32770,32790,49150,9\n")
        rec = imucal.read_csv(p, columns=["ax", "ay", "az", "-"], sample_rate_hz=100)
        np.testing.assert_array_equal(rec.accel, [[32768, 32800, 49152], [32770, 32790, 49150]])
        np.testing.assert_allclose(rec.t_s, [0, 0.01])
        with self.assertRaisesRegex(imucal.ParseError, r"raw\.csv:1:1: no header row"):
            imucal.read_csv(p)
        with self.assertRaisesRegex(ValueError, r"columns\[1\]: unknown column name 'qq'"):
            imucal.read_csv(p, columns=["ax", "qq", "az", "-"], sample_rate_hz=100)

    def test_truncated_last_line_is_dropped_with_a_warning(self):
        p = self.path("cut.csv")
        _write(p, "t,ax,ay,az\n0,0,0,1\n0.01,0,0,1\n0.02,0,0.", newline_at_end=False)
        rec = imucal.read_csv(p)
        self.assertEqual(len(rec), 2)
        self.assertEqual(len(rec.warnings), 1)
        self.assertRegex(rec.warnings[0], r"cut\.csv:4: the last line has 3 of 4 fields")
        _write(p, "t,ax,ay,az\n0,0,0,1\n0.01,0,0,1\n0.02,0,0.")  # with a line end: an error
        with self.assertRaisesRegex(imucal.ParseError, r"cut\.csv:4:1: expected 4 fields"):
            imucal.read_csv(p)

    def test_errors_name_file_line_and_column(self):
        cases = [
            ("t,ax,ay,az\n0,0,0,1\n0.01,0,zz,1\n", r"e\.csv:3:8: ay: 'zz' is not a number"),
            ("t,ax,ay,az\n0,0,0,1\n0.01,0,nan,1\n", r"e\.csv:3:8: ay: 'nan' is not a finite"),
            ("t,ax,ay,az\n0,0,0,1\n0,0,0,1\n", r"e\.csv:3:1: time 0 does not increase"),
            ("t,ax,ay\n0,0,0\n", r"e\.csv:1:1: the accel columns are incomplete: ax, ay found, az"),
            ("ax,ay,az\n0,0,1\n", r"e\.csv:1:1: no time column"),
            ("t,foo,bar\n0,1,2\n", r"e\.csv:1:1: no sensor columns"),
            ("t,ax,ay,az\n", r"e\.csv:1:1: no data rows"),
            ("# only a comment\n", r"e\.csv:1:1: no data"),
            ("t,ax,ay,az,acc_x\n0,0,0,1,2\n", r"e\.csv:1:12: column 'acc_x' is a second ax"),
        ]
        for text, pattern in cases:
            p = self.path("e.csv")
            _write(p, text.rstrip("\n"))
            with self.subTest(text=text):
                with self.assertRaisesRegex(imucal.ParseError, pattern):
                    imucal.read_csv(p)
        with self.assertRaises(OSError) as e:
            imucal.read_csv(self.path("missing.csv"))
        self.assertIsInstance(e.exception, imucal.IoError)
        self.assertIn("missing.csv", str(e.exception))
        with self.assertRaises(imucal.InvalidArgumentError):
            imucal.read_csv(self.path("e.csv"), sample_rate_hz=-1)

    def test_canonical_names_match_the_cpp_reader(self):
        for header, canon, scale in [("Time (us)", "t", 1e-6), ("timestamp_ns", "t", 1e-9),
                                     ("micros", "t", 1e-6), ("ACC-X [m/s^2]", "ax", 1.0),
                                     ("gyro_z_dps", "gz", 1.0), ("mag.y (uT)", "my", 1.0),
                                     ("accel_x_m/s^2", "ax", 1.0), ("temperature", "temp", 1.0),
                                     ('"gyr_x"', "gx", 1.0), ("speed", "", 1.0)]:
            self.assertEqual(imucal.canonical_column(header), (canon, scale), header)

    def test_six_position_recording_read_and_calibrated(self):
        # Six poses held still with motion between them, as raw unsigned 16-bit counts
        # (zero at 32768, 16384 counts per g), written as a logger would.
        rng = np.random.default_rng(7)
        F_counts = 16384 * F
        zero = 32768 + 16384 * B
        t, rows = 0.0, []
        for k, u in enumerate(SIX):
            for _ in range(600):
                raw = F_counts @ u + zero + rng.normal(0, 8, 3)
                rows.append((t, *np.round(raw)))
                t += 0.01
            if k < 5:
                v0, v1 = u, SIX[k + 1]
                for i in range(150):
                    a = (i + 1) / 151
                    w = (1 - a) * v0 + a * v1 + math.sin(math.pi * a) * np.array([0.5, 0.6, 0.62])
                    raw = F_counts @ (w / np.linalg.norm(w)) + zero
                    rows.append((t, *np.round(raw)))
                    t += 0.01
        p = self.path("six.csv")
        with open(p, "w") as f:
            f.write("time_ms,acc_x,acc_y,acc_z\n")
            for r in rows:
                f.write("%d,%d,%d,%d\n" % (round(r[0] * 1000), r[1], r[2], r[3]))
        rec = imucal.read_csv(p)
        self.assertEqual(len(rec), len(rows))
        fit = imucal.SixPosition.from_recording(rec.view(), input_gravity=16384.0)
        cal = fit.calibration()
        # Expected: S = (16384 F)^-1 (output in g), b = the zero offset; 600 samples of noise
        # sigma 8 counts give a mean good to ~0.3 counts.
        np.testing.assert_allclose(cal.b, zero, atol=2.0)
        np.testing.assert_allclose(cal.S, np.linalg.inv(F_counts), atol=2e-7)
        np.testing.assert_allclose(np.linalg.norm(cal.apply(rec.accel[:600]), axis=1), 1.0,
                                   atol=3e-3)

    @unittest.skipUnless(os.environ.get("IMUCAL_CLI"), "no imucal CLI (IMUCAL_CLI)")
    def test_simulated_recording_agrees_with_the_cli(self):
        cli = os.environ["IMUCAL_CLI"]
        sim = self.path("sim.csv")
        truth_file = self.path("truth.json")
        r = subprocess.run([cli, "simulate", "--procedure", "six-position", "--counts", "unsigned",
                            "--truth", truth_file, "-o", sim],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        rec = imucal.read_csv(sim)
        self.assertEqual(rec.warnings, [])
        self.assertGreater(rec.accel.min(), 20000)  # raw unsigned counts, zero at 32768
        # The simulator's truth is a two-block file (gyroscope with g_sensitivity and units).
        truth = imucal.load_calibration_file(truth_file)
        self.assertEqual(sorted(truth), ["accelerometer", "gyroscope"])
        self.assertEqual(truth["gyroscope"].g_sensitivity.shape, (3, 3))
        self.assertEqual((truth["accelerometer"].input_unit, truth["accelerometer"].output_unit),
                         ("counts", "g"))
        out = self.path("cli_cal.json")
        r = subprocess.run([cli, "calibrate", "--method", "six-position", "--input", sim,
                            "--output", out], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        cli_cal = imucal.Calibration.load(out)
        py_cal = imucal.SixPosition.from_recording(rec.view()).calibration()
        np.testing.assert_allclose(py_cal.S, cli_cal.S, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(py_cal.b, cli_cal.b, rtol=1e-9, atol=1e-9)
        T = truth["accelerometer"].calibration  # and both are near the truth (hand motion,
        self.assertLess(np.abs(py_cal.S - T.S).max() / np.abs(T.S).max(), 2e-3)  # noise)
        self.assertLess(np.abs(py_cal.b - T.b).max(), 5.0)  # counts


class LoggerFormatsTest(unittest.TestCase):
    """The ROS (rostopic echo -p) and PlotJuggler names in their SI units, %time in ns, a boot
    banner skipped with a warning naming skip_lines, a cut last line dropped with a warning:
    the rules of the C++ reader (src/io/recording_io.cpp, csv_stream.cpp), on files written by
    `imucal simulate --header ros|plotjuggler --banner --truncate-last` and by hand."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def test_ros_and_plotjuggler_names_with_their_si_units(self):
        for header, canon, unit in [
                ("field.linear_acceleration.x", "ax", "m/s^2"),
                ("field.angular_velocity.z", "gz", "rad/s"),
                ("field.magnetic_field.y", "my", "T"),
                ("/imu/linear_acceleration/y", "ay", "m/s^2"),
                ("/robot/imu_0/angular_velocity/x", "gx", "rad/s"),
                ("AcX", "ax", ""), ("GyZ", "gz", ""), ("Tmp", "temp", ""),
                ("acc_x_mps2", "ax", "m/s^2"), ("gx (deg/s)", "gx", "deg/s"),
                ("field.orientation.x", "", ""), ("field.header.frame_id", "", ""),
                ("mylinear_acceleration_x", "", "")]:
            self.assertEqual((imucal.canonical_column(header)[0], imucal.column_unit(header)),
                             (canon, unit), header)
        for header, scale in [("%time", 1e-9), ("field.header.stamp", 1e-9), ("__time", 1.0),
                              ("t", 1.0)]:
            self.assertEqual(imucal.canonical_column(header), ("t", scale), header)

    def test_rostopic_stamp_is_the_time_column_and_time_in_ns(self):
        p = self.path("ros.csv")
        _write(p, "%time,field.header.seq,field.header.stamp,field.header.frame_id,"
                  "field.angular_velocity.x,field.angular_velocity.y,field.angular_velocity.z,"
                  "field.linear_acceleration.x,field.linear_acceleration.y,"
                  "field.linear_acceleration.z\n"
                  "1766361600000400128,0,1766361600000000000,imu_link,0.01,0.02,0.03,0.1,0.2,9.8\n"
                  "1766361600010399744,1,1766361600010000000,imu_link,0.01,0.02,0.03,0.1,0.2,9.8\n")
        rec = imucal.read_csv(p)
        np.testing.assert_array_equal(rec.t_s, [1766361600.0, 1766361600.01])
        self.assertEqual([c for _, c in rec.columns],
                         ["", "", "t", "", "gx", "gy", "gz", "ax", "ay", "az"])
        self.assertEqual(rec.units, {"accel": "m/s^2", "gyro": "rad/s"})
        np.testing.assert_array_equal(rec.accel[0], [0.1, 0.2, 9.8])
        # a bare time name with epoch nanoseconds: the first timestamp says ns
        q = self.path("bare.csv")
        _write(q, "t,ax,ay,az\n1766361600000000000,0,0,1\n1766361600010000000,0,0,1\n")
        np.testing.assert_allclose(imucal.read_csv(q).t_s, [1766361600.0, 1766361600.01])
        self.assertEqual(imucal.read_csv(q).units, {})

    def test_banner_skipped_with_a_warning_naming_skip_lines(self):
        p = self.path("sketch.csv")
        _write(p, "Initializing I2C devices...\nTesting device connections...\n"
                  "MPU6050 connection successful\nmillis,AcX,AcY,AcZ,Tmp,GyX,GyY,GyZ\n"
                  "1234,16062,405,-486,-3920,-49,-133,-108\n"
                  "1244,16060,401,-480,-3921,-47,-131,-109\n")
        rec = imucal.read_csv(p)
        self.assertEqual(len(rec), 2)
        np.testing.assert_allclose(rec.t_s, [1.234, 1.244])
        np.testing.assert_array_equal(rec.gyro[1], [-47, -131, -109])
        np.testing.assert_array_equal(rec.temp, [-3920, -3921])
        self.assertEqual(len(rec.warnings), 1)
        self.assertRegex(rec.warnings[0], r"sketch\.csv:4: the header is on line 4; the 3 lines "
                         r"before it \(from line 1, 'Initializing I2C devices\.\.\.': a boot "
                         r"banner\?\) were skipped \(skip_lines=3 says so\)")
        self.assertEqual(imucal.read_csv(p, skip_lines=3).warnings, [])  # said: no warning
        np.testing.assert_array_equal(imucal.read_csv(p, skip_lines=3).accel, rec.accel)
        # headerless with columns: the first data row is found past the banner
        q = self.path("headerless.csv")
        _write(q, "MPU6050 connection successful\nready, go\n1000,1,2,3\n1010,4,5,6\n")
        rec = imucal.read_csv(q, columns=["t_ms", "ax", "ay", "az"])
        np.testing.assert_array_equal(rec.accel, [[1, 2, 3], [4, 5, 6]])
        self.assertRegex(rec.warnings[0], r"headerless\.csv:3: the first data row is on line 3; "
                         r"the 2 lines before it .*skip_lines=2")
        # no table in the next 32 lines: the error names the banner and the skip_lines
        r = self.path("unknown.csv")
        _write(r, "MPU6050 connection successful\nready\na,b,c\n1,2,3\n")
        with self.assertRaisesRegex(imucal.ParseError, r"unknown\.csv:1:1: no sensor columns.*"
                                    r"looks like a boot banner; if the table starts on line 3, "
                                    r"pass skip_lines=2"):
            imucal.read_csv(r)

    def test_cut_last_line_of_a_rostopic_file(self):
        p = self.path("cut.csv")
        _write(p, "%time,field.linear_acceleration.x,field.linear_acceleration.y,"
                  "field.linear_acceleration.z\n1000000000000000000,0,0,9.8\n"
                  "1000000000010000000,0,0,9.81\n1000000000020000000,0,9.", newline_at_end=False)
        rec = imucal.read_csv(p)
        self.assertEqual(len(rec), 2)
        self.assertRegex(rec.warnings[0], r"cut\.csv:4: the last line has 3 of 4 fields and no "
                         r"line end \(cut off mid-write\?\): dropped")
        _write(p, "%time,field.linear_acceleration.x,field.linear_acceleration.y,"
                  "field.linear_acceleration.z\n1000000000000000000,0,0,9.8\n"
                  "1000000000010000000,0,0,9.81\n1000000000020000000,0,9.\n")
        with self.assertRaisesRegex(imucal.ParseError, r"cut\.csv:4:1: expected 4 fields"):
            imucal.read_csv(p)  # with its line end it is not cut: an error

    @unittest.skipUnless(os.environ.get("IMUCAL_CLI"), "no imucal CLI (IMUCAL_CLI)")
    def test_simulated_ros_and_plotjuggler_files_read_as_the_cli_reads_them(self):
        cli = os.environ["IMUCAL_CLI"]

        def simulate(name, *args):
            out = self.path(name)
            r = subprocess.run([cli, "simulate", "--procedure", "six-position", "--sensor",
                                "ideal", "--seed", "2", "-o", out, *args], capture_output=True,
                               text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stderr)
            return out

        plain = imucal.read_csv(simulate("plain.csv"))  # t, ax, ... in g and deg/s
        for header in ("ros", "plotjuggler"):
            with self.subTest(header=header):
                path = simulate(header + ".csv", "--header", header, "--banner",
                                "--truncate-last")
                rec = imucal.read_csv(path)
                n = len(plain) - 1  # the cut last line is dropped
                self.assertEqual(len(rec), n)
                self.assertEqual(len(rec.warnings), 2, rec.warnings)
                self.assertRegex(rec.warnings[0], r"the header is on line 3; the 2 lines before "
                                 r"it .*skip_lines=2 says so")
                self.assertRegex(rec.warnings[1], r":%d: the last line has \d+ of \d+ fields "
                                 r"and no line end" % (len(plain) + 3))
                self.assertEqual(rec.units, {"accel": "m/s^2", "gyro": "rad/s"})
                # the same samples as the plain file, in SI units; time since 1970
                np.testing.assert_allclose(rec.accel, plain.accel[:n] * 9.80665, rtol=1e-12,
                                           atol=1e-12)
                np.testing.assert_allclose(rec.gyro, np.radians(plain.gyro[:n]), rtol=1e-12,
                                           atol=1e-12)
                np.testing.assert_allclose(rec.t_s - rec.t_s[0], plain.t_s[:n] - plain.t_s[0],
                                           atol=1e-6)
                self.assertGreater(rec.t_s[0], 1.7e9)
                # and what the C++ reader gives: the same count, means, extremes
                r = subprocess.run([cli, "stats", "--input", path, "--json"],
                                   capture_output=True, text=True, timeout=120)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertIn("were skipped (--skip-lines 2 says so)", r.stderr)
                block = json.loads(r.stdout)["blocks"][0]
                for group, data in (("accel", rec.accel), ("gyro", rec.gyro)):
                    self.assertEqual(block[group]["count"], n)
                    np.testing.assert_allclose(data.mean(axis=0), block[group]["mean"],
                                               rtol=1e-12, atol=1e-15)
                    np.testing.assert_array_equal(data.max(axis=0), block[group]["max"])


class CalibrationFileTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name
        self.acc = imucal.Calibration(np.linalg.inv(F), B)
        self.gyr = imucal.Calibration(np.diag([1 / 131.0, 1 / 130.5, 1 / 131.2]), [3.5, -2.25, 0.75])
        self.mag = imucal.Calibration(np.eye(3) * 0.15, [10.0, -20.0, 5.0])
        self.K = np.array([[0.01, 0.0, 0.002], [0.0, -0.02, 0.0], [0.001, 0.0, 0.005]])

    def tearDown(self):
        self.tmp.cleanup()

    def test_three_blocks_round_trip_through_the_c_library(self):
        p = os.path.join(self.d, "imu.json")
        imucal.save_calibration_file(
            p, accelerometer=imucal.CalibrationBlock(self.acc, 1.0, "six-position", "counts", "g"),
            gyroscope=imucal.CalibrationBlock(self.gyr, 1.0, "ferraris", "counts", "deg/s",
                                              g_sensitivity=self.K),
            magnetometer=imucal.CalibrationBlock(self.mag, 48.5, "ellipsoid", output_unit="uT"))
        for triad, cal in ((imucal.TRIAD_ACCELEROMETER, self.acc), (imucal.TRIAD_GYROSCOPE, self.gyr),
                           (imucal.TRIAD_MAGNETOMETER, self.mag)):
            back = imucal.Calibration.load(p, triad)  # the C reader: exact round trip
            np.testing.assert_array_equal(back.S, cal.S)
            np.testing.assert_array_equal(back.b, cal.b)
        blocks = imucal.load_calibration_file(p)
        self.assertEqual(sorted(blocks), ["accelerometer", "gyroscope", "magnetometer"])
        g = blocks["gyroscope"]
        self.assertEqual((g.method, g.input_unit, g.output_unit), ("ferraris", "counts", "deg/s"))
        np.testing.assert_array_equal(g.g_sensitivity, self.K)
        self.assertEqual(blocks["magnetometer"].gravity, 48.5)
        self.assertEqual(blocks["magnetometer"].input_unit, "")
        self.assertIsNone(blocks["accelerometer"].g_sensitivity)
        with open(p) as f:
            doc = json.load(f)
        self.assertEqual(list(doc), ["format", "version", "accelerometer", "gyroscope", "magnetometer"])
        self.assertEqual(doc["format"], "imucal-calibration")
        self.assertEqual(doc["accelerometer"]["units"], {"input": "counts", "output": "g"})

    @unittest.skipUnless(os.environ.get("IMUCAL_CLI"), "no imucal CLI (IMUCAL_CLI)")
    def test_the_cli_applies_every_block_of_the_file(self):
        p = os.path.join(self.d, "imu.json")
        imucal.save_calibration_file(p, accelerometer=self.acc, gyroscope=self.gyr)
        rec = os.path.join(self.d, "rec.csv")
        raw_a = SIX @ F.T + B
        raw_g = np.array([[131.0 + 3.5, -2.25, 0.75]] * 6)
        with open(rec, "w") as f:
            f.write("t,ax,ay,az,gx,gy,gz\n")
            for i in range(6):
                f.write("%r,%r,%r,%r,%r,%r,%r\n" % ((i * 0.01,) + tuple(raw_a[i]) + tuple(raw_g[i])))
        out = os.path.join(self.d, "out.csv")
        r = subprocess.run([os.environ["IMUCAL_CLI"], "apply", "--calibration", p, "--input", rec,
                            "--output", out], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        got = imucal.read_csv(out)
        np.testing.assert_allclose(got.accel, SIX, atol=1e-9)
        np.testing.assert_allclose(got.gyro, [[1.0, 0.0, 0.0]] * 6, atol=1e-9)

    def test_plain_calibrations_and_one_block(self):
        p = os.path.join(self.d, "mag.json")
        imucal.save_calibration_file(p, magnetometer=self.mag)
        blocks = imucal.load_calibration_file(p)
        self.assertEqual(list(blocks), ["magnetometer"])
        self.assertEqual((blocks["magnetometer"].gravity, blocks["magnetometer"].method), (1.0, ""))
        with self.assertRaises(imucal.OutOfRangeError):
            imucal.Calibration.load(p, imucal.TRIAD_ACCELEROMETER)
        c = os.path.join(self.d, "ref.csv")
        self.acc.save_csv(c)
        self.assertEqual(list(imucal.load_calibration_file(c)), ["accelerometer"])

    def test_refusals_leave_the_existing_file_untouched(self):
        p = os.path.join(self.d, "keep.json")
        imucal.save_calibration_file(p, accelerometer=self.acc)
        os.chmod(p, 0o640)
        with open(p, "rb") as f:
            before = f.read()
        bad = [
            (dict(), r"no block given"),
            (dict(gyroscope=imucal.CalibrationBlock(self.gyr, g_sensitivity=self.K)),
             r"g_sensitivity needs the accelerometer block"),
            (dict(accelerometer=self.acc,
                  gyroscope=imucal.CalibrationBlock(self.gyr, g_sensitivity=np.eye(2))),
             r"gyroscope\.g_sensitivity must be a 3x3"),
            (dict(accelerometer=imucal.CalibrationBlock(self.acc, g_sensitivity=self.K)),
             r"accelerometer\.g_sensitivity: only the gyroscope"),
            (dict(accelerometer=imucal.CalibrationBlock(self.acc, gravity=-1.0)), r"gravity"),
            (dict(accelerometer=imucal.CalibrationBlock(self.acc, gravity=float("nan"))), r"gravity"),
            (dict(accelerometer="cal.json"), r"accelerometer must be an imucal\.Calibration"),
        ]
        for kwargs, pattern in bad:
            with self.subTest(kwargs=kwargs):
                with self.assertRaisesRegex(imucal.InvalidArgumentError, pattern):
                    imucal.save_calibration_file(p, **kwargs)
                with open(p, "rb") as f:
                    self.assertEqual(f.read(), before)
        self.assertEqual(sorted(os.listdir(self.d)), ["keep.json"])  # no temporary left behind
        imucal.save_calibration_file(p, accelerometer=self.acc, magnetometer=self.mag)
        self.assertEqual(stat.S_IMODE(os.stat(p).st_mode), 0o640)  # replaced, mode kept
        with self.assertRaisesRegex(imucal.InvalidArgumentError, "is not a regular file"):
            imucal.save_calibration_file(self.d, accelerometer=self.acc)
        link = os.path.join(self.d, "link.json")
        os.symlink("keep.json", link)
        imucal.save_calibration_file(link, accelerometer=self.mag)  # replaces keep.json
        self.assertTrue(os.path.islink(link))
        np.testing.assert_array_equal(imucal.Calibration.load(p).S, self.mag.S)
        os.unlink(link)
        with self.assertRaises(OSError) as e:
            imucal.save_calibration_file(os.path.join(self.d, "no", "dir", "x.json"),
                                         accelerometer=self.acc)
        self.assertIsInstance(e.exception, imucal.IoError)
        self.assertIn("x.json", str(e.exception))


if __name__ == "__main__":
    unittest.main()
