// The in-process SIL bus (host_sim/src/sil/sil_node.cpp): causal FIFO delivery,
// the publisher hearing itself (as on LCM udpm), deadlines on a virtual
// clock, and a clear error instead of a hang when the protocol deadlocks.
#include <stdexcept>
#include <string>
#include <vector>

#include "armsim/sil_node.hpp"

#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

using namespace armsim::sil;

namespace {

// Logs what it hears as "name:channel:first-byte"; on "PING" n it publishes "PONG" n.
class Echo : public SilNode {
public:
    Echo(std::string name, std::vector<std::string>* log, bool answer)
        : name_(std::move(name)), log_(log), answer_(answer) {}
    std::vector<std::string> channels() const override { return {"PING", "PONG"}; }
    void start(Transport&) override {}
    void on_message(Transport& t, const std::string& ch, const uint8_t* d, size_t n) override {
        log_->push_back(name_ + ":" + ch + ":" + std::to_string(n ? d[0] : -1));
        if (answer_ && ch == "PING") t.publish("PONG", d, n);
    }
    bool finished() const override { return false; }

private:
    std::string name_;
    std::vector<std::string>* log_;
    bool answer_;
};

// Sends PING 1..3 one after another, each when the PONG of the last came back;
// with a deadline 0.5 s (virtual) after each send.
class Pinger : public SilNode {
public:
    explicit Pinger(std::vector<std::string>* log) : log_(log) {}
    std::vector<std::string> channels() const override { return {"PONG"}; }
    void start(Transport& t) override { send(t); }
    void on_message(Transport& t, const std::string&, const uint8_t* d, size_t) override {
        log_->push_back("pinger:PONG:" + std::to_string(d[0]));
        if (d[0] == 3) {
            done_ = true;
        } else {
            send(t);
        }
    }
    double next_deadline() const override { return deadline_; }
    void on_deadline(Transport& t) override {
        log_->push_back("pinger:deadline@" + std::to_string(t.now()));
        deadline_ = 1e300;
        done_ = true;
    }
    bool finished() const override { return done_; }

private:
    void send(Transport& t) {
        const uint8_t b = ++n_;
        t.publish("PING", &b, 1);
        deadline_ = t.now() + 0.5;
    }
    std::vector<std::string>* log_;
    uint8_t n_ = 0;
    bool done_ = false;
    double deadline_ = 1e300;
};

void test_messages_arrive_in_causal_order_and_the_publisher_hears_itself(void** state) {
    (void)state;
    std::vector<std::string> log;
    Pinger p(&log);
    Echo e("echo", &log, true);
    InProcBus bus;
    bus.attach(&p);
    bus.attach(&e, false);
    bus.run();
    const std::vector<std::string> want = {
        "echo:PING:1", "pinger:PONG:1", "echo:PONG:1", "echo:PING:2", "pinger:PONG:2",
        "echo:PONG:2", "echo:PING:3", "pinger:PONG:3", "echo:PONG:3"};
    assert_int_equal(log.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i) assert_string_equal(log[i].c_str(), want[i].c_str());
    assert_true(bus.now() == 0.0);  // nothing ever waited
}

void test_a_lost_answer_is_met_by_the_waiting_nodes_deadline_on_the_virtual_clock(void** state) {
    (void)state;
    std::vector<std::string> log;
    Pinger p(&log);
    Echo mute("mute", &log, false);  // hears PING, never answers
    InProcBus bus;
    bus.attach(&p);
    bus.attach(&mute, false);
    bus.run();
    assert_string_equal(log.back().c_str(), ("pinger:deadline@" + std::to_string(0.5)).c_str());
    assert_true(bus.now() == 0.5);
}

class Waiter : public SilNode {  // waits for a message nobody sends, with no deadline
public:
    std::vector<std::string> channels() const override { return {"NEVER"}; }
    void start(Transport&) override {}
    void on_message(Transport&, const std::string&, const uint8_t*, size_t) override {}
    bool finished() const override { return false; }
};

void test_a_protocol_deadlock_is_an_error_not_a_hang(void** state) {
    (void)state;
    Waiter w;
    InProcBus bus;
    bus.attach(&w);
    bool threw = false;
    try {
        bus.run();
    } catch (const std::runtime_error& e) {
        threw = std::string(e.what()).find("deadlock") != std::string::npos;
    }
    assert_true(threw);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_messages_arrive_in_causal_order_and_the_publisher_hears_itself),
        cmocka_unit_test(test_a_lost_answer_is_met_by_the_waiting_nodes_deadline_on_the_virtual_clock),
        cmocka_unit_test(test_a_protocol_deadlock_is_an_error_not_a_hang),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
