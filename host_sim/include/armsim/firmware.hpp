/**
 * @file firmware.hpp
 * @brief The firmware core's C headers that the host-side tuner and
 *        step-sequence test use, in one include.
 *
 * Host programs (the tuner, the step-sequence test) run the real firmware
 * code in the loop.  The armfw headers carry their own extern "C" guards and
 * C++-compatible static assertions, so this only collects them.
 */
#pragma once

#include "armfw/fixed.h"
#include "armfw/gain_schedule.h"
#include "armfw/gain_table_tuned.h"
#include "armfw/gravity.h"
#include "armfw/pid.h"
#include "armfw/servo.h"
#include "armfw/status.h"
#include "armfw/tracker.h"
