// arm_pil: processor-in-the-loop firmware node.  It takes the place of
// arm_firmware in a SIL run (arm_sil --firmware build/bin/arm_pil) and runs
// the cross-compiled firmware image on an emulated Cortex-M4 instead:
//
//   arm_pil --lcm-url URL [--heartbeat-timeout-ticks N] [--tick-us N]
//           [--elf IMAGE] [--qemu PROGRAM] [--machine NAME] [--target qemu|host]
//           [--reply-timeout S] [--tick-source lockstep|systick]
//
// It starts `qemu-system-arm -M mps2-an386 -kernel IMAGE` with the board's
// UART0 on a private Unix socket, waits for the firmware's HELLO, sends it
// the configuration, then bridges the LCM bus (ARM_SENSOR, ARM_PLAN,
// ARM_PLAN_REPLY in; ARM_STATUS, ARM_ACTUATOR out) to serial frames in
// lockstep (armpil/pil_bridge.hpp), with the serve loop it shares with
// arm_hil (armpil/serve.hpp).  --target host runs the same link and
// firmware code compiled for this machine instead of QEMU (to tell a
// protocol problem from a cross-compilation one).
//
// Defaults (for arm_sil, which passes arm_firmware's arguments only, the
// environment can set them): IMAGE = $ARMSIL_PIL_ELF or <dir of this
// program>/../target/armsil_fw.elf, PROGRAM = $ARMSIL_QEMU or
// qemu-system-arm, NAME = $ARMSIL_PIL_MACHINE or mps2-an386 (netduinoplus2 for
// the STM32F405 image), target = $ARMSIL_PIL_TARGET or qemu;
// $ARMSIL_QEMU_EXTRA adds QEMU options (debugging).
// Runs until SIGINT/SIGTERM (exit 0; the link counters are printed to
// stderr), exit 2 on bad arguments, 1 if QEMU, the link or the bus fails.
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "armsim/cli.hpp"

#include "armpil/pil_host_target.hpp"
#include "armpil/serve.hpp"

namespace {

using namespace armsim::pil;

std::string exe_dir() {
    char buf[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return ".";
    buf[n] = '\0';
    std::string p(buf);
    const size_t slash = p.rfind('/');
    return slash == std::string::npos ? "." : p.substr(0, slash);
}

/** A connected stream socket. */
class FdPort : public TargetPort {
public:
    explicit FdPort(int fd) : fd_(fd) {}
    ~FdPort() override {
        if (fd_ >= 0) ::close(fd_);
    }
    int fd() const { return fd_; }
    void write(const uint8_t* data, size_t n) override {
        while (n > 0) {
            const ssize_t k = ::send(fd_, data, n, MSG_NOSIGNAL);
            if (k < 0 && errno == EINTR) continue;
            if (k <= 0) throw std::runtime_error(std::string("serial link: write failed: ") + std::strerror(errno));
            data += k;
            n -= static_cast<size_t>(k);
        }
    }
    size_t read(uint8_t* buf, size_t cap, double timeout_s) override {
        pollfd p{fd_, POLLIN, 0};
        const int ms = timeout_s <= 0 ? 0 : static_cast<int>(timeout_s * 1000.0) + 1;
        const int r = ::poll(&p, 1, ms);
        if (r < 0 && errno == EINTR) return 0;
        if (r < 0) throw std::runtime_error(std::string("serial link: poll failed: ") + std::strerror(errno));
        if (r == 0) return 0;
        const ssize_t k = ::recv(fd_, buf, cap, 0);
        if (k < 0 && (errno == EINTR || errno == EAGAIN)) return 0;
        if (k < 0) throw std::runtime_error(std::string("serial link: read failed: ") + std::strerror(errno));
        if (k == 0) throw std::runtime_error("serial link: the target closed the connection (QEMU exited?)");
        return static_cast<size_t>(k);
    }

private:
    int fd_;
};

/** QEMU running the image, its UART0 connected to a Unix socket we listen on. */
class Qemu {
public:
    Qemu(const std::string& qemu, const std::string& machine, const std::string& elf) {
        char tmpl[] = "/tmp/arm_pil.XXXXXX";
        if (!::mkdtemp(tmpl)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
        dir_ = tmpl;
        sock_path_ = dir_ + "/uart0.sock";
        listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock_path_.c_str());
        if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
            ::listen(listen_fd_, 1) != 0) {
            throw std::runtime_error("cannot listen on " + sock_path_ + ": " + std::strerror(errno));
        }
        std::vector<std::string> args = {
            qemu, "-M", machine, "-nographic", "-monitor", "none",
            "-chardev", "socket,id=pil,path=" + sock_path_,
            "-serial", "chardev:pil", "-kernel", elf};
        // Extra QEMU options for debugging, e.g. "-d int,guest_errors -D /tmp/q.log".
        if (const char* extra = std::getenv("ARMSIL_QEMU_EXTRA")) {
            std::string word;
            for (const char* c = extra;; ++c) {
                if (*c == ' ' || *c == '\0') {
                    if (!word.empty()) args.push_back(word);
                    word.clear();
                    if (*c == '\0') break;
                } else {
                    word += *c;
                }
            }
        }
        std::string cmd;
        for (const auto& a : args) cmd += (cmd.empty() ? "" : " ") + a;
        std::fprintf(stderr, "arm_pil: %s\n", cmd.c_str());
        const pid_t parent = ::getpid();
        pid_ = ::fork();
        if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
        if (pid_ == 0) {
            // QEMU must not outlive the bridge, however the bridge ends.
            ::prctl(PR_SET_PDEATHSIG, SIGKILL);
            if (::getppid() != parent) ::_exit(127);
            const int devnull = ::open("/dev/null", O_RDONLY);
            if (devnull >= 0) ::dup2(devnull, 0);
            std::vector<char*> argv;
            for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
            argv.push_back(nullptr);
            ::execvp(argv[0], argv.data());
            std::fprintf(stderr, "arm_pil: cannot run %s: %s\n", argv[0], std::strerror(errno));
            ::_exit(127);
        }
    }
    ~Qemu() { stop(); }

    /** Wait for QEMU to connect to the socket. */
    int accept(double timeout_s) {
        const double deadline = monotonic_s() + timeout_s;
        for (;;) {
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                throw std::runtime_error("QEMU exited before connecting to the serial socket (status " +
                                         std::to_string(status) + ")");
            }
            pollfd p{listen_fd_, POLLIN, 0};
            if (::poll(&p, 1, 50) > 0) {
                const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
                if (fd >= 0) return fd;
            }
            if (monotonic_s() > deadline) throw std::runtime_error("QEMU did not connect to " + sock_path_);
        }
    }

    void stop() {
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            int status = 0;
            for (int i = 0; i < 100 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i) ::usleep(10000);
            if (::waitpid(pid_, &status, WNOHANG) == 0) {
                ::kill(pid_, SIGKILL);
                ::waitpid(pid_, &status, 0);
            }
            pid_ = -1;
        }
        if (listen_fd_ >= 0) {
            ::close(listen_fd_);
            listen_fd_ = -1;
        }
        if (!sock_path_.empty()) ::unlink(sock_path_.c_str());
        if (!dir_.empty()) ::rmdir(dir_.c_str());
        sock_path_.clear();
        dir_.clear();
    }

private:
    std::string dir_, sock_path_;
    int listen_fd_ = -1;
    pid_t pid_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    auto env = [](const char* k, const std::string& dflt) {
        const char* v = std::getenv(k);
        return v && *v ? std::string(v) : dflt;
    };
    std::string elf = env("ARMSIL_PIL_ELF", exe_dir() + "/../target/armsil_fw.elf");
    std::string target = env("ARMSIL_PIL_TARGET", "qemu");
    if (target != "qemu" && target != "host") {
        std::fprintf(stderr, "arm_pil: ARMSIL_PIL_TARGET: expected qemu or host, got '%s'\n", target.c_str());
        return 2;
    }
    std::string qemu = env("ARMSIL_QEMU", "qemu-system-arm");
    std::string machine = env("ARMSIL_PIL_MACHINE", "mps2-an386");
    ServeOptions opt;
    try {
        opt = default_serve_options("arm_pil");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_pil: %s\n", e.what());
        return 2;
    }
    CLI::App app{"Processor-in-the-loop firmware node, in place of arm_firmware in a SIL run (arm_sil "
                 "--firmware build/bin/arm_pil): runs the cross-compiled image on QEMU (mps2-an386) and "
                 "bridges the LCM bus to its serial link in lockstep (docs/target.md).  Defaults from the "
                 "environment: ARMSIL_PIL_ELF, ARMSIL_QEMU, ARMSIL_PIL_MACHINE, ARMSIL_PIL_TARGET, "
                 "ARMSIL_PIL_TICK_SOURCE, ARMSIL_QEMU_EXTRA.  Runs until SIGINT/SIGTERM (exit 0), exit 2 on "
                 "bad arguments, 1 if QEMU, the link or the bus fails.",
                 "arm_pil"};
    cli::setup(app);
    add_serve_options(app, opt);
    app.add_option("--elf", elf, "firmware image (default <dir of this program>/../target/armsil_fw.elf)")
        ->type_name("IMAGE");
    app.add_option("--qemu", qemu, "QEMU program (default qemu-system-arm)")->type_name("PROGRAM");
    app.add_option("--machine", machine, "QEMU machine (default mps2-an386)")->type_name("NAME");
    app.add_option("--target", target, "qemu, or host: the same link and firmware code compiled for this machine")
        ->type_name("qemu|host")
        ->check(CLI::IsMember({"qemu", "host"}));
    cli::parse(app, argc, argv);
    struct stat st {};
    if (target == "qemu" && ::stat(elf.c_str(), &st) != 0) {
        std::fprintf(stderr, "arm_pil: %s: no such firmware image (build it with make firmware-arm)\n",
                     elf.c_str());
        return 2;
    }
    armsim::sil::RunKey key{};
    if (!serve_start(opt, &key)) return 2;

    std::unique_ptr<Qemu> vm;
    std::unique_ptr<TargetPort> port;
    int port_fd = -1;
    int rc = 0;
    try {
        if (target == "qemu") {
            vm = std::make_unique<Qemu>(qemu, machine, elf);
            auto fp = std::make_unique<FdPort>(vm->accept(10.0));
            port_fd = fp->fd();
            port = std::move(fp);
        } else {
            port = std::make_unique<HostTarget>(opt.cfg);
        }
        rc = serve(*port, port_fd, opt, key);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_pil: %s\n", e.what());
        rc = 1;
    }
    port.reset();
    vm.reset();
    return rc;
}
