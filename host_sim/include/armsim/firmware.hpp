/**
 * @file firmware.hpp
 * @brief The firmware core's C headers, made includable from C++.
 *
 * Host programs (the tuner, the step-sequence test) run the real firmware
 * code in the loop.  The firmware headers are C11; this wrapper gives them C
 * linkage and maps C11's _Static_assert to C++'s static_assert (the headers
 * use it for compile-time checks).  Include this instead of the armfw
 * headers in C++ code.
 */
#pragma once

#if !defined(_Static_assert) && defined(__cplusplus)
#define ARMSIM_FW_STATIC_ASSERT_SHIM
#define _Static_assert static_assert
#endif

extern "C" {
#include "armfw/fixed.h"
#include "armfw/gain_schedule.h"
#include "armfw/gravity.h"
#include "armfw/pid.h"
#include "armfw/servo.h"
#include "armfw/status.h"
#include "armfw/tracker.h"
}

#ifdef ARMSIM_FW_STATIC_ASSERT_SHIM
#undef _Static_assert
#undef ARMSIM_FW_STATIC_ASSERT_SHIM
#endif
