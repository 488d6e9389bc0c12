"""Tests of the imucal package (examples/python/src/imucal) against the built libimucal_c, on
data simulated here with numpy: an affine sensor raw = F (g u) + b + noise in known poses, so
the expected calibration is S = F^-1 and b.
Run from this directory: IMUCAL_C_LIBRARY=.../libimucal_c.so PYTHONPATH=../src \
    python3 -m unittest test_imucal test_package
or against an installed package (no PYTHONPATH): python3 -m unittest test_imucal test_package
"""
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import imucal

F = np.array([[1.02, 0.01, -0.02], [0.005, 0.98, 0.015], [-0.01, 0.02, 1.01]])
B = np.array([0.03, -0.02, 0.05])
SIGMA = 0.002
SIX = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)


def reading(u, rng=None):
    r = F @ np.asarray(u, dtype=float) + B
    return r + (SIGMA * rng.standard_normal(3) if rng is not None else 0)


def recording(ups, still_s=6.0, turn_s=2.0, rate=100.0, seed=1):
    """Poses held still with turns between them: (t, accel, [(begin, end) per pose])."""
    rng = np.random.default_rng(seed)
    ns, nt = int(still_s * rate), int(turn_s * rate)
    acc, truth = [], []
    for k, u in enumerate(ups):
        truth.append((len(acc), len(acc) + ns))
        acc += [reading(u, rng) for _ in range(ns)]
        if k + 1 < len(ups):
            u0, u1 = np.asarray(u, float), np.asarray(ups[k + 1], float)
            w = np.array([0.48, 0.6, 0.64])
            w -= (w @ u0) * u0
            w /= np.linalg.norm(w)
            for i in range(nt):
                a = (i + 1) / (nt + 1)
                v = (1 - a) * u0 + a * u1 + math.sin(math.pi * a) * w
                acc.append(reading(v / np.linalg.norm(v), rng))
    accel = np.array(acc)
    return np.arange(len(accel)) / rate, accel, truth


def fourteen_directions():
    ups = [list(u) for u in SIX]
    for k in range(8):
        v = np.array([1 if k & 1 else -1, 1 if k & 2 else -1, 1 if k & 4 else -1], float)
        ups.append(list(v / np.linalg.norm(v)))
    return np.array(ups)


class CalibrationTest(unittest.TestCase):
    def setUp(self):
        self.cal = imucal.Calibration(np.linalg.inv(F), B)
        self.raw = np.array([reading(u) for u in SIX])

    def test_version(self):
        self.assertRegex(imucal.version(), r"^\d+\.\d+\.\d+$")

    def test_apply_aos_f64_f32_and_in_place_zero_copy(self):
        out = self.cal.apply(self.raw)
        np.testing.assert_allclose(out, SIX, atol=1e-12)
        f32 = self.raw.astype(np.float32)
        np.testing.assert_allclose(self.cal.apply(f32), SIX, atol=1e-6)
        self.assertEqual(self.cal.apply(f32).dtype, np.float32)
        buf = self.raw.copy()
        res = self.cal.apply(buf, out=buf)
        self.assertTrue(res is buf)  # written through the caller's buffer, no copy
        np.testing.assert_allclose(buf, SIX, atol=1e-12)
        np.testing.assert_allclose(self.cal.apply(self.raw[0]), SIX[0], atol=1e-12)

    def test_apply_soa(self):
        x, y, z = (np.ascontiguousarray(self.raw[:, i]) for i in range(3))
        ox, oy, oz = self.cal.apply_soa(x, y, z)
        np.testing.assert_allclose(np.stack([ox, oy, oz], axis=1), SIX, atol=1e-12)
        xf, yf, zf = (a.astype(np.float32) for a in (x, y, z))
        self.cal.apply_soa(xf, yf, zf, out=(xf, yf, zf))
        np.testing.assert_allclose(np.stack([xf, yf, zf], axis=1), SIX, atol=1e-6)

    def test_array_checks_name_the_argument(self):
        with self.assertRaisesRegex(ValueError, "samples has dtype complex128; expected numbers"):
            self.cal.apply(np.zeros((2, 3), dtype=np.complex128))
        with self.assertRaisesRegex(ValueError, "samples must have shape"):
            self.cal.apply(np.zeros((3, 2)))
        with self.assertRaisesRegex(ValueError, "out must be a C-contiguous array"):
            self.cal.apply(self.raw, out=np.zeros((6, 6))[:, ::2])
        with self.assertRaisesRegex(ValueError, "out overlaps samples"):
            buf = np.zeros((7, 3))
            self.cal.apply(buf[:6], out=buf[1:])
        with self.assertRaisesRegex(ValueError, "out has dtype float32"):
            self.cal.apply(self.raw, out=np.zeros((6, 3), dtype=np.float32))
        with self.assertRaisesRegex(ValueError, "z must have the shape"):
            self.cal.apply_soa(np.zeros(3), np.zeros(3), np.zeros(4))
        with self.assertRaises(imucal.ImucalError) as e:
            self.cal.apply(np.zeros((0, 3)))
        self.assertEqual(e.exception.status_name, "INVALID_ARGUMENT")
        self.assertIn("n is 0", e.exception.message)

    def test_save_load_json_csv(self):
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "cal.json")
            self.cal.save_json(p, gravity=1.0, method="test")
            back = imucal.Calibration.load(p)
            np.testing.assert_array_equal(back.S, self.cal.S)
            np.testing.assert_array_equal(back.b, self.cal.b)
            c = os.path.join(d, "cal.csv")
            self.cal.save_csv(c)
            np.testing.assert_allclose(imucal.Calibration.load(c).S, self.cal.S, rtol=1e-12)
            with self.assertRaises(imucal.ImucalError) as e:
                imucal.Calibration.load(p, imucal.TRIAD_GYROSCOPE)
            self.assertEqual(e.exception.status_name, "OUT_OF_RANGE")
            with open(os.path.join(d, "bad.json"), "w") as f:
                f.write('{"format": "imucal-calibration",\n "version": 1, "accelerometer": [}')
            with self.assertRaises(imucal.ImucalError) as e:
                imucal.Calibration.load(os.path.join(d, "bad.json"))
            self.assertEqual(e.exception.status_name, "PARSE")
            self.assertIn("bad.json:2:", e.exception.message)

    def test_forms_and_inverse(self):
        inv = self.cal.inverse()
        np.testing.assert_allclose(inv.apply(SIX.copy()), self.raw, atol=1e-12)
        T, k, b, Q = self.cal.to_imu_tk()
        np.testing.assert_allclose(Q @ T @ np.diag(k), self.cal.S, atol=1e-12)
        R, k2, b2 = self.cal.to_ferraris()
        back = imucal.Calibration.from_ferraris(R, k2, b2)
        np.testing.assert_allclose(back.S, self.cal.S, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(R, axis=1), 1, atol=1e-12)

    def test_stats_tilt_gram_schmidt(self):
        st = imucal.block_stats(np.array([[5.0, 5, 5], [1, 2, 3]]))
        self.assertEqual(st["count"], 2)
        self.assertAlmostEqual(st["std"][0], math.sqrt(8.0))
        t = imucal.tilt([0, math.sin(0.1), math.cos(0.1)])
        self.assertAlmostEqual(t["roll_rad"], 0.1)
        self.assertAlmostEqual(imucal.inclination_between([1, 0, 0], [0, 1, 0]), math.pi / 2)
        means = np.array([reading(u) for u in SIX[[0, 2, 4]]])
        cal, info = imucal.gram_schmidt(means, bias=B)
        calibrated = cal.apply(means.copy())
        np.testing.assert_allclose(np.linalg.norm(calibrated, axis=1), 1, atol=1e-12)
        self.assertEqual(info["mounting_rotation"].shape, (9,))
        np.testing.assert_allclose(imucal.bias_six_position(np.array([reading(u) for u in SIX])), B, atol=1e-15)


class MethodsTest(unittest.TestCase):
    def test_still_detection(self):
        t, a, truth = recording(SIX)
        det = imucal.StillDetection(imucal.RecordingView(t, a))
        self.assertEqual(det.summary["interval_count"], 6)
        self.assertEqual(det.summary["window_samples"], 50)
        for iv, (b, e) in zip(det.intervals, truth):
            self.assertGreaterEqual(iv["begin"], b)
            self.assertLessEqual(iv["end"], e)
            self.assertLessEqual(e - iv["end"] + iv["begin"] - b, 100)
        with self.assertRaises(imucal.ImucalError) as ex:
            imucal.StillDetection(imucal.RecordingView(t, a), window_s=float("nan"))
        self.assertIn("window_s", ex.exception.message)
        with self.assertRaisesRegex(ValueError, "accel has 5 samples"):
            imucal.RecordingView(t, a[:5])
        with self.assertRaisesRegex(TypeError, "unknown still option 'windows'"):
            imucal.StillDetection(imucal.RecordingView(t, a), windows=1)

    def test_ferraris_gyroscope(self):
        # Six still poses, then a 360 deg turn about each axis with that axis up; the gyro
        # reads raw = G omega + bg (omega in rad/s), so the calibration is S_g = G^-1.
        rng = np.random.default_rng(5)
        G = np.array([[131.0, 1.2, -0.8], [0.5, 128.0, 2.0], [-1.5, 0.7, 133.0]]) * 180 / math.pi
        bg = np.array([20.0, -35.0, 12.0])
        rate, n_turn = 100.0, 400
        acc, gyr, sections = [], [], {}
        def still(u, n):
            for _ in range(n):
                acc.append(reading(u, rng))
                gyr.append(bg + 2.0 * rng.standard_normal(3))
        for name, u in zip(imucal.FERRARIS_SECTIONS[:6], SIX):
            sections[name] = (len(acc), len(acc) + 300)
            still(u, 300)
        for axis in range(3):
            u = np.eye(3)[axis]
            still(u, 200)
            begin = len(acc)
            for j in range(n_turn):
                tau = (j + 1) / (n_turn + 1)
                w = 2 * math.pi * 30 * tau ** 2 * (1 - tau) ** 2 / ((n_turn + 1) / rate)
                acc.append(reading(u, rng))
                gyr.append(G @ (w * u) + bg + 2.0 * rng.standard_normal(3))
            sections[imucal.FERRARIS_SECTIONS[6 + axis]] = (begin - 10, len(acc) + 10)
            still(u, 200)
        t = np.arange(len(acc)) / rate
        rec = imucal.RecordingView(t, np.array(acc), np.array(gyr))
        with imucal.Ferraris(rec, sections=sections) as f:
            info = f.info
            S = info["gyro_S"].reshape(3, 3)
            self.assertLess(np.abs(S - np.linalg.inv(G)).max(), 1e-3 * np.abs(np.linalg.inv(G)).max())
            np.testing.assert_allclose(info["gyro_bias"], bg, atol=0.5)
            self.assertEqual(info["gyro_output_unit"], 0)
            self.assertEqual(info["sections"]["y_rot"], sections["y_rot"])
            with f.gyro_calibration() as c:
                np.testing.assert_array_equal(c.S, S)
            with f.accel_calibration() as a:
                acal = a.apply(np.array(acc[100]))
            w = f.apply_gyro(gyr[100], acal)
            self.assertLess(np.abs(w).max(), 0.01)  # still: about zero rad/s
            self.assertEqual(f.warnings, [])
        # The same session turned the other way is named as such.
        with self.assertRaisesRegex(imucal.ImucalError, "x_rot section .* opposite way"):
            imucal.Ferraris(rec, sections=sections, rotation_angle_rad=-2 * math.pi)
        with self.assertRaisesRegex(ValueError, "missing \\['z_rot'\\]"):
            imucal.Ferraris(rec, sections={k: v for k, v in sections.items() if k != "z_rot"})
        with self.assertRaisesRegex(TypeError, "unknown ferraris option 'angle'"):
            imucal.Ferraris(rec, sections=sections, angle=1.0)
        path = os.path.join(tempfile.mkdtemp(), "list.json")
        with open(path, "w") as fh:
            fh.write('{' + ','.join('"%s": {"start": %d, "end": %d}' % (k, b, e) for k, (b, e) in sections.items()) + '}')
        self.assertEqual(imucal.load_ferraris_sections(path), sections)

    def test_imu_multi_position(self):
        # An ideal accelerometer (g) and a gyro raw = G omega + bg, held still in 16 poses and
        # turned between them about x, y, z in turn (sin^2 rate profile).
        rng = np.random.default_rng(9)
        G = np.array([[1.03, 0.01, -0.02], [0.0, 0.98, 0.015], [0.01, -0.01, 1.01]]) * 500.0
        bg = np.array([3.0, -2.0, 1.0])
        rate, ns, nm = 100.0, 200, 200
        R = np.eye(3)
        acc, gyr = [], []
        for k in range(16):
            axis = k % 3
            angle = math.radians(60 + 10 * (k % 4))
            for i in range(ns + (nm if k < 15 else 0)):
                w = 0.0
                if i >= ns:
                    sn = math.sin(math.pi * (i - ns + 1) / (nm + 1))
                    w = 2 * sn * sn * angle / ((nm + 1) / rate)
                    c, s_ = math.cos(w / rate), math.sin(w / rate)
                    a, b = (axis + 1) % 3, (axis + 2) % 3
                    Ra, Rb = R[:, a].copy(), R[:, b].copy()
                    R[:, a], R[:, b] = c * Ra + s_ * Rb, -s_ * Ra + c * Rb
                acc.append(R[2, :] + 0.002 * rng.standard_normal(3))
                om = np.zeros(3)
                om[axis] = w
                gyr.append(G @ om + bg + 0.5 * rng.standard_normal(3))
        t = np.arange(len(acc)) / rate
        rec = imucal.RecordingView(t, np.array(acc), np.array(gyr))
        with imucal.ImuMultiPosition(rec) as m:
            info = m.info
            self.assertEqual(info["transitions_used"], 15)
            with m.gyro_calibration() as g:
                S = g.S
            with m.accel_calibration() as a:
                Sa = a.S
            # the gyro in the accelerometer's output frame: Sa (~identity) G^-1
            want = Sa @ np.linalg.inv(G)
            self.assertLess(np.abs(S - want).max(), 2e-3 * np.abs(want).max())
            self.assertIsNotNone(info["g_sensitivity"])
            self.assertEqual(len(m.transitions), 15)
            self.assertGreater(m.transitions[0]["rotation_deg"], 50)
        with self.assertRaisesRegex(TypeError, "unknown gyro multi-position option 'scale'"):
            imucal.ImuMultiPosition(rec, gyro={"scale": 1})
        with self.assertRaisesRegex(imucal.ImucalError, "gyro"):
            imucal.ImuMultiPosition(imucal.RecordingView(t, np.array(acc)))

    def test_six_position_means_and_recording(self):
        six = imucal.SixPosition.from_means(np.array([reading(u) for u in SIX]))
        np.testing.assert_allclose(six.calibration().S, np.linalg.inv(F), atol=1e-12)
        np.testing.assert_allclose(six.calibration(least_squares=True).b, B, atol=1e-12)
        np.testing.assert_allclose(six.info["forward"].reshape(3, 3), F, atol=1e-12)
        t, a, truth = recording(SIX)
        run = imucal.SixPosition.from_recording(imucal.RecordingView(t, a))
        info = run.info
        self.assertEqual(info["from_recording"], 1)
        np.testing.assert_allclose(run.calibration().S, np.linalg.inv(F), atol=1e-3)
        np.testing.assert_allclose(run.calibration().b, B, atol=1e-3)
        self.assertIsInstance(run.warnings, list)
        with self.assertRaises(imucal.ImucalError) as ex:
            imucal.SixPosition.from_recording(imucal.RecordingView(t[:truth[2][1]], a[:truth[2][1]]))
        self.assertEqual(ex.exception.status_name, "DEGENERATE")

    def test_multi_position(self):
        ups = fourteen_directions()
        means = np.array([reading(u) for u in ups])
        mp = imucal.MultiPosition.from_means(means)
        S = mp.calibration().S
        np.testing.assert_allclose(S.T @ S, np.linalg.inv(F).T @ np.linalg.inv(F), atol=1e-9)
        np.testing.assert_allclose(mp.calibration().b, B, atol=1e-9)
        self.assertEqual(mp.info["pose_count"], 14)
        self.assertEqual(mp.info["covariance"].shape, (9, 9))
        u = imucal.MultiPosition.from_means(means, counts=[300] * 14, weighting="uniform")
        self.assertEqual(u.info["solver_runs"], 1)
        t, a, _ = recording(ups, still_s=4.0)
        rec = imucal.MultiPosition.from_recording(imucal.RecordingView(t, a))
        info = rec.info
        self.assertEqual(info["still_intervals"], 14)
        np.testing.assert_allclose(rec.calibration().b, B, atol=5 * info["bias_sigma"].max() + 1e-6)
        with self.assertRaises(imucal.ImucalError) as ex:
            imucal.MultiPosition.from_means(means[:8])
        self.assertEqual(ex.exception.status_name, "DEGENERATE")

    def test_ellipsoid_magnetometer(self):
        A = np.array([[1.1, 0.05, 0.02], [0.05, 0.9, -0.03], [0.02, -0.03, 1.0]])
        hard = np.array([12.0, -7, 20])
        n = 300
        z = 1 - (2 * np.arange(n) + 1) / n
        phi = 2.399963229728653 * np.arange(n)
        u = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], axis=1)
        h = 50 * u @ A.T + hard + 0.05 * np.random.default_rng(3).standard_normal((n, 3))
        fit = imucal.Ellipsoid(h, preset="calibrate3", target=50.0)
        info = fit.info
        np.testing.assert_allclose(info["center"], hard, atol=0.05)
        np.testing.assert_allclose(info["a_inv"].reshape(3, 3), np.linalg.inv(A), atol=3e-3)
        self.assertGreater(info["coverage"]["cell_fraction"], 0.9)
        cal = fit.calibration()
        np.testing.assert_allclose(np.linalg.norm(cal.apply(h), axis=1), 50, atol=0.3)
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "mag.json")
            cal.save_json(p, imucal.TRIAD_MAGNETOMETER, gravity=50.0, method="ellipsoid")
            np.testing.assert_array_equal(imucal.Calibration.load(p, imucal.TRIAD_MAGNETOMETER).S, cal.S)
        h2 = h.copy()
        h2[[10, 100, 200]] *= 3
        mag = imucal.Ellipsoid(h2, preset="magneto", reject_sigma=2.0)
        self.assertTrue({10, 100, 200} <= set(mag.rejected))
        bad = h.copy()
        bad[12, 0] = np.nan
        with self.assertRaises(imucal.ImucalError) as ex:
            imucal.Ellipsoid(bad)
        self.assertEqual(ex.exception.status_name, "INVALID_ARGUMENT")
        self.assertIn("12", ex.exception.message)


class MonitorPlacementTest(unittest.TestCase):
    def test_pose_monitor(self):
        d10 = math.radians(10)
        up = np.array([0, math.sin(d10), math.cos(d10)])
        rng = np.random.default_rng(5)
        m = imucal.PoseMonitor(sample_rate_hz=100.0)
        self.assertGreaterEqual(m.capacity, 100)
        a = up + 0.002 * rng.standard_normal((150, 3))
        fb = m.push_batch(None, a)
        self.assertTrue(fb["still"] and fb["window_full"])
        self.assertAlmostEqual(fb["angle_rad"], d10, delta=math.radians(0.2))
        self.assertEqual(fb["correction"]["axis_words"], "tilt about +x")
        self.assertFalse(fb["placed_ok"])
        with self.assertRaises(imucal.ImucalError) as ex:
            m.push(0.0, [np.nan, 0, 1])
        self.assertEqual(ex.exception.status_name, "INVALID_ARGUMENT")
        self.assertEqual(m.feedback["rejected_samples"], 1)
        m.reset()
        self.assertEqual(m.feedback["window_samples"], 0)
        # the calibration is applied inside the monitor
        cal = imucal.Calibration(np.linalg.inv(F), B)
        mc = imucal.PoseMonitor(accel_calibration=cal, sample_rate_hz=100.0, required_up=up)
        raw = np.array([reading(up, rng) for _ in range(120)])
        for s in raw:
            fb = mc.push(0.0, s)
        self.assertTrue(fb["placed_ok"])
        self.assertLess(fb["angle_rad"], math.radians(0.2))
        mm = imucal.PoseMonitor(units=(9.80665, math.pi / 180), sample_rate_hz=100.0)
        self.assertAlmostEqual(mm.push_batch(None, 9.80665 * (up + 0.0 * raw))["magnitude"], 9.80665)

    def test_placement(self):
        model = ('{"format": "imucal-placement", "version": 1, "default_tolerance_deg": 5,\n'
                 ' "sensors": {"thigh": {"up": [1, 0, 0]}, "shank": {"up": [1, 0, 0]}},\n'
                 ' "joints": {"knee": {"sensors": ["thigh", "shank"], "tolerance_deg": 3}}}\n')
        p = imucal.Placement.parse(model, "model.json")
        self.assertEqual(p.sensors, ["thigh", "shank"])
        self.assertEqual(p.joints, ["knee"])
        m = imucal.PoseMonitor(sample_rate_hz=100.0, required_up=[1, 0, 0])
        m.push_batch(None, np.tile([1.0, 0, 0], (120, 1)))
        p.set_monitor("thigh", m)
        d8 = math.radians(8)
        p.set_reading("shank", [math.cos(d8), math.sin(d8), 0])
        rep = p.check()
        self.assertFalse(rep["pass"])
        self.assertEqual(rep["sensors"][0]["status_name"], "ok")
        self.assertEqual(rep["sensors"][1]["status_name"], "out of tolerance")
        self.assertAlmostEqual(rep["joints"][0]["inclination_rad"], d8, places=9)
        self.assertEqual(rep["joints"][0]["status_name"], "out of tolerance")
        p.set_reading("shank", [1, 0, 0])
        p.set_reading("arm", [1, 0, 0])
        rep = p.check()
        self.assertEqual(rep["unknown"], ["arm"])
        self.assertFalse(rep["pass"])
        p.clear_readings()
        p.set_reading("thigh", [1, 0, 0], still=False)
        rep = p.check()
        self.assertEqual((rep["missing"], rep["moving"]), (["shank"], ["thigh"]))
        self.assertTrue(rep["text"].startswith("FAIL"))
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "m.json")
            with open(path, "w") as f:
                f.write(model)
            q = imucal.Placement.load(path, allow_unknown_sensors=True)
            for s in ("thigh", "shank", "arm"):
                q.set_reading(s, [1, 0, 0])
            self.assertTrue(q.check()["pass"])
            with open(path, "w") as f:
                f.write(model.replace("[1, 0, 0]}, \"shank\"", "[1, 0]}, \"shank\""))
            with self.assertRaises(imucal.ImucalError) as ex:
                imucal.Placement.load(path)
            self.assertEqual(ex.exception.status_name, "PARSE")
            self.assertIn("m.json:2:", ex.exception.message)
        c = imucal.pose_correction([0, math.sin(0.1), math.cos(0.1)], [0, 0, 1])
        self.assertAlmostEqual(c["angle_rad"], 0.1)
        np.testing.assert_array_equal(imucal.canonical_up(3), [0, -1, 0])


class SessionTest(unittest.TestCase):
    def test_six_position_session(self):
        t, a, _ = recording(SIX, still_s=8.0)
        ses = imucal.Session("six-position")
        self.assertEqual(ses.status["required_count"], 6)
        with self.assertRaises(imucal.ImucalError) as ex:
            ses.calibration()
        self.assertEqual(ex.exception.status_name, "OUT_OF_RANGE")
        events = []
        for i in range(len(t)):
            state = ses.push(t[i], a[i])
            events += ses.events()
        kinds = [e["kind_name"] for e in events]
        self.assertEqual(state, "done")
        self.assertEqual(kinds.count("captured"), 6)
        self.assertEqual(kinds.count("done"), 1)
        self.assertEqual(events[0]["state_name"], "waiting")
        self.assertTrue(all(isinstance(e["message"], str) and e["message"] for e in events))
        cal = ses.calibration()
        np.testing.assert_allclose(cal.S, np.linalg.inv(F), atol=1.5e-3)
        np.testing.assert_allclose(cal.b, B, atol=1e-3)
        self.assertEqual(ses.status["missing"], "")
        ses.redo(0)
        self.assertEqual(ses.status["captured_count"], 5)
        ses.cancel()
        self.assertEqual(ses.status["state_name"], "cancelled")
        with self.assertRaisesRegex(ValueError, "method must be one of"):
            imucal.Session("ellipsoid")
        with self.assertRaises(imucal.ImucalError) as ex:
            imucal.Session(still_time_s=-1.0)
        self.assertIn("still_time_s", ex.exception.message)



U64, U32 = 2.0 ** -53, 2.0 ** -24


def stream_bound(S, b, x, is_float):
    """The bound of imucal.h (IMUCAL_STREAM_KAPPA) against Calibration.apply, per component:
    kappa u M + coefficient rounding, plus the reference's own error (4 u_d sum |S| (|x|+|b|))."""
    aS = np.abs(S)
    sx = np.abs(x[:, None, :] * S[None, :, :]).sum(axis=2)  # sum_k |S_rk x_k|
    c = aS @ np.abs(b)  # >= |S b|
    ref = 4 * U64 * ((np.abs(x) + np.abs(b)) @ aS.T)
    if is_float:
        return (imucal.STREAM_KAPPA + 1) * U32 * (sx + c) * (1 + 1e-6) + ref
    return (imucal.STREAM_KAPPA * U64 * (sx + c) + U64 * c) * (1 + 1e-9) + ref


class StreamApplierTest(unittest.TestCase):
    SENSORS = 17

    def setUp(self):
        rng = np.random.default_rng(7)
        self.truth, self.cals = [], []
        for j in range(self.SENSORS):
            scale, full = (1 / 16384, 16384.0) if j % 2 else (1.0, 1.0)
            S = scale * (np.eye(3) + 0.06 * (rng.random((3, 3)) - 0.5))
            b = full * 0.1 * (rng.random(3) - 0.5)
            self.truth.append((S, b))
            self.cals.append(imucal.Calibration(S, b))
        self.raw = [(16384.0 if j % 2 else 1.0) * 2.4 * (rng.random((41, 3)) - 0.5)
                    for j in range(self.SENSORS)]
        self.levels = [imucal.SIMD_PORTABLE] + [
            level for level in (imucal.SIMD_AVX2, imucal.SIMD_AVX512)
            if imucal.simd_level_supported(level)]

    def make(self, simd=imucal.SIMD_AUTOMATIC, **kw):
        sa = imucal.StreamApplier(self.SENSORS, simd=simd, **kw)
        for j, cal in enumerate(self.cals):
            sa.set_calibration(j, imucal.TRIAD_ACCELEROMETER, cal)
        return sa

    def test_levels_and_options(self):
        self.assertEqual(imucal.simd_level_name(imucal.SIMD_PORTABLE), "portable")
        self.assertEqual(imucal.simd_level_name(7), "?")
        self.assertTrue(imucal.simd_level_supported(imucal.simd_level_best()))
        sa = self.make()
        self.assertEqual(sa.sensor_count, self.SENSORS)
        self.assertEqual(sa.simd_level, imucal.simd_level_best())
        self.assertEqual(sa.simd_name, imucal.simd_level_name(imucal.simd_level_best()))
        o = imucal.StreamApplier(2, non_finite=imucal.NON_FINITE_REPLACE, replacement=2.5,
                                 simd=imucal.SIMD_PORTABLE, streaming_store_bytes=0).options
        self.assertEqual(o, {"non_finite": 1, "replacement": 2.5, "simd": imucal.SIMD_PORTABLE,
                             "streaming_store_bytes": 0})
        with self.assertRaises(imucal.ImucalError) as e:
            imucal.StreamApplier(0)
        self.assertEqual(e.exception.status_name, "INVALID_ARGUMENT")
        self.assertIn("sensor_count is 0", e.exception.message)
        with self.assertRaises(imucal.ImucalError) as e:
            imucal.StreamApplier(2, replacement=float("nan"))
        self.assertIn("replacement is not finite", e.exception.message)

    def test_apply_equals_calibration_apply_within_the_bound(self):
        for level in self.levels:
            sa = self.make(level)
            for j in range(self.SENSORS):
                S, b = self.truth[j]
                x = self.raw[j]
                ref = self.cals[j].apply(x)
                y = sa.apply(j, imucal.TRIAD_ACCELEROMETER, x)
                self.assertEqual(y.dtype, np.float64)
                self.assertTrue(np.all(np.abs(y - ref) <= stream_bound(S, b, x, False)), (level, j))
                xf = x.astype(np.float32)
                yf = sa.apply(j, imucal.TRIAD_ACCELEROMETER, xf)
                self.assertEqual(yf.dtype, np.float32)
                xd = xf.astype(np.float64)
                err = np.abs(yf.astype(np.float64) - self.cals[j].apply(xd))
                self.assertTrue(np.all(err <= stream_bound(S, b, xd, True)), (level, j))
                # one sample, as in the batch (same kernel: equal as numbers)
                np.testing.assert_array_equal(sa.apply(j, imucal.TRIAD_ACCELEROMETER, x[5]), y[5])
                np.testing.assert_array_equal(sa.apply(j, imucal.TRIAD_ACCELEROMETER, xf[5]), yf[5])

    def test_layouts_agree_and_in_place_is_zero_copy(self):
        acc = imucal.TRIAD_ACCELEROMETER
        for level in self.levels:
            sa = self.make(level)
            for dtype in (np.float64, np.float32):
                raws = [r.astype(dtype) for r in self.raw]
                aos = [sa.apply(j, acc, r) for j, r in enumerate(raws)]
                # in place: written through the caller's buffer
                buf = raws[3].copy()
                res = sa.apply(3, acc, buf, out=buf)
                self.assertTrue(res is buf)
                np.testing.assert_array_equal(buf, aos[3])
                # SoA, in place
                x, y, z = (np.ascontiguousarray(raws[4][:, i]) for i in range(3))
                ox, oy, oz = sa.apply_soa(4, acc, x, y, z)
                np.testing.assert_array_equal(np.stack([ox, oy, oz], axis=1), aos[4])
                r = sa.apply_soa(4, acc, x, y, z, out=(x, y, z))
                self.assertTrue(r[0] is x and r[2] is z)
                np.testing.assert_array_equal(np.stack([x, y, z], axis=1), aos[4])
                # records t, x, y, z, temperature: only x, y, z change
                rec = np.column_stack([np.arange(41.0), raws[5], np.full(41, 25.0)]).astype(dtype)
                out = sa.apply_records(5, acc, rec, column=1)
                np.testing.assert_array_equal(out[:, 1:4], aos[5])
                np.testing.assert_array_equal(out[:, [0, 4]], rec[:, [0, 4]])
                self.assertTrue(sa.apply_records(5, acc, rec, column=1, out=rec) is rec)
                np.testing.assert_array_equal(rec, out)
                # frames of the 17 sensors
                frames = np.ascontiguousarray(np.stack(raws, axis=1))  # (41, 17, 3)
                fo = sa.apply_frames(acc, frames)
                np.testing.assert_array_equal(fo, np.stack(aos, axis=1))
                self.assertTrue(sa.apply_frames(acc, frames, out=frames) is frames)
                np.testing.assert_array_equal(frames, fo)

    def test_calibrations_set_replace_clear(self):
        sa = imucal.StreamApplier(3)
        acc, mag = imucal.TRIAD_ACCELEROMETER, imucal.TRIAD_MAGNETOMETER
        sa.set_calibration(1, mag, self.cals[0])
        first = sa.apply(1, mag, self.raw[0])
        sa.set_calibration(1, mag, self.cals[2])
        got = sa.calibration(1, mag)
        np.testing.assert_array_equal(got.S, self.truth[2][0])
        np.testing.assert_array_equal(got.b, self.truth[2][1])
        second = sa.apply(1, mag, self.raw[0])
        self.assertFalse(np.array_equal(first, second))
        S, b = self.truth[2]
        self.assertTrue(np.all(np.abs(second - self.cals[2].apply(self.raw[0]))
                               <= stream_bound(S, b, self.raw[0], False)))
        sa.clear_calibration(1, mag)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.apply(1, mag, self.raw[0])
        self.assertEqual(e.exception.status_name, "OUT_OF_RANGE")
        self.assertIn("sensor 1 has no magnetometer calibration", e.exception.message)
        with self.assertRaises(imucal.ImucalError):
            sa.calibration(1, mag)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.set_calibration(3, acc, self.cals[0])
        self.assertIn("sensor index 3", e.exception.message)

    def test_non_finite_replace_and_propagate(self):
        acc = imucal.TRIAD_ACCELEROMETER
        for policy in (imucal.NON_FINITE_PROPAGATE, imucal.NON_FINITE_REPLACE):
            sa = self.make(non_finite=policy, replacement=-7.5)
            clean = sa.apply(2, acc, self.raw[2])
            x = self.raw[2].copy()
            x[3, 1], x[20, 0] = np.nan, np.inf
            y = sa.apply(2, acc, x)
            bad = [3, 20]
            if policy == imucal.NON_FINITE_REPLACE:
                np.testing.assert_array_equal(y[bad], np.full((2, 3), -7.5))
            else:
                self.assertFalse(np.isfinite(y[bad]).any())
            good = np.setdiff1d(np.arange(len(x)), bad)
            np.testing.assert_array_equal(y[good], clean[good])
            xf = self.raw[2].astype(np.float32)
            xf[7, 2] = np.nan
            yf = sa.apply(2, acc, xf, out=xf)
            if policy == imucal.NON_FINITE_REPLACE:
                np.testing.assert_array_equal(yf[7], np.float32(-7.5))
            self.assertEqual(sa.non_finite_count(2, acc), 3)
            self.assertEqual(sa.non_finite_count(2), 3)
            self.assertEqual(sa.non_finite_count(1), 0)
            sa.reset_non_finite_counts()
            self.assertEqual(sa.non_finite_count(2), 0)

    def test_wrong_arrays_and_indices_raise_with_the_message(self):
        sa = self.make()
        acc = imucal.TRIAD_ACCELEROMETER
        with self.assertRaisesRegex(ValueError, "samples has dtype bool; expected numbers"):
            sa.apply(0, acc, np.zeros((2, 3), dtype=bool))
        with self.assertRaisesRegex(ValueError, r"samples must have shape \(n, 3\)"):
            sa.apply(0, acc, np.zeros((3, 2)))
        with self.assertRaisesRegex(ValueError, "out has dtype int64; samples have float64 "
                                                r"\(converted from int64\)"):
            counts = np.zeros((2, 3), dtype=np.int64)
            sa.apply(0, acc, counts, out=counts)
        with self.assertRaisesRegex(ValueError, "out has dtype float32; samples have float64"):
            sa.apply(0, acc, np.zeros((2, 3)), out=np.zeros((2, 3), dtype=np.float32))
        with self.assertRaisesRegex(ValueError, "out overlaps"):
            buf = np.zeros((4, 3))
            sa.apply(0, acc, buf[:3], out=buf[1:])
        with self.assertRaisesRegex(ValueError, r"frames must have shape \(n_frames, 17, 3\)"):
            sa.apply_frames(acc, np.zeros((2, 16, 3)))
        with self.assertRaisesRegex(ValueError, "z must have the shape and dtype of x"):
            sa.apply_soa(0, acc, np.zeros(3), np.zeros(3), np.zeros(3, dtype=np.float32))
        with self.assertRaisesRegex(ValueError, "column 3"):
            sa.apply_records(0, acc, np.zeros((2, 5)), column=3)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.apply(17, acc, self.raw[0])
        self.assertEqual(e.exception.status_name, "OUT_OF_RANGE")
        self.assertIn("sensor index 17", e.exception.message)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.apply(0, imucal.TRIAD_GYROSCOPE, self.raw[0])
        self.assertIn("no gyroscope calibration", e.exception.message)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.apply(0, 5, self.raw[0])
        self.assertIn("triad 5", e.exception.message)
        with self.assertRaises(imucal.ImucalError) as e:
            sa.apply(0, acc, np.zeros((0, 3)))
        self.assertEqual(e.exception.status_name, "INVALID_ARGUMENT")
        self.assertIn("n is 0", e.exception.message)


def _read_only(a):
    a = np.array(a)
    a.flags.writeable = False
    return a


class ArrayInputOutputTest(unittest.TestCase):
    """Issue 14 item 17: outputs must be writeable (the library used to write into read-only
    arrays: a read-only np.memmap as out= killed the interpreter with SIGSEGV), and inputs of
    other numeric dtypes or layouts are converted (a copy), not refused."""

    def setUp(self):
        self.cal = imucal.Calibration(np.linalg.inv(F), B)
        rng = np.random.default_rng(11)
        # Raw 16-bit counts of an accelerometer at 4096 counts/g with zero at 0 (int16) and
        # the same counts as float64.
        self.counts16 = np.round(4096 * (2 * rng.random((40, 3)) - 1)).astype(np.int16)
        self.counts = self.counts16.astype(np.float64)
        self.sa = imucal.StreamApplier(3)
        for j in range(3):
            self.sa.set_calibration(j, imucal.TRIAD_ACCELEROMETER, self.cal)

    def test_read_only_out_is_refused_naming_it_and_left_unchanged(self):
        acc = imucal.TRIAD_ACCELEROMETER
        x, y, z = (np.ascontiguousarray(self.counts[:, i]) for i in range(3))
        calls = [
            ("out", lambda o: self.cal.apply(self.counts, out=o), (40, 3)),
            ("out[1]", lambda o: self.cal.apply_soa(x, y, z, out=(np.empty(40), o, np.empty(40))), (40,)),
            ("out", lambda o: self.sa.apply(0, acc, self.counts, out=o), (40, 3)),
            ("out", lambda o: self.sa.apply(0, acc, self.counts[0], out=o), (3,)),
            ("out[2]", lambda o: self.sa.apply_soa(0, acc, x, y, z, out=(np.empty(40), np.empty(40), o)), (40,)),
            ("out", lambda o: self.sa.apply_records(0, acc, self.counts, out=o), (40, 3)),
            ("out", lambda o: self.sa.apply_frames(acc, self.counts[:39].reshape(13, 3, 3), out=o), (13, 3, 3)),
        ]
        for name, call, shape in calls:
            ro = _read_only(np.full(shape, 7.0))
            with self.subTest(out=name, shape=shape):
                with self.assertRaisesRegex(ValueError, r"^%s is read-only" % re.escape(name)):
                    call(ro)
                np.testing.assert_array_equal(ro, 7.0)

    def test_read_only_memmap_out_raises_instead_of_crashing(self):
        # In a child interpreter: before the fix the library wrote into the read-only mapping
        # and the process died of SIGSEGV.
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "out.f64")
            np.zeros((1000, 3)).tofile(path)
            code = (
                "import numpy as np, imucal\n"
                "cal = imucal.Calibration(np.eye(3) * 2, [0, 0, 0])\n"
                "out = np.memmap(%r, dtype=np.float64, mode='r', shape=(1000, 3))\n"
                "try:\n"
                "    cal.apply(np.ones((1000, 3)), out=out)\n"
                "except ValueError as e:\n"
                "    print('ValueError:', e)\n" % path)
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               timeout=60, env=os.environ.copy())
            self.assertEqual(r.returncode, 0, "child exited with %d: %s" % (r.returncode, r.stderr))
            self.assertIn("ValueError: out is read-only", r.stdout)
            np.testing.assert_array_equal(np.fromfile(path), 0.0)

    def test_read_only_inputs_are_fine(self):
        ro = _read_only(self.counts)
        np.testing.assert_array_equal(self.cal.apply(ro), self.cal.apply(self.counts))
        np.testing.assert_array_equal(self.sa.apply(0, imucal.TRIAD_ACCELEROMETER, ro),
                                      self.sa.apply(0, imucal.TRIAD_ACCELEROMETER, self.counts))

    def test_integer_counts_and_strided_views_are_converted(self):
        want = self.cal.apply(self.counts)
        wide = np.zeros((40, 6))
        wide[:, ::2] = self.counts
        inputs = {
            "int16": self.counts16, "int32": self.counts16.astype(np.int32),
            "uint16 zero at 32768": None, "big-endian float64": self.counts.astype(">f8"),
            "strided view": wide[:, ::2], "Fortran order": np.asfortranarray(self.counts),
            "list": self.counts.tolist(),
        }
        offset = (self.counts16.astype(np.int32) + 32768).astype(np.uint16)
        for label, a in inputs.items():
            with self.subTest(input=label):
                if a is None:  # unsigned counts: the calibration's bias carries the zero
                    cal = imucal.Calibration(np.linalg.inv(F), B + 32768)
                    got = cal.apply(offset)
                else:
                    got = self.cal.apply(a)
                self.assertEqual(got.dtype, np.float64)
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
                if a is not None:
                    sa = self.sa.apply(1, imucal.TRIAD_ACCELEROMETER, a)
                    self.assertEqual(sa.dtype, np.float64)
                    np.testing.assert_allclose(sa, want, rtol=1e-12, atol=1e-9)
        # A strided float32 view stays float32 (a contiguous float32 copy).
        f32 = np.zeros((40, 6), dtype=np.float32)
        f32[:, ::2] = self.counts
        got = self.cal.apply(f32[:, ::2])
        self.assertEqual(got.dtype, np.float32)
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-3)
        # Separate axes as int16 and as strided columns.
        ox, oy, oz = self.cal.apply_soa(*(self.counts16[:, i] for i in range(3)))
        np.testing.assert_allclose(np.stack([ox, oy, oz], axis=1), want, atol=1e-9)
        sx, sy, sz = self.sa.apply_soa(2, imucal.TRIAD_ACCELEROMETER,
                                       *(self.counts[:, i] for i in range(3)))
        np.testing.assert_allclose(np.stack([sx, sy, sz], axis=1), want, rtol=1e-12, atol=1e-9)
        # Records with a time column, int32; frames of 3 sensors, int16.
        rec = np.concatenate([np.arange(40)[:, None], self.counts16], axis=1).astype(np.int32)
        out = self.sa.apply_records(0, imucal.TRIAD_ACCELEROMETER, rec, column=1)
        np.testing.assert_array_equal(out[:, 0], np.arange(40))
        np.testing.assert_allclose(out[:, 1:], want, rtol=1e-12, atol=1e-9)
        frames = self.counts16[:39].reshape(13, 3, 3)
        np.testing.assert_allclose(self.sa.apply_frames(imucal.TRIAD_ACCELEROMETER, frames),
                                   want[:39].reshape(13, 3, 3), rtol=1e-12, atol=1e-9)
        # The caller's arrays are not touched by a conversion.
        np.testing.assert_array_equal(self.counts16.astype(np.float64), self.counts)

    def test_methods_take_integer_counts(self):
        # Counts of the simulated sensor at 4065 counts/g (int32, int16): the same results as
        # the same numbers in float64.
        k = 4065
        means = np.array([reading(u) for u in fourteen_directions()])
        m32 = np.round(k * means).astype(np.int32)
        mp = imucal.MultiPosition.from_means(m32)
        np.testing.assert_array_equal(mp.calibration().S,
                                      imucal.MultiPosition.from_means(m32.astype(float)).calibration().S)
        np.testing.assert_allclose(mp.calibration().b, k * B, atol=1.0)
        stats = imucal.block_stats(self.counts16)
        np.testing.assert_allclose(stats["mean"], self.counts.mean(axis=0), rtol=1e-12)
        t, a, _ = recording(SIX)
        counts = np.round(k * a).astype(np.int16)
        t_strided = np.repeat(t, 2)[::2]
        det = imucal.StillDetection(imucal.RecordingView(t_strided, counts))
        ref = imucal.StillDetection(imucal.RecordingView(t, counts.astype(np.float64)))
        self.assertEqual(det.summary["interval_count"], 6)
        self.assertEqual([(iv["begin"], iv["end"]) for iv in det.intervals],
                         [(iv["begin"], iv["end"]) for iv in ref.intervals])
        for iv, rv in zip(det.intervals, ref.intervals):
            np.testing.assert_array_equal(iv["accel_mean"], rv["accel_mean"])
        fbs = []
        for acc in (counts[:300], counts[:300].astype(np.float64)):
            mon = imucal.PoseMonitor(units=(k, 131.0))
            fbs.append(mon.push_batch(t_strided[:300], acc))
        np.testing.assert_array_equal(fbs[0]["accel_mean"], fbs[1]["accel_mean"])
        self.assertEqual(fbs[0]["window_samples"], fbs[1]["window_samples"])
        with self.assertRaisesRegex(ValueError, r"counts must be whole numbers >= 0"):
            imucal.MultiPosition.from_means(means, counts=[300] * 13 + [-1])
        with self.assertRaisesRegex(ValueError, r"counts must be whole numbers >= 0"):
            imucal.MultiPosition.from_means(means, counts=[300.5] * 14)

    def test_not_numbers_are_refused_naming_the_argument(self):
        with self.assertRaisesRegex(ValueError, "^points has dtype <U1; expected numbers"):
            imucal.Ellipsoid(np.array([["a", "b", "c"]] * 20))
        with self.assertRaisesRegex(ValueError, "^accel has dtype bool"):
            imucal.tilt([True, False, True])
        with self.assertRaisesRegex(ValueError, "^means is not an array of numbers"):
            imucal.MultiPosition.from_means([[1, 2, 3], [1, 2]])
        with self.assertRaisesRegex(ValueError, "^x has dtype complex128"):
            self.cal.apply_soa(np.zeros(3, complex), np.zeros(3), np.zeros(3))


class AllanTest(unittest.TestCase):
    """imucal.allan_deviation / noise_model / kalibr_imu_yaml (issue 15)."""

    NBS9 = [892, 809, 823, 798, 671, 644, 883, 903, 677]

    def test_nbs14_nine_points(self):
        a = imucal.allan_deviation(self.NBS9, 1.0, taus="all", overlapping=False)
        self.assertEqual("%.7g" % a["adev"][0], "91.22945")
        self.assertEqual("%.7g" % a["adev"][1], "115.8082")
        self.assertEqual(list(a["terms"][:2]), [8, 3])
        o = imucal.allan_deviation(self.NBS9, 1.0, taus="all")
        self.assertEqual("%.7g" % o["adev"][1], "85.95287")
        np.testing.assert_array_equal(o["tau_s"], [1.0, 2.0, 3.0, 4.0])

    def test_white_noise_and_random_walk(self):
        rng = np.random.default_rng(3)
        tau0, n, N, K = 0.01, 360000, 2e-3, 4e-4
        y = N / np.sqrt(tau0) * rng.standard_normal(n) + np.cumsum(K * np.sqrt(tau0) * rng.standard_normal(n))
        m = imucal.noise_model(y, tau0)
        self.assertTrue(m["white_noise"]["reached"])
        self.assertAlmostEqual(m["white_noise"]["value"] / N, 1.0, delta=0.03)
        self.assertTrue(m["rate_random_walk"]["reached"])
        self.assertAlmostEqual(m["rate_random_walk"]["value"] / K, 1.0, delta=0.3)
        white = N / np.sqrt(tau0) * rng.standard_normal(20000)
        w = imucal.noise_model(white, tau0)
        self.assertFalse(w["rate_random_walk"]["reached"])
        self.assertIsNone(w["rate_random_walk"]["value"])
        self.assertEqual(w["rate_random_walk"]["needed_duration_s"], 400.0)

    def test_kalibr_yaml_and_errors(self):
        rng = np.random.default_rng(4)
        g = 0.01 / np.sqrt(0.01) * rng.standard_normal((30000, 3))  # deg/s, N = 0.01 deg/s/sqrt(Hz)
        a = 1e-4 / np.sqrt(0.01) * rng.standard_normal((30000, 3))  # g
        with self.assertRaisesRegex(imucal.ImucalError, "rate random walk not reached"):
            imucal.kalibr_imu_yaml(g, a, 0.01, gyro_unit=imucal.GYRO_DEG_PER_S, accel_unit=imucal.ACCEL_G)
        y = imucal.kalibr_imu_yaml(g, a, 0.01, gyro_unit=imucal.GYRO_DEG_PER_S,
                                   accel_unit=imucal.ACCEL_G, random_walk_upper_bound=True)
        v = dict(re.findall(r"^(\w+): *([^ #\n]+)", y, re.M))
        self.assertAlmostEqual(float(v["gyroscope_noise_density"]) / (0.01 * math.pi / 180), 1.0, delta=0.05)
        self.assertAlmostEqual(float(v["accelerometer_noise_density"]) / (1e-4 * 9.80665), 1.0, delta=0.05)
        self.assertEqual(float(v["update_rate"]), 100.0)
        self.assertIn("UPPER BOUND", y)
        with self.assertRaisesRegex(imucal.ImucalError, "at least 2.56 s"):
            imucal.noise_model(np.zeros(100) + rng.standard_normal(100), 0.01)
        with self.assertRaisesRegex(ValueError, "taus must be one of"):
            imucal.allan_deviation(self.NBS9, 1.0, taus="weekly")
        with self.assertRaisesRegex(imucal.ImucalError, "sample 2: value is not finite"):
            imucal.allan_deviation([1.0, 2.0, float("nan"), 3.0], 1.0)


if __name__ == "__main__":
    unittest.main()
