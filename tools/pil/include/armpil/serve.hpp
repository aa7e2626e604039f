/**
 * @file serve.hpp
 * @brief The firmware node of a run with the firmware on a target: the one
 *        serve loop of arm_pil (QEMU behind a socket) and arm_hil (a board,
 *        or QEMU, behind a serial device), so the two differ only in how
 *        they reach the target.
 *
 * Both take arm_firmware's place in arm_sil (`--firmware PROGRAM`) and its
 * arguments (`--lcm-url`, `--heartbeat-timeout-ticks`, `--tick-us`), plus
 * the bridge's own (`--reply-timeout`, `--tick-source`); arm_sil passes
 * arm_firmware's arguments only, so the others can also come from the
 * environment (ARMSIL_PIL_TICK_SOURCE).  serve() waits for the target's
 * HELLO, sends CONFIG (the compact link format), then bridges the LCM bus to
 * the target until a stop is asked for, and prints the counters arm_sil and
 * the tests read, every line starting with the program's name:
 *
 *     PROG: target up after ...                        (after CONFIG)
 *     PROG: link bytes per tick over N ticks: to target A, from target B ...
 *     PROG: rejected_auth N                            (arm_sil: result.json)
 *     PROG: target link: ... stack used N bytes        (the target's LINK_STATS)
 */
#pragma once

#include <cstdint>
#include <string>

#include "armfw/app/fw_node.h"
#include "armpil/pil_bridge.hpp"
#include "armsim/cli.hpp"

namespace armsim::pil {

/** What serve() needs besides the target. */
struct ServeOptions {
    std::string program;               ///< name the log lines start with
    std::string lcm_url;
    fw_node_cfg_t cfg{};               ///< tick period, heartbeat timeout (arm_firmware's options)
    uint8_t tick_source = PIL_TICK_LOCKSTEP;
    double reply_timeout_s = 0.2;      ///< PilBridge::set_reply_timeout()
    double hello_timeout_s = 10.0;     ///< no HELLO within this: the run fails
    /** This many requests in a row without a reply: the target is gone
     *  (a board that lost power behind a USB adapter that did not). */
    int max_unanswered = 25;
};

/** The firmware defaults, and ARMSIL_PIL_TICK_SOURCE (lockstep|systick) if set.
 *  @throws std::invalid_argument for another value of it. */
ServeOptions default_serve_options(const std::string& program);

/** Add arm_firmware's options and the bridge's to @p app, writing into @p o. */
void add_serve_options(CLI::App& app, ServeOptions& o);

/**
 * What both programs do before they reach the target: take the run key
 * that arm_sil hands its children (sil::take_run_key(), docs/security.md),
 * and make SIGINT and SIGTERM end serve() (sil::install_stop_signal_handlers(),
 * the stop every node of a run obeys).
 * @return false, after printing "PROG: reason", if there is no usable key
 *         (the program then exits 2).
 */
bool serve_start(const ServeOptions& o, sil::RunKey* key);

/**
 * Run the node: HELLO, CONFIG, then the bus until SIGINT/SIGTERM (after
 * serve_start()).  @p port_fd is a descriptor that becomes readable when
 * the target sends (-1: none, the port is polled).  Prints the lines above
 * to stderr.
 * @return 0 after a stop, 1 when the target, the link or the bus fails
 *         (the reason is printed: no HELLO, a hang-up, a target that stopped
 *         answering, ...).
 */
int serve(TargetPort& port, int port_fd, const ServeOptions& o, const sil::RunKey& key);

}  // namespace armsim::pil
