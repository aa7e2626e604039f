// arm_hil: hardware-in-the-loop firmware node.  It takes the place of
// arm_firmware in a SIL run (arm_sil --firmware build/bin/arm_hil), like
// arm_pil, but reaches the target through a serial device: a board's UART
// behind a USB-serial adapter, or the pseudo-terminal of QEMU's -serial pty.
//
//   arm_hil --port DEVICE [--baud N] --lcm-url URL [--heartbeat-timeout-ticks N]
//           [--tick-us N] [--reply-timeout S] [--tick-source lockstep|systick]
//           [--hello-timeout S]
//
// The device is opened exclusively in termios raw mode, 8N1 at the baud rate
// asked for (armpil/serial_port.hpp); a missing, busy or non-terminal device
// or a rate the driver does not take is refused with the reason.  Then the
// serve loop arm_pil runs too (armpil/serve.hpp): HELLO (the board sends it
// once after reset, so start arm_hil first and then reset the board), CONFIG,
// and the bus bridged to frames in lockstep.  A request whose reply does
// not come within the reply timeout is given up and counted; 25 in a row,
// or a hang-up of the device (the adapter unplugged, QEMU killed), end the
// run with the reason.
//
// arm_sil passes arm_firmware's arguments only: DEVICE and N also come from
// ARMSIL_HIL_PORT and ARMSIL_HIL_BAUD (default 921600, the board's rate).
// Runs until SIGINT/SIGTERM (exit 0; the link counters are printed to
// stderr), exit 2 on bad arguments, 1 if the device, the link or the bus fails.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "armpil/serial_port.hpp"
#include "armpil/serve.hpp"
#include "armsim/cli.hpp"

using namespace armsim::pil;

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    const char* env_port = std::getenv("ARMSIL_HIL_PORT");
    std::string port_path = env_port ? env_port : "";
    long baud = 921600;
    ServeOptions opt;
    try {
        opt = default_serve_options("arm_hil");
        if (const char* b = std::getenv("ARMSIL_HIL_BAUD"); b && *b) {
            char* end = nullptr;
            baud = std::strtol(b, &end, 10);
            if (*end != '\0' || baud <= 0) throw std::invalid_argument(std::string("ARMSIL_HIL_BAUD: expected a baud rate, got '") + b + "'");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_hil: %s\n", e.what());
        return 2;
    }
    opt.hello_timeout_s = 30.0;
    CLI::App app{"Hardware-in-the-loop firmware node, in place of arm_firmware in a SIL run (arm_sil "
                 "--firmware build/bin/arm_hil): bridges the LCM bus to a board running the firmware image "
                 "over a serial device (docs/target.md).  Defaults from the environment: ARMSIL_HIL_PORT, "
                 "ARMSIL_HIL_BAUD, ARMSIL_PIL_TICK_SOURCE.  Runs until SIGINT/SIGTERM (exit 0), exit 2 on bad "
                 "arguments, 1 if the device, the link or the bus fails.",
                 "arm_hil"};
    cli::setup(app);
    add_serve_options(app, opt);
    app.add_option("--port", port_path, "serial device (default $ARMSIL_HIL_PORT), e.g. /dev/ttyUSB0")
        ->type_name("DEVICE");
    cli::integer(app, "--baud", [&](long long x) { baud = static_cast<long>(x); },
                 "line rate, 8N1 (default $ARMSIL_HIL_BAUD or 921600, the board's)", "N", 1, 100000000LL);
    cli::number(app, "--hello-timeout", &opt.hello_timeout_s,
                "wait this long for the board's HELLO after opening the port (default 30)", "S",
                cli::above(0, "seconds > 0"));
    cli::parse(app, argc, argv);
    if (port_path.empty()) cli::usage_error(app, "--port: no serial device given (nor ARMSIL_HIL_PORT)");

    std::unique_ptr<SerialPort> port;
    try {
        port = std::make_unique<SerialPort>(port_path, baud);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_hil: %s\n", e.what());
        return 1;
    }
    armsim::sil::RunKey key{};
    if (!serve_start(opt, &key)) return 2;
    std::fprintf(stderr,
                 "arm_hil: %s open at %ld baud 8N1 (raw, exclusive); waiting up to %.0f s for the target's "
                 "HELLO (reset the board now if it is already running)\n",
                 port_path.c_str(), baud, opt.hello_timeout_s);
    return serve(*port, port->fd(), opt, key);
}
