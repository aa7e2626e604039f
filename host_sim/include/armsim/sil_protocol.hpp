/**
 * @file sil_protocol.hpp
 * @brief The software-in-the-loop wire protocol: channel names, fixed-point
 *        conversions, LCM encode/decode helpers and private LCM URLs.
 *
 * The messages themselves are the contract in lcm_types/ (one .lcm per type); this header
 * names the channels they travel on and the small helpers every SIL node
 * (plant, planner, runner, batch mode, fault injector) shares.  The lockstep
 * protocol built on them is documented in docs/runs.md.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "armfw/hal/lcm_wire.h"
#include "armsil/obstacles_t.hpp"
#include "armsil/plan_request_t.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"
#include "armsim/planner.hpp"

namespace armsim::sil {

/// @name LCM channels (defined once, in armfw/hal/lcm_wire.h; the channel table of docs/messages.md)
///@{
inline constexpr const char* kChSensor = LCM_WIRE_CH_SENSOR;             ///< sensor_t, plant -> firmware
inline constexpr const char* kChActuator = LCM_WIRE_CH_ACTUATOR;         ///< actuator_t, firmware -> plant
inline constexpr const char* kChPlan = LCM_WIRE_CH_PLAN;                 ///< plan_t, planner -> firmware
inline constexpr const char* kChStatus = LCM_WIRE_CH_STATUS;             ///< status_t, firmware -> all
inline constexpr const char* kChObstacles = LCM_WIRE_CH_OBSTACLES;       ///< obstacles_t, plant -> planner
inline constexpr const char* kChPlanRequest = LCM_WIRE_CH_PLAN_REQUEST;  ///< plan_request_t, any -> planner
inline constexpr const char* kChPlanReply = LCM_WIRE_CH_PLAN_REPLY;      ///< plan_reply_t, planner -> all
///@}

/** One Q16.16 unit (2^-16). */
inline constexpr double kQ16One = 65536.0;

/** Q16.16 from a double: round to nearest, saturate to the int32 range. */
int32_t to_q16(double x);
/** Q16.16 from a double rounded down (towards -infinity), saturated: for a
 *  bound that must not grow in the conversion, such as the tube. */
int32_t to_q16_floor(double x);
/** Double from Q16.16 (exact). */
inline double from_q16(int32_t q) { return static_cast<double>(q) / kQ16One; }

/** Joint vector (rad) to three Q16.16 values. */
void joints_to_q16(const JointVec& q, int32_t out[3]);
/** Three Q16.16 values to a joint vector (rad). */
JointVec joints_from_q16(const int32_t in[3]);

/**
 * Encode an LCM C++ message (a type generated from lcm_types/) to bytes.
 * @throws std::runtime_error if the encoder fails (e.g. a count field that
 *         does not match its array).
 */
template <class Msg>
std::vector<uint8_t> encode(const Msg& msg) {
    std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
    if (msg.encode(buf.data(), 0, static_cast<int>(buf.size())) < 0) {
        throw std::runtime_error(std::string("LCM encode failed for ") + Msg::getTypeName());
    }
    return buf;
}

/**
 * Decode bytes into an LCM C++ message.  Fails (returns false) on a wrong
 * fingerprint, a truncated buffer, or trailing bytes after the message.
 */
template <class Msg>
bool decode(const void* data, size_t size, Msg* out) {
    const int n = out->decode(data, 0, static_cast<int>(size));
    return n >= 0 && static_cast<size_t>(n) == size;
}

/** Largest |coordinate| and radius (m) an obstacles_t may carry: the arm
 *  reaches about a metre, so anything beyond is not a real obstacle. */
inline constexpr double kMaxObstacleCoordM = 1000.0;

/**
 * Decode an obstacles_t from untrusted bytes: every count is checked against
 * the bytes that are there before the decoder allocates anything, then every
 * value: finite and within kMaxObstacleCoordM, sphere radius > 0, box min <=
 * max, revision > 0.
 * @return "" with *out filled, or why the message was refused.
 */
std::string decode_obstacles(const void* data, size_t size, armsil::obstacles_t* out);

/**
 * Decode a plan_request_t from untrusted bytes (after its authentication):
 * the nested obstacle arrays are checked against the bytes that are there
 * before anything is allocated, then every value: request_id > 0, a known
 * start_kind and goal_kind, start and goal finite and within +-360, the
 * obstacle values as decode_obstacles checks them (the nested revision and
 * tail are not used).
 * @return "" with *out filled, or why the request was refused.
 */
std::string decode_plan_request(const void* data, size_t size, armsil::plan_request_t* out);
/** The obstacles_t message for a set (meshes are flattened into triangles). */
armsil::obstacles_t obstacles_to_msg(const ObstacleSet& obs, int32_t revision, int64_t utime);
/** The set carried by an obstacles_t (all triangles in one mesh). */
ObstacleSet obstacles_from_msg(const armsil::obstacles_t& msg);
/**
 * The plan_request_t for a query: from `start_rad` (START_JOINTS, degrees on
 * the wire) or, when there is none, from the arm's measured pose
 * (START_MEASURED); to `goal`; through `obs`.  Unsigned (the sender signs).
 */
armsil::plan_request_t plan_request_msg(const std::optional<JointVec>& start_rad, const Endpoint& goal,
                                        const ObstacleSet& obs, int32_t request_id, int64_t utime);
/** The goal a plan_request_t asks for (degrees to rad for GOAL_JOINTS). */
Endpoint goal_of_request(const armsil::plan_request_t& m);
/** Append every shape of `add` to `to`. */
void append_obstacles(ObstacleSet& to, const ObstacleSet& add);
/** Remove one equal copy of every shape of `what` from `from` (exact
 *  equality); @return false if some shape was not there (the rest are removed). */
bool remove_obstacles(ObstacleSet& from, const ObstacleSet& what);

/** udpm URL on the SIL multicast group, loopback only: udpm://239.255.76.67:PORT?ttl=0. */
std::string lcm_url_for_port(int port);

/**
 * A UDP port for a private LCM bus: derived from `salt` (callers pass their
 * pid), in [20000, 60000), and checked free by binding it exclusively
 * (no SO_REUSEADDR) so that no other LCM bus on this machine uses it.
 * @throws std::runtime_error if 64 candidates are all taken.
 */
int choose_free_lcm_port(uint64_t salt);

}  // namespace armsim::sil
