/// @file imucal.hpp
/// @brief Umbrella header: includes the whole public C++ API of libimucal.
#pragma once

#include "imucal/version.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"
#include "imucal/recording.hpp"
#include "imucal/calibration.hpp"
#include "imucal/statistics.hpp"
#include "imucal/bias.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/tilt.hpp"
#include "imucal/still.hpp"
#include "imucal/procedure.hpp"
#include "imucal/sim.hpp"
#include "imucal/quality.hpp"
#include "imucal/six_position.hpp"
#include "imucal/ellipsoid.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/pose_monitor.hpp"
#include "imucal/placement.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/calibration_io.hpp"
