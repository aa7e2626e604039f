#include "armsim/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace armsim {

namespace {
double mono_now() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

std::string ChildExit::describe() const {
    if (signaled) {
        const char* s = strsignal(code);
        return "killed by signal " + std::to_string(code) + " (" + (s ? s : "?") + ")";
    }
    return "exited with status " + std::to_string(code);
}

ProcessGroup::~ProcessGroup() {
    if (running_count() > 0) stop_all(1.0);
}

pid_t ProcessGroup::spawn(const std::string& name, const std::vector<std::string>& argv,
                          const std::string& log_path, const InheritedSecret* secret) {
    if (argv.empty()) throw std::invalid_argument("spawn " + name + ": empty argv");
    // The secret waits in a pipe (close-on-exec, so no other child gets it);
    // only this child clears the flag on the read end.
    int secret_fd = -1;
    std::vector<std::string> env_strings;
    std::vector<char*> envp;
    if (secret) {
        if (secret->bytes.size() > PIPE_BUF) throw std::invalid_argument("spawn " + name + ": secret too long");
        int p[2];
        if (pipe2(p, O_CLOEXEC) != 0)
            throw std::runtime_error("pipe for " + name + " failed: " + std::strerror(errno));
        const ssize_t w = write(p[1], secret->bytes.data(), secret->bytes.size());
        close(p[1]);
        if (w != static_cast<ssize_t>(secret->bytes.size())) {
            close(p[0]);
            throw std::runtime_error("pipe for " + name + ": short write");
        }
        secret_fd = p[0];
        const std::string prefix = secret->env_name + "=";
        for (char** e = environ; *e; ++e)
            if (std::strncmp(*e, prefix.c_str(), prefix.size()) != 0) env_strings.emplace_back(*e);
        env_strings.push_back(prefix + std::to_string(secret_fd));
        for (auto& e : env_strings) envp.push_back(e.data());
        envp.push_back(nullptr);
    }
    // Everything the child needs is prepared before fork: after fork only
    // async-signal-safe calls are allowed (the caller may have threads).
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const pid_t parent = getpid();
    const pid_t want_group = pgid_;

    // SIGINT/SIGTERM held across fork: one that arrives before the child has
    // reset its dispositions would run the caller's handler in the child
    // and be lost (the child would then ignore its stop request).
    sigset_t stop_signals, before;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    sigprocmask(SIG_BLOCK, &stop_signals, &before);
    const pid_t pid = fork();
    if (pid != 0) sigprocmask(SIG_SETMASK, &before, nullptr);
    if (pid < 0) {
        if (secret_fd >= 0) close(secret_fd);
        throw std::runtime_error("fork for " + name + " failed: " + std::strerror(errno));
    }
    if (pid == 0) {
        setpgid(0, want_group);  // 0: become the leader of a new group
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(126);  // the caller died before prctl took effect
        // Default dispositions, then an empty mask (a stop signal already
        // pending now acts by default): the caller may block or catch signals.
        ::signal(SIGINT, SIG_DFL);
        ::signal(SIGTERM, SIG_DFL);
        ::signal(SIGPIPE, SIG_DFL);
        sigset_t none;
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, nullptr);
        if (!log_path.empty()) {
            const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
            if (fd >= 0) {
                dup2(fd, 1);
                dup2(fd, 2);
                close(fd);
            }
        }
        if (secret_fd >= 0) {
            fcntl(secret_fd, F_SETFD, 0);
            execve(args[0], args.data(), envp.data());
        } else {
            execv(args[0], args.data());
        }
        const char* msg = "exec failed: ";
        (void)!write(2, msg, std::strlen(msg));
        (void)!write(2, args[0], std::strlen(args[0]));
        (void)!write(2, "\n", 1);
        _exit(127);
    }
    if (secret_fd >= 0) close(secret_fd);
    // Set the group from the parent too, so it holds before the child runs.
    setpgid(pid, want_group == 0 ? pid : want_group);
    if (pgid_ == 0) pgid_ = pid;
    children_.push_back(Child{name, pid, true});
    return pid;
}

std::vector<ChildExit> ProcessGroup::poll() {
    std::vector<ChildExit> out;
    for (auto& c : children_) {
        if (!c.alive) continue;
        int st = 0;
        const pid_t r = waitpid(c.pid, &st, WNOHANG);
        if (r != c.pid) continue;
        c.alive = false;
        ChildExit e;
        e.name = c.name;
        e.pid = c.pid;
        if (WIFSIGNALED(st)) {
            e.signaled = true;
            e.code = WTERMSIG(st);
        } else {
            e.code = WEXITSTATUS(st);
        }
        out.push_back(e);
    }
    return out;
}

bool ProcessGroup::running(pid_t pid) const {
    for (const auto& c : children_) {
        if (c.pid == pid) return c.alive;
    }
    return false;
}

size_t ProcessGroup::running_count() const {
    size_t n = 0;
    for (const auto& c : children_) n += c.alive ? 1 : 0;
    return n;
}

void ProcessGroup::signal(pid_t pid, int sig) const {
    if (running(pid)) kill(pid, sig);
}

std::vector<ChildExit> ProcessGroup::stop_all(double grace_s) {
    std::vector<ChildExit> out = poll();
    for (const auto& c : children_) {
        if (c.alive) kill(c.pid, SIGTERM);
    }
    const double until = mono_now() + grace_s;
    while (running_count() > 0 && mono_now() < until) {
        const auto e = poll();
        out.insert(out.end(), e.begin(), e.end());
        if (running_count() > 0) usleep(5000);
    }
    if (pgid_ > 0) kill(-pgid_, SIGKILL);  // also anything a child started in the group
    for (auto& c : children_) {
        if (!c.alive) continue;
        int st = 0;
        while (waitpid(c.pid, &st, 0) < 0 && errno == EINTR) {
        }
        c.alive = false;
        ChildExit e;
        e.name = c.name;
        e.pid = c.pid;
        e.signaled = WIFSIGNALED(st);
        e.code = e.signaled ? WTERMSIG(st) : WEXITSTATUS(st);
        out.push_back(e);
    }
    return out;
}

std::string executable_dir() {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return "";
    std::string p(buf, static_cast<size_t>(n));
    const size_t slash = p.rfind('/');
    return slash == std::string::npos ? "" : p.substr(0, slash);
}

std::string shell_quote(const std::string& a) {
    if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789-_./=:@%+,") == std::string::npos) {
        return a;
    }
    std::string q = "'";
    for (char c : a) {
        if (c == '\'') {
            q += "'\\''";
        } else {
            q += c;
        }
    }
    return q + "'";
}

}  // namespace armsim
