/**
 * @file sil_node.hpp
 * @brief Transport-independent SIL nodes and the deterministic in-process bus.
 *
 * Every SIL participant (plant, planner, firmware adapter) is written once as
 * a SilNode: it reacts to encoded LCM messages and to its own wall-clock
 * deadlines, and publishes encoded LCM messages through a Transport.  The
 * three-process run puts each node behind an LCM udpm transport
 * (sil_lcm.hpp); the single-process batch mode attaches all of them to an
 * InProcBus.  Because the nodes see the same bytes in the same causal order
 * either way, the two modes produce the same trajectory bytes.
 */
#pragma once

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace armsim::sil {

/** Where a node publishes, and its clock. */
class Transport {
public:
    virtual ~Transport() = default;
    /** Publish one encoded LCM message on `channel`. */
    virtual void publish(const std::string& channel, const void* data, size_t size) = 0;
    /** Monotonic time in seconds (wall clock on LCM; virtual on the in-process bus). */
    virtual double now() const = 0;
    /** Convenience: publish an encoded vector. */
    void publish(const std::string& channel, const std::vector<uint8_t>& bytes) {
        publish(channel, bytes.data(), bytes.size());
    }
};

/** A SIL participant driven by messages and deadlines. */
class SilNode {
public:
    virtual ~SilNode() = default;
    /** Channels this node wants delivered (exact names). */
    virtual std::vector<std::string> channels() const = 0;
    /** Called once, after the transport is attached and subscribed. */
    virtual void start(Transport& t) = 0;
    /** One message on one of channels(). */
    virtual void on_message(Transport& t, const std::string& channel, const uint8_t* data,
                            size_t size) = 0;
    /** The next time (Transport::now() scale) at which on_deadline must run; +inf for none. */
    virtual double next_deadline() const { return std::numeric_limits<double>::infinity(); }
    /** Called when now() >= next_deadline(). */
    virtual void on_deadline(Transport& t) { (void)t; }
    /** True once the node has nothing more to do (the run loop then stops it). */
    virtual bool finished() const = 0;

    /**
     * on_message() behind a wall: every transport delivers through this.  An
     * exception from a handler (a generated decoder's std::length_error or
     * std::bad_alloc on a forged length, say) goes no further than here: the
     * message counts as dropped and changes nothing more.
     */
    void deliver(Transport& t, const std::string& channel, const uint8_t* data, size_t size) noexcept;
    /** Messages this node dropped: undecodable, out of range, from outside the
     *  expected window, or whose handler threw. */
    uint64_t dropped_messages() const { return dropped_; }

protected:
    /** A handler refused a message (counted in dropped_messages()). */
    void count_dropped() { ++dropped_; }

private:
    uint64_t dropped_ = 0;
};

/**
 * Synchronous, deterministic message bus for the single-process mode.
 *
 * publish() appends to one FIFO; run() delivers each message to every
 * attached node subscribed to its channel, in attach order, publisher
 * included (as LCM udpm does).  When the queue is empty and some node has a
 * deadline, the virtual clock jumps to the earliest one, exactly as if the
 * three-process run had waited that long for a message that never came.
 */
class InProcBus : public Transport {
public:
    /** Observer of every delivered message (e.g. an LCM log writer); `t` is now(). */
    using Tap = std::function<void(double t, const std::string& channel, const uint8_t* data,
                                   size_t size)>;

    /** Attach a node (not owned). `essential` nodes must all finish for run() to return. */
    void attach(SilNode* node, bool essential = true);
    void set_tap(Tap tap) { tap_ = std::move(tap); }

    void publish(const std::string& channel, const void* data, size_t size) override;
    double now() const override { return now_; }

    /**
     * Start every node (attach order), then deliver messages and deadlines
     * until every essential node has finished.
     * @throws std::runtime_error if nothing is queued, no deadline is pending
     *         and an essential node has not finished (a protocol deadlock), or
     *         after `max_messages` deliveries (a runaway loop).
     */
    void run(uint64_t max_messages = std::numeric_limits<uint64_t>::max());
    /** run() returns early (nodes unfinished) once *stop is non-zero. */
    void set_stop_flag(const volatile std::sig_atomic_t* stop) { stop_ = stop; }

    uint64_t delivered() const { return delivered_; }

private:
    const volatile std::sig_atomic_t* stop_ = nullptr;
    struct Entry {
        SilNode* node;
        bool essential;
        std::vector<std::string> channels;
    };
    struct Message {
        std::string channel;
        std::vector<uint8_t> bytes;
    };
    bool all_essential_finished() const;

    std::vector<Entry> nodes_;
    std::deque<Message> queue_;
    std::vector<std::vector<uint8_t>> spare_;  // byte buffers reused, so a run allocates once
    double now_ = 0.0;
    uint64_t delivered_ = 0;
    Tap tap_;
};

}  // namespace armsim::sil
