// Consumer of the installed C++ API.
#include <imucal/imucal.hpp>
#include <iostream>

int main() {
  const std::array<imucal::Vec3, 3> poses = {imucal::Vec3(1.02, 0, 0), imucal::Vec3(0, 0.98, 0),
                                             imucal::Vec3(0, 0, 1.01)};
  auto r = imucal::calibrate_gram_schmidt(poses, imucal::Vec3::Zero());
  if (!r) {
    std::cerr << r.error().message << "\n";
    return 1;
  }
  const double z = r->calibration.apply(poses[2]).z();
  std::cout << "libimucal " << imucal::version_string() << ": calibrated +Z pose z = " << z << "\n";
  return std::abs(z - 1.0) < 1e-12 ? 0 : 1;
}
