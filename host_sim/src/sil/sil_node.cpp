#include "armsim/sil_node.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armsim::sil {

void SilNode::deliver(Transport& t, const std::string& channel, const uint8_t* data,
                      size_t size) noexcept {
    try {
        on_message(t, channel, data, size);
    } catch (...) {
        count_dropped();
    }
}

void InProcBus::attach(SilNode* node, bool essential) {
    nodes_.push_back(Entry{node, essential, node->channels()});
}

void InProcBus::publish(const std::string& channel, const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    std::vector<uint8_t> b;
    if (!spare_.empty()) {
        b = std::move(spare_.back());
        spare_.pop_back();
    }
    b.assign(p, p + size);
    queue_.push_back(Message{channel, std::move(b)});
}

bool InProcBus::all_essential_finished() const {
    return std::all_of(nodes_.begin(), nodes_.end(),
                       [](const Entry& e) { return !e.essential || e.node->finished(); });
}

void InProcBus::run(uint64_t max_messages) {
    for (auto& e : nodes_) e.node->start(*this);
    while (!all_essential_finished()) {
        if (stop_ && *stop_) return;
        if (!queue_.empty()) {
            // Move the message out first: handlers publish, which may grow the deque.
            Message m = std::move(queue_.front());
            queue_.pop_front();
            if (++delivered_ > max_messages) {
                throw std::runtime_error("in-process SIL bus: more than " +
                                         std::to_string(max_messages) + " messages");
            }
            if (tap_) tap_(now_, m.channel, m.bytes.data(), m.bytes.size());
            for (auto& e : nodes_) {
                if (e.node->finished()) continue;
                if (std::find(e.channels.begin(), e.channels.end(), m.channel) == e.channels.end()) {
                    continue;
                }
                e.node->deliver(*this, m.channel, m.bytes.data(), m.bytes.size());
            }
            spare_.push_back(std::move(m.bytes));
            continue;
        }
        // Nothing in flight: the run can only go on through a deadline.
        double t = std::numeric_limits<double>::infinity();
        for (auto& e : nodes_) {
            if (!e.node->finished()) t = std::min(t, e.node->next_deadline());
        }
        if (!std::isfinite(t)) {
            throw std::runtime_error(
                "in-process SIL bus: no message in flight and no deadline pending, but not every "
                "node has finished (protocol deadlock)");
        }
        now_ = std::max(now_, t);
        for (auto& e : nodes_) {
            if (!e.node->finished() && e.node->next_deadline() <= now_) e.node->on_deadline(*this);
        }
    }
}

}  // namespace armsim::sil
