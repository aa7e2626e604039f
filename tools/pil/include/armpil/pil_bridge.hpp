/**
 * @file pil_bridge.hpp
 * @brief Processor-in-the-loop: the host half of the serial link, playing
 *        the firmware's part on the LCM bus while the real firmware runs on
 *        the target (QEMU's Cortex-M4, or a board on a serial port).
 *
 * Every LCM message the SIL firmware (firmware/hal/lcm/hal_lcm.c) would receive
 * is checked exactly as hal_lcm.c checks it and forwarded as frames
 * (armfw/proto/pil_msg.h): a sensor_t as one SENSOR frame, a plan_t as PLAN_BEGIN
 * plus PLAN_POINTS frames, a plan_reply_t (the planner's heartbeat) as a
 * HEARTBEAT; a message hal_lcm.c would refuse (wrong fingerprint, wrong
 * size, a plan longer than the target's queue) is sent as a REJECT with the
 * same code, so the target counts it in its status as the SIL firmware does.
 * The bridge then waits for the target's DONE (lockstep) and publishes the
 * STATUS and ACTUATOR frames that came before it as status_t and actuator_t,
 * encoded with the same generated C encoders as hal_lcm.c: a PIL run
 * publishes the same bytes as a SIL run.
 *
 * Not thread-safe; one bridge per target.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "armsim/sil_auth.hpp"
#include "armfw/proto/frame.h"
#include "armfw/proto/pil_msg.h"

namespace armsim::pil {

/** A byte stream to the target (a socket to QEMU's UART, a serial port, a
 *  host-compiled target in tests). */
class TargetPort {
public:
    virtual ~TargetPort() = default;
    /** Send all @p n bytes.  @throws std::runtime_error if the link is gone. */
    virtual void write(const uint8_t* data, size_t n) = 0;
    /**
     * Receive what is available, waiting at most @p timeout_s for the first byte.
     * @return bytes read, 0 on timeout.
     * @throws std::runtime_error if the link was closed (the target died).
     */
    virtual size_t read(uint8_t* buf, size_t cap, double timeout_s) = 0;
};

/** Host-side counters of a bridge. */
struct BridgeCounters {
    uint64_t lcm_messages = 0;     ///< LCM messages handled (firmware channels only)
    uint64_t host_rejects = 0;     ///< of which refused on the host and sent as REJECT
    uint64_t requests = 0;         ///< request frames sent
    uint64_t timeouts = 0;         ///< requests whose DONE did not come in time
    uint64_t late_replies = 0;     ///< of those, answered later after all (a slow host, not a lost frame)
    uint64_t unanswered_in_a_row = 0;  ///< timeouts since the last DONE (late ones count as answers)
    uint64_t heartbeat_resends = 0;    ///< HEARTBEATs sent again because their DONE did not come
    uint64_t config_resends = 0;   ///< CONFIG sent again at connect (not in timeouts)
    uint64_t own_ticks = 0;        ///< TICK frames of the target's own (SysTick) ticks received (not
                                   ///< its first tick nor plan acknowledgements: full frames)
    uint64_t samples_late = 0;     ///< streamed samples not sent: two still in flight (late frames)
    uint64_t samples_taken = 0;    ///< streamed samples whose DONE came back
    double sample_latency_s = 0;   ///< their total time from sent to DONE (line + target, both ways)
    double sample_latency_max_s = 0;
    uint64_t frames_in = 0;        ///< good frames received
    uint64_t published = 0;        ///< LCM messages published
    uint64_t tick_gaps = 0;        ///< TICK frames lost because their base status was lost
    uint64_t bytes_out = 0;        ///< bytes written to the target (frames of every request)
    uint64_t bytes_in = 0;         ///< bytes read from the target
    uint64_t sensor_requests = 0;  ///< SENSOR round trips completed
    double sensor_time_s = 0;      ///< their total wall time
    double sensor_max_s = 0;       ///< the slowest one
    uint64_t auth_rejects = 0;     ///< of lcm_messages, refused by authentication
};

/** The firmware side of the bus, through a target. */
class PilBridge {
public:
    /** Publish one encoded LCM message (channel, bytes). */
    using Publish = std::function<void(const char* channel, const void* data, size_t size)>;

    /**
     * @p port must outlive the bridge.  The bridge terminates the run's
     * message authentication (docs/security.md) on the LCM side: a sensor_t,
     * plan_t or plan_reply_t without a right tag under @p key and a newer
     * sequence number goes to the target as a REJECT of ARMFW_E_AUTH (as
     * hal_lcm.c refuses it), and every actuator_t and status_t it publishes
     * is signed.
     */
    PilBridge(TargetPort& port, Publish publish, const sil::RunKey& key);
    PilBridge(const PilBridge&) = delete;
    PilBridge& operator=(const PilBridge&) = delete;

    /**
     * Wait for the target's HELLO (sent once after reset), check the
     * protocol version, and send CONFIG (again, while it is not answered,
     * until @p timeout_s has passed).
     * @throws std::runtime_error naming what was wrong (no HELLO within
     *         @p timeout_s, protocol mismatch, configuration refused).
     */
    pil_hello_t connect(const pil_config_t& cfg, double timeout_s);

    /** One LCM message (channels other than ARM_SENSOR, ARM_PLAN and
     *  ARM_PLAN_REPLY are ignored, as in hal_lcm.c). */
    void on_lcm(const std::string& channel, const uint8_t* data, size_t size);

    /** Handle frames the target sent on its own (a status after a dropped
     *  frame), waiting at most @p timeout_s. */
    void poll(double timeout_s);

    /** Ask the target for its link counters.
     *  @throws std::runtime_error if it does not answer within the reply timeout. */
    pil_link_stats_t link_stats();

    /** Seconds to wait for a DONE before giving a request up (default 0.2 s:
     *  less than the plant's 0.25 s re-send period, so that a frame lost on
     *  the line costs one re-sent sensor message, not the run).  Giving up
     *  loses nothing in lockstep: an answer that comes late is still
     *  published (and counted in late_replies), a SENSOR the plant re-sends
     *  is answered from the target's cache, and a HEARTBEAT not
     *  acknowledged is sent again before the next request, so the target
     *  has every heartbeat the plant's gate saw before it steps the next
     *  tick (its watchdog must not fire on a frame lost on the line). */
    void set_reply_timeout(double s) { reply_timeout_s_ = s; }

    /** With the target on its own SysTick (CONFIG tick source 1), sensor
     *  samples are a stream: each is sent without waiting for its DONE (a
     *  bridge that waited would fall behind a 1 kHz plant on a slow line),
     *  and the target's own ticks come as they come.  At most two samples
     *  are in flight (sent, their DONE not yet back): a newer sample while
     *  two are is not sent but counted (BridgeCounters::samples_late), so a
     *  line or target that falls behind costs old samples, never a queue of
     *  them growing into a delay.  Other requests still wait for their DONE. */
    void set_stream_sensors(bool on) { stream_sensors_ = on; }

    const BridgeCounters& counters() const { return counters_; }
    /** The host decoder's counters (frames from the target). */
    const frame_stats_t& decoder_stats() const { return *frame_decoder_stats(&dec_); }

private:
    static void frame_cb(void* ctx, const frame_t* f);
    void on_frame(const frame_t& f);
    /** Send a request and wait for its DONE; returns its result, or INT32_MIN
     *  if it did not come within the reply timeout. */
    int32_t request(uint8_t id, const uint8_t* payload, size_t len);
    /** Encode and write one request frame; returns its SEQ. */
    uint8_t send(uint8_t id, const uint8_t* payload, size_t len);
    bool pump(double timeout_s);
    void reject(int32_t code);
    void on_sensor(const uint8_t* data, size_t size);
    void on_plan(const uint8_t* data, size_t size);
    void on_plan_reply(const uint8_t* data, size_t size);
    void publish_status(const pil_status_t& s);
    void publish_actuator(const pil_actuator_t& a);

    TargetPort& port_;
    Publish publish_;
    frame_decoder_t dec_{};
    double reply_timeout_s_ = 0.2;
    bool stream_sensors_ = false;
    uint64_t samples_sent_ = 0, samples_done_ = 0;  // streamed samples and their DONEs
    double sample_sent_at_ = 0;                     // when the last one was sent
    double in_flight_at_[2] = {0, 0};               // send times of the samples in flight, oldest first
    uint8_t tx_seq_ = 0;
    bool have_done_ = false;
    pil_done_t done_{};
    // The SEQs of the requests given up since the last one answered, to tell
    // a late answer (counted late_replies) from a lost one.
    uint8_t gave_up_[8] = {};
    size_t gave_up_n_ = 0;
    void on_done(uint8_t seq);
    // The newest heartbeat whose DONE did not come: sent again before the
    // next request (the target keeps the largest, so a repeat is harmless).
    bool heartbeat_pending_ = false;
    int64_t heartbeat_utime_ = 0;
    int32_t send_heartbeat();
    bool have_hello_ = false;
    pil_hello_t hello_{};
    bool have_stats_ = false;
    pil_link_stats_t stats_{};
    BridgeCounters counters_;
    // The base of the next TICK (pil_msg.h): the last two statuses received.
    bool st_valid_ = false;
    bool need_resync_ = false;
    uint8_t st_seq_ = 0;
    pil_status_t st_prev_{}, st_prev2_{};
    std::vector<uint8_t> tx_, enc_;
    sil::MacKey key_;  // the run key, made ready once: it signs and checks every tick
    sil::ChannelGuard sensor_guard_, plan_guard_, reply_guard_;
    int64_t actuator_seq_ = 0, status_seq_ = 0;  // last numbers signed on ARM_ACTUATOR, ARM_STATUS
    bool authentic(sil::ChannelGuard& g, const uint8_t* data, size_t size);
};

/** Wall-clock seconds (CLOCK_MONOTONIC). */
double monotonic_s();

}  // namespace armsim::pil
