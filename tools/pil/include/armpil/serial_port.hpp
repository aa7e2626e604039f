/**
 * @file serial_port.hpp
 * @brief A serial device (a USB-serial adapter, a board's UART, a
 *        pseudo-terminal) as the PIL bridge's TargetPort: hardware in the loop.
 *
 * Opened exclusively (TIOCEXCL, and flock(LOCK_EX) so that a second armsil
 * program is refused too), in termios raw mode (8N1, no flow control, no
 * echo, no line discipline) at the baud rate asked for; reads poll() and
 * take what is there (VMIN 0, VTIME 0).  Every failure is an exception
 * naming the port and what went wrong: no such port, busy, not a terminal,
 * baud rate not supported, hang-up (the device went away).
 */
#pragma once

#include <string>

#include "armpil/pil_bridge.hpp"

namespace armsim::pil {

class SerialPort : public TargetPort {
public:
    /** @throws std::runtime_error naming @p path and the reason. */
    SerialPort(const std::string& path, long baud);
    ~SerialPort() override;
    SerialPort(const SerialPort&) = delete;
    SerialPort& operator=(const SerialPort&) = delete;

    int fd() const { return fd_; }
    void write(const uint8_t* data, size_t n) override;
    size_t read(uint8_t* buf, size_t cap, double timeout_s) override;

private:
    std::string path_;
    int fd_ = -1;
};

}  // namespace armsim::pil
