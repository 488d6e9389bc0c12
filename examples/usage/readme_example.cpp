#include <imucal/imucal.hpp>
#include <iostream>

int main() {
  auto rec = imucal::read_recording_csv("table.csv");  // t,ax,ay,az[,gx,...] in g
  if (!rec) {
    std::cerr << rec.error().message << "\n";
    return 1;
  }
  auto r = imucal::run_table_procedure(*rec);  // finds +X, +Y, +Z up itself
  if (!r) {
    std::cerr << r.error().message << "\n";
    return 1;
  }
  const imucal::TriadCalibration& cal = r->result.calibration;  // calibrated = S (raw - b)
  imucal::CalibrationFile file;
  file.accelerometer = imucal::CalibrationBlock{cal, 1.0, "gram-schmidt"};
  if (!imucal::save_calibration_json("cal.json", file)) return 1;
  std::cout << "first sample, calibrated: " << cal.apply(rec->accel.front()).transpose() << "\n";
  return 0;
}
