/**
 * @file process.hpp
 * @brief Child processes in one process group, stopped together: what the
 *        SIL runner uses so that no run ever leaves an orphan behind.
 *
 * Every child is started with fork + exec in a fresh process group (shared
 * by all children of one ProcessGroup, separate from the caller's, so a
 * terminal's Ctrl-C reaches only the caller, which then stops the group in
 * order).  Each child also asks the kernel to SIGKILL it if the caller dies
 * (PR_SET_PDEATHSIG), which covers a caller killed with SIGKILL.
 */
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace armsim {

/**
 * Bytes handed to a child without a command line, an environment value or
 * a file: they wait in a pipe whose read end only that child inherits, and
 * the descriptor's number is in the child's environment variable `env_name`
 * (docs/security.md: the run key).  At most PIPE_BUF (4096) bytes.
 */
struct InheritedSecret {
    std::string env_name;
    std::vector<uint8_t> bytes;
};

/** A finished child. */
struct ChildExit {
    std::string name;
    pid_t pid = 0;
    bool signaled = false;   ///< killed by a signal (then `code` is the signal number)
    int code = 0;            ///< exit status, or the signal number
    /** "exited with status 3" / "killed by signal 9 (Killed)". */
    std::string describe() const;
};

class ProcessGroup {
public:
    ProcessGroup() = default;
    ~ProcessGroup();  ///< stop_all(1.0)
    ProcessGroup(const ProcessGroup&) = delete;
    ProcessGroup& operator=(const ProcessGroup&) = delete;

    /**
     * Start argv[0] (a path) with arguments argv, its stdout and stderr
     * appended to `log_path` ("" = inherit the caller's).
     * @return the child's pid.
     * @param secret if given, handed to the child as InheritedSecret says
     * @throws std::runtime_error if fork or the pipe fails; an exec failure
     *         shows up as the child exiting with status 127 (and a message in
     *         its log).
     */
    pid_t spawn(const std::string& name, const std::vector<std::string>& argv,
                const std::string& log_path, const InheritedSecret* secret = nullptr);

    /** Reap children that have exited since the last call (never blocks). */
    std::vector<ChildExit> poll();

    /** True while `pid` has not been reaped. */
    bool running(pid_t pid) const;
    /** Number of children not yet reaped. */
    size_t running_count() const;

    /** Send `sig` to one running child. */
    void signal(pid_t pid, int sig) const;

    /**
     * SIGTERM every running child, wait up to grace_s for them to exit, then
     * SIGKILL the whole group and reap everything.
     * @return the exits reaped during the stop.
     */
    std::vector<ChildExit> stop_all(double grace_s);

    pid_t group() const { return pgid_; }

private:
    struct Child {
        std::string name;
        pid_t pid;
        bool alive;
    };
    std::vector<Child> children_;
    pid_t pgid_ = 0;
};

/** Directory holding the running executable (from /proc/self/exe), "" if unknown. */
std::string executable_dir();

/** Shell-quote one argument (for printing a reproducible command line). */
std::string shell_quote(const std::string& arg);

}  // namespace armsim
