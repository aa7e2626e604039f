#include "armpil/serial_port.hpp"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

namespace armsim::pil {

namespace {

speed_t speed_of(long baud) {
    switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    default: return 0;
    }
}

}  // namespace

SerialPort::SerialPort(const std::string& path, long baud) : path_(path) {
    const speed_t speed = speed_of(baud);
    if (speed == 0) {
        throw std::runtime_error(path + ": baud rate " + std::to_string(baud) +
                                 " not supported (9600 .. 3000000, the standard rates)");
    }
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        const int e = errno;
        if (e == ENOENT) throw std::runtime_error(path + ": no such serial port");
        if (e == EBUSY) throw std::runtime_error(path + ": busy (another program has it open exclusively)");
        throw std::runtime_error(path + ": cannot open: " + std::strerror(e));
    }
    auto fail = [&](const std::string& what) {
        ::close(fd_);
        fd_ = -1;
        throw std::runtime_error(path + ": " + what);
    };
    if (!::isatty(fd_)) fail("not a serial port (not a terminal device)");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        fail(errno == EWOULDBLOCK ? "busy (another program holds its lock)"
                                  : std::string("cannot lock: ") + std::strerror(errno));
    }
    if (::ioctl(fd_, TIOCEXCL) != 0) fail(std::string("cannot open exclusively: ") + std::strerror(errno));
    termios t{};
    if (::tcgetattr(fd_, &t) != 0) fail(std::string("tcgetattr: ") + std::strerror(errno));
    ::cfmakeraw(&t);
    t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
    t.c_cflag |= CS8 | CLOCAL | CREAD | HUPCL;
    t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    t.c_cc[VMIN] = 0;  // read() returns what is there; poll() does the waiting
    t.c_cc[VTIME] = 0;
    if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 || ::tcsetattr(fd_, TCSANOW, &t) != 0) {
        fail("cannot set raw mode at " + std::to_string(baud) + " baud: " + std::strerror(errno));
    }
    termios back{};
    if (::tcgetattr(fd_, &back) != 0 || ::cfgetospeed(&back) != speed) {
        fail("the device did not take " + std::to_string(baud) + " baud");
    }
    ::tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() {
    if (fd_ >= 0) {
        ::ioctl(fd_, TIOCNXCL);
        ::close(fd_);
    }
}

void SerialPort::write(const uint8_t* data, size_t n) {
    while (n > 0) {
        const ssize_t k = ::write(fd_, data, n);
        if (k < 0 && (errno == EINTR || errno == EAGAIN)) {
            pollfd p{fd_, POLLOUT, 0};
            ::poll(&p, 1, 100);
            if (p.revents & POLLHUP) throw std::runtime_error(path_ + ": hang-up (the device went away)");
            continue;
        }
        if (k < 0) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
        data += k;
        n -= static_cast<size_t>(k);
    }
}

size_t SerialPort::read(uint8_t* buf, size_t cap, double timeout_s) {
    pollfd p{fd_, POLLIN, 0};
    const int ms = timeout_s <= 0 ? 0 : static_cast<int>(timeout_s * 1000.0) + 1;
    const int r = ::poll(&p, 1, ms);
    if (r < 0 && errno == EINTR) return 0;
    if (r < 0) throw std::runtime_error(path_ + ": poll failed: " + std::strerror(errno));
    if (r == 0) return 0;
    if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR)))
        throw std::runtime_error(path_ + ": hang-up (the device went away or the other end closed it)");
    const ssize_t k = ::read(fd_, buf, cap);
    if (k < 0 && (errno == EINTR || errno == EAGAIN)) return 0;
    // EIO: what a pseudo-terminal's slave reads once its master is closed.
    if (k < 0 && errno == EIO)
        throw std::runtime_error(path_ + ": hang-up (the device went away or the other end closed it)");
    if (k < 0) throw std::runtime_error(path_ + ": read failed: " + std::strerror(errno));
    if (k == 0) throw std::runtime_error(path_ + ": hang-up (end of file: the device went away or the other end closed it)");
    return static_cast<size_t>(k);
}

}  // namespace armsim::pil
