// Tests of the serial device the HIL bridge opens (tools/pil/serial_port.cpp),
// on a real pseudo-terminal (the kernel's pty driver, as a USB-serial
// adapter's tty): raw mode at the baud asked for, exclusive, bytes both
// ways, and clear refusals: a missing port, a busy one, a file that is not
// a terminal, an unsupported baud rate, a hang-up.
#include "armpil/serial_port.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>

#include "armsil_test.h"

using armsim::pil::SerialPort;

namespace {

struct Pty {
    int master = -1;
    std::string path;
    Pty() {
        master = ::posix_openpt(O_RDWR | O_NOCTTY);
        assert_true(master >= 0);
        assert_int_equal(::grantpt(master), 0);
        assert_int_equal(::unlockpt(master), 0);
        path = ::ptsname(master);
    }
    ~Pty() {
        if (master >= 0) ::close(master);
    }
};

std::string refusal(const std::function<void()>& f) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

void assert_contains(const std::string& s, const char* part) {
    if (s.find(part) == std::string::npos) fail_msg("'%s' does not say '%s'", s.c_str(), part);
}

}  // namespace

static void test_opens_a_tty_raw_at_the_baud_asked_for(void**) {
    Pty pty;
    SerialPort port(pty.path, 921600);
    termios t{};
    assert_int_equal(::tcgetattr(port.fd(), &t), 0);
    assert_true(::cfgetospeed(&t) == B921600 && ::cfgetispeed(&t) == B921600);
    assert_int_equal(t.c_lflag & (ICANON | ECHO | ISIG), 0);
    assert_int_equal(t.c_oflag & OPOST, 0);
    assert_int_equal(t.c_cflag & CSIZE, CS8);
    assert_int_equal(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0);
    assert_int_equal(t.c_cc[VMIN], 0);
    assert_int_equal(t.c_cc[VTIME], 0);
    // Bytes pass unchanged both ways (raw: 0x0A, 0x0D, 0x03 are data).
    const uint8_t out[] = {0xA5, 0x5A, 0x0A, 0x0D, 0x03, 0x00, 0xFF};
    port.write(out, sizeof out);
    uint8_t got[16];
    size_t n = 0;
    while (n < sizeof out) {
        const ssize_t k = ::read(pty.master, got + n, sizeof got - n);
        assert_true(k > 0);
        n += static_cast<size_t>(k);
    }
    assert_memory_equal(got, out, sizeof out);
    assert_int_equal(::write(pty.master, out, sizeof out), (ssize_t)sizeof out);
    n = 0;
    for (int i = 0; i < 50 && n < sizeof out; ++i) n += port.read(got + n, sizeof got - n, 0.1);
    assert_int_equal(n, sizeof out);
    assert_memory_equal(got, out, sizeof out);
    // Nothing there: a read times out with 0, it does not block.
    assert_int_equal(port.read(got, sizeof got, 0.01), 0);
}

static void test_refuses_a_missing_port_by_name(void**) {
    const std::string e = refusal([] { SerialPort p("/dev/ttyARMSIL_NONE", 921600); });
    assert_contains(e, "/dev/ttyARMSIL_NONE");
    assert_contains(e, "no such serial port");
}

static void test_refuses_a_port_another_program_has_open(void**) {
    Pty pty;
    SerialPort first(pty.path, 921600);
    const std::string e = refusal([&] { SerialPort second(pty.path, 921600); });
    assert_contains(e, pty.path.c_str());
    assert_contains(e, "busy");
}

static void test_refuses_what_is_not_a_tty_or_an_unknown_baud(void**) {
    assert_contains(refusal([] { SerialPort p("/dev/null", 921600); }), "not a serial port");
    Pty pty;
    assert_contains(refusal([&] { SerialPort p(pty.path, 921601); }), "baud rate 921601 not supported");
}

static void test_reports_a_hang_up(void**) {
    Pty pty;
    SerialPort port(pty.path, 921600);
    ::close(pty.master);
    pty.master = -1;
    uint8_t b[8];
    assert_contains(refusal([&] { port.read(b, sizeof b, 0.5); }), "hang-up");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_opens_a_tty_raw_at_the_baud_asked_for),
        cmocka_unit_test(test_refuses_a_missing_port_by_name),
        cmocka_unit_test(test_refuses_a_port_another_program_has_open),
        cmocka_unit_test(test_refuses_what_is_not_a_tty_or_an_unknown_baud),
        cmocka_unit_test(test_reports_a_hang_up),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
